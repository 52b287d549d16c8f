"""Whatever the call sequence, the FMUs answer with statuses and the host process lives."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("seed", [1, 2])
def test_random_call_sequences_never_crash_the_host(seed, fmu_paths):
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, "-m", "tests.fmus.call_sequences", str(fmu_dir), str(seed), "40", "25"],
                          capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "survived 40 instances x 25 calls" in proc.stdout
    statuses = int(proc.stdout.split(";")[1].split()[0])
    assert statuses > 0  # the bad calls were answered with error statuses, not silently accepted
