"""mwmr_blocks holds the mathematics only: importing it loads no FMI package."""

import subprocess
import sys


def test_import_loads_no_fmi_package():
    code = (
        "import sys, mwmr_blocks, mwmr_blocks.qp, mwmr_blocks.metrics;"
        "bad = [m for m in ('pythonfmu', 'fmpy') if m in sys.modules];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
