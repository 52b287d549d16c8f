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
    for n in ("1", "8"):  # the followers over two worker processes (one follower: one worker)
        assert res["followers"][n]["rtf"]["fmpy_2proc"] > 0
    for backend in ("osqp", "daqp"):  # the solver's own call, measured in the same steps
        entry = res["mpc_step_us"][backend]["1"]
        assert 0 < entry["solve_only_median"] < entry["median"]
        assert entry["step_over_solve"] == entry["median"] / entry["solve_only_median"]
    assert 0 < res["paper"]["bookkeeping_share"] < 1 and res["paper"]["bookkeeping_s"] > 0
    assert all(k["bit_identical"] and k["ratio"] > 0 for k in res["kernels"].values())
    m = res["machine"]
    assert m["cpu"] and m["calibration_s"] > 0 and m["mpc_condensing"] == "compiled"
    assert "calibration loop" in proc.stdout and "bookkeeping" in proc.stdout


def test_the_reference_kernels_compute_the_blocks_numbers_bit_for_bit():
    """The benchmark's reference kernels (orchestration.campaigns.kernels) replay the paper scenario's inputs of
    each flat-state block with the same outputs, bit for bit: the kernel ratio compares equal work."""
    from orchestration.campaigns.bench import bench_kernels

    res = bench_kernels(steps=300, repeats=1)
    assert set(res) == {"leader", "plant", "controller"}
    for name, entry in res.items():
        assert entry["bit_identical"] is True, name
        assert entry["steps"] == 300 and entry["step_values_us"] > 0 and entry["kernel_us"] > 0


def test_a_kernel_refuses_a_configuration_it_does_not_cover():
    from mwmr_blocks import Leader, LeaderParams, Plant, PlantParams, WheelController
    from mwmr_blocks.params import ControllerParams
    from orchestration.campaigns.kernels import eso_asmc_kernel, leader_kernel, plant_kernel

    import pytest

    with pytest.raises(ValueError, match="paper's configuration"):
        plant_kernel(Plant(params=PlantParams(method="euler")))
    with pytest.raises(ValueError, match="paper's configuration"):
        leader_kernel(Leader(LeaderParams(substeps=2)))
    with pytest.raises(ValueError, match="ESO-ASMC"):
        eso_asmc_kernel(WheelController(ControllerParams(controller="smc")))


def test_bench_long_quick_records_the_machine_beside_its_figures(tmp_path, fmu_paths):
    out = tmp_path / "long.json"
    fmu_dir = next(iter(fmu_paths.values())).parent
    proc = subprocess.run([sys.executable, "-m", "orchestration.cli", "bench", "--long", "--quick", "--json", str(out),
                           "--fmu-dir", str(fmu_dir)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("machine: ") and "calibration loop" in proc.stdout
    res = json.loads(out.read_text())
    assert res["machine"]["calibration_s"] > 0 and res["machine"]["cpu"]
    assert all(v["exit"] == 0 and v["wall_s"] > 0 for v in res["long_runs"].values())
