"""`mwmr bench --quick` as a smoke test: it runs and writes the documented JSON keys (no time assertions)."""

import json
import subprocess
import sys


def test_bench_quick_writes_the_documented_keys(tmp_path, fmu_paths):
    out = tmp_path / "bench.json"
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "bench", "--quick", "--json", str(out),
                           "--fmu-dir", str(fmu_dir)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "MPC step" in proc.stdout and "real-time factor" in proc.stdout
    res = json.loads(out.read_text())
    for backend in ("osqp", "dnn", "cvxpy-osqp", "cvxpy-clarabel", "daqp"):
        for n in ("1", "4"):
            entry = res["mpc_step_us"][backend][n]
            assert entry["median"] > 0 and entry["p99"] >= entry["median"]
    for key in ("fmpy_wall_s", "direct_wall_s", "ratio", "rtf"):
        assert res["paper"][key] > 0
    for n in ("1", "2", "4"):
        assert res["scaling"][n]["wall_per_sim_s"] > 0
    # the FMU engine's cost per component step over the direct engine (a difference: any sign is a measurement)
    assert isinstance(res["fmi_overhead_us_per_component_step"], float)
    assert res["paper"]["component_steps"] == 500 + 500 + 50 + 500  # leader, plant, MPC (Ts = 0.1 s), controller
    for n in ("1", "8"):  # --quick: n = 1 and 8 (the full run: 1, 8, 32, 64, 128)
        for engine in ("fmpy", "direct"):
            assert res["followers"][n]["rtf"][engine] > 0
