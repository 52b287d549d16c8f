"""``mwmr build-fmus --cross-check DIR``: the FMUs with reference data in the fmi-cross-check repository's layout.

For the platform it runs on, it writes ``DIR/fmus/2.0/cs/<platform>/mwmr-fmi/<version>/<Model>/`` with, per FMU:

- ``<Model>.fmu``;
- ``<Model>_in.csv``: the inputs it received at each of its communication points in the paper scenario's closed
  loop (the FMU engine, Gauss-Seidel, h = 0.01 s, the first :data:`STOP_TIME` s: the fmi-cross-check rules keep
  each CSV under 1 MB), captured as the engine handed them to ``fmi2SetReal``;
- ``<Model>_ref.csv``: its outputs replayed open-loop on those inputs, alone in a fresh instance (at t0 and after
  every step; the wall-clock ``qp_solve_time`` left out);
- ``<Model>_ref.opt`` (StartTime, StopTime, StepSize, RelTol) and a ``ReadMe.md``.

The FMUs of the scenario's first follower chain and the leader are captured; their parameters are the FMUs'
defaults (the paper's), which the generator checks, so a tool replays them with no parameter set.  The replay
equals the closed loop's outputs bit for bit (checked here; the test suite replays each FMU again and compares
to 1e-9).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from orchestration.atomic import atomic_write_text
from orchestration.loop.engines.fmi import FMPyEngine, FMPyRuntime
from orchestration.loop.fmu import FMUArchive, FMUComponent
from orchestration.results.csvwriter import format_rows

#: Simulated seconds of the captured closed loop (1,000 rows at h = 0.01 s: each CSV well under 1 MB).
STOP_TIME = 10.0
#: Relative tolerance written to ``_ref.opt`` (the FMUs are deterministic: a replay equals the reference to the
#: last bit on the platform that made it; other platforms' libm may differ in the last digits).
REL_TOL = 1e-6
#: Outputs that are wall-clock measurements, not functions of the inputs: not in ``_ref.csv``.
WALL_CLOCK = ("qp_solve_time",)
#: The cross-check repository's platform name of this build.
PLATFORM = "linux64"
TOOL = "mwmr-fmi"


class _Capture(FMPyRuntime):
    """An FMU runtime that keeps every (t, h, inputs, outputs) it steps with."""

    def __init__(self, component, options: dict):
        super().__init__(component, options)
        self.fmu = component.fmu
        self.parameters_given = dict(component.parameters)
        self.log: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        self.initial: np.ndarray | None = None

    def initialize(self, t0: float) -> np.ndarray:
        out = super().initialize(t0)
        self.initial = np.array(out, dtype=float)
        return out

    def step(self, t: float, h: float, inputs: np.ndarray) -> np.ndarray:
        out = super().step(t, h, inputs)
        self.log.append((t, h, np.array(inputs, dtype=float), np.array(out, dtype=float)))
        return out


def capture(fmu_dir, system=None) -> dict:
    """Run the closed loop and return, per FMU model (its first instance), the capturing runtime."""
    from orchestration.systems.scenarios import paper

    system = system or paper().with_overrides(stop_time=STOP_TIME)
    engine = FMPyEngine(system, fmu_dir)
    engine.runtime_cls = _Capture
    try:
        engine.open()
        engine.start()
        for k in range(system.n_steps):
            engine.advance(k)
        chosen = {}
        for rt in engine.runtimes:
            chosen.setdefault(rt.fmu, rt)
        return chosen
    finally:
        engine.close()


def _csv(path: Path, names: list[str], rows: np.ndarray) -> None:
    """A CSV of float rows, formatted as results.csv is (every value the shortest exact text)."""
    atomic_write_text(path, ",".join(["time", *names]) + "\n" + format_rows(np.asarray(rows, dtype=float)))


def replay(archive: FMUArchive, inputs: list[str], rows: np.ndarray, h: float, outputs: list[str]) -> np.ndarray:
    """The FMU alone, fresh, on ``rows`` (time, inputs...): its ``outputs`` at t0 and after every step, as rows
    (time, outputs...)."""
    var = archive.variables
    c = FMUComponent(archive, f"replay-{archive.md.coSimulation.modelIdentifier}")
    reals = [n for n in outputs if var[n].type == "Real"]
    ints = [n for n in outputs if var[n].type != "Real"]
    t0 = float(rows[0, 0]) if len(rows) else 0.0
    c.instantiate()
    try:
        c.setup(t0)
        c.enter_initialization()
        c.exit_initialization()

        def read(t):
            got = dict(zip(reals, c.get_real(c.vrs(reals))))
            got.update(zip(ints, c.get_integer(c.vrs(ints))))
            return [t, *(got[n] for n in outputs)]

        out = [read(t0)]
        for row in rows:
            t = float(row[0])
            if inputs:
                c.set_real(c.vrs(inputs), [float(x) for x in row[1:]])
            c.do_step(t, h)
            out.append(read(t + h))
        c.terminate()
    finally:
        c.free()
    return np.array(out, dtype=float)


def write_tree(out_dir: Path | str, fmu_dir=None) -> list[Path]:
    """Write the cross-check tree under ``out_dir``; the model folders written."""
    from fmus import FMU_NAMES
    from fmus.build import ensure_built
    from fmus.models import interface

    paths = ensure_built(fmu_dir)
    captured = capture(fmu_dir)
    out_dir = Path(out_dir)
    written = []
    for name in FMU_NAMES:
        rt = captured[name]
        table = interface(name)
        defaults = {n: v.parameter.default for n, v in table.items() if v.parameter is not None}
        changed = {k: v for k, v in rt.parameters_given.items() if defaults.get(k) != v}
        if changed:
            raise ValueError(f"{rt.name}: the paper scenario sets non-default parameters {changed}; the cross-check "
                             f"tree carries none")
        archive = FMUArchive(paths[name])
        try:
            version = archive.md.version or "0"
            folder = out_dir / "fmus" / "2.0" / "cs" / PLATFORM / TOOL / version / name
            folder.mkdir(parents=True, exist_ok=True)
            h = rt.log[0][1]
            in_rows = np.array([[t, *u] for t, _, u, _ in rt.log], dtype=float).reshape(len(rt.log), -1)
            outputs = [n for n in rt.outputs if n not in WALL_CLOCK]
            ref = replay(archive, rt.inputs, in_rows, h, outputs)
            # the replay equals what the FMU computed in the closed loop
            idx = [rt.outputs.index(n) for n in outputs]
            loop = np.vstack([rt.initial[idx], *[o[idx] for *_, o in rt.log]])
            if not np.array_equal(ref[:, 1:], loop):
                raise RuntimeError(f"{name}: the open-loop replay differs from the closed loop (max "
                                   f"{np.max(np.abs(ref[:, 1:] - loop)):.3g}): the FMU is not deterministic")
            shutil.copyfile(paths[name], folder / f".{name}.fmu.tmp")
            (folder / f".{name}.fmu.tmp").replace(folder / f"{name}.fmu")
            if rt.inputs:
                _csv(folder / f"{name}_in.csv", rt.inputs, in_rows)
            _csv(folder / f"{name}_ref.csv", outputs, ref)
            t0, t1 = float(ref[0, 0]), float(ref[-1, 0])
            atomic_write_text(folder / f"{name}_ref.opt",
                              f"StepSize,{h!r}\nStartTime,{t0!r}\nStopTime,{t1!r}\nRelTol,{REL_TOL!r}\n")
            atomic_write_text(folder / "ReadMe.md", _readme(name, rt.name, h, t1, bool(rt.inputs)))
            written.append(folder)
        finally:
            archive.cleanup()
    return written


def _readme(name: str, instance: str, h: float, stop: float, has_inputs: bool) -> str:
    inputs = (f"`{name}_in.csv` holds the inputs it received at each communication point (apply the row of time t "
              f"before the step from t; no interpolation)." if has_inputs else "It has no inputs.")
    return f"""# {name} (mwmr-fmi)

FMI 2.0 co-simulation FMU of the formation control of Mecanum-wheeled robots (D. Wang et al., Applied
Intelligence 2021), instance `{instance}` of the paper scenario (one leader, one follower, ESO-ASMC), its
first {stop:g} s. Default parameters (the paper's); communication step {h:g} s, fixed.

{inputs} `{name}_ref.csv` holds its outputs replayed alone on those inputs: at the start time and after every
step. The FMU needs a Python 3.10 to 3.13 with numpy, scipy and osqp (`resources/requirements.txt`); see
`documentation/index.html` in the FMU.

Made by `mwmr build-fmus --cross-check DIR`.
"""
