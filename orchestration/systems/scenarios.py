"""Built-in scenarios, by name: ``paper``, ``paper-euler``, ``formation`` (see ``PAPER.md`` section 5)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from mwmr_blocks import controllers as C
from mwmr_blocks import mpc as M
from mwmr_blocks import plant as P
from mwmr_blocks.params import ControllerParams, MPCParams, PlantParams
from orchestration.systems.system import Component, Connection, System, load, validate

#: The paper's dynamics step and integrator (adopted: RK4 at 0.01 s is closest to Table 3).
PAPER_STEP = 0.01
PAPER_METHOD = "rk4"
#: The variant that reproduces Table 2: forward Euler at 0.1 s.
EULER_STEP = 0.1
#: The MPC's sampling period Ts (Table 1): the parameter's default, its one source.
MPC_PERIOD = MPCParams().Ts
#: Scenario length Tc (Table 1).
PAPER_STOP = 80.0
#: Formation offsets (lx_d, ly_d) of the ``formation`` scenario's four followers, m.
FORMATION_OFFSETS = ((0.0, 0.2), (0.0, -0.2), (-0.3, 0.2), (-0.3, -0.2))
#: Initial positions (x, y) of those followers, m (the first is the paper's follower).  Their initial
#: formation errors (x - lx_d, y - ly_d) all differ, (-0.2, -0.2), (-0.2, 0.1), (-0.2, -0.1), (-0.3, 0.15), so
#: no two followers have the same transient (identical metrics would look like a copy bug).
FORMATION_STARTS = ((-0.2, 0.0), (-0.2, -0.1), (-0.5, 0.1), (-0.6, -0.05))
#: Followers beyond those four stand on a grid behind the leader, two a row: rows this far apart (lx_d), m, ...
GRID_ROW_SPACING = 0.3
#: ... at this lateral offset (ly_d = +/- this), m, ...
GRID_LATERAL = 0.2
#: ... each starting this far behind its place (and at half its lateral offset), m.
GRID_START_BEHIND = 0.2


def follower_chain(i: int, offset: tuple[float, float], start: tuple[float, float], plant_step: float,
                   method: str, controller: str = ControllerParams().controller,
                   qp: str = MPCParams().qp) -> tuple[list[Component], list[Connection]]:
    """The MPC, wheel controller and plant of follower ``i`` and their connections to ``leader``: desired offset
    (lx_d, ly_d) = ``offset``, initial position ``start``, the plant integrated by ``method`` at ``plant_step``."""
    mpc, ctrl, plant = f"mpc{i}", f"ctrl{i}", f"plant{i}"
    mpc_params = MPCParams()
    comps = [
        Component.of(mpc, "FormationMPC", MPC_PERIOD,
                     mpc=replace(mpc_params, offset=(*offset, mpc_params.offset[2]), qp=qp)),
        Component.of(ctrl, "WheelController", plant_step, controller=ControllerParams(controller=controller)),
        Component.of(plant, "MecanumPlant", plant_step, plant=PlantParams(method=method, x0=start[0], y0=start[1])),
    ]
    # the blocks' own signal names: the leader's pose and body velocity feed the MPC's leader inputs, ...
    pairs = [("leader", P.POSE + P.BODY_VELOCITY, mpc, M.LEADER_POSE + M.LEADER_VELOCITY),
             (plant, P.POSE, mpc, M.FOLLOWER_POSE),
             (mpc, M.W_D + M.W_D_DOT, ctrl, C.W_D + C.W_D_DOT),
             (plant, P.WHEELS, ctrl, C.WHEELS),
             (ctrl, C.TAU, plant, P.TORQUES)]
    conns = [Connection(src, out, dst, inp) for src, outs, dst, ins in pairs for out, inp in zip(outs, ins, strict=True)]
    return comps, conns


def paper(step: float = PAPER_STEP, method: str = PAPER_METHOD, name: str = "paper") -> System:
    """Section 5: one leader (47), one follower from (-0.2, 0, 0), offset (0, 0.2), 80 s."""
    return formation(1, step=step, method=method, name=name)


def formation(n_followers: int = 4, step: float = PAPER_STEP, method: str = PAPER_METHOD,
              name: str = "formation") -> System:
    """One leader and ``n_followers`` followers (at least one).  The first four take :data:`FORMATION_OFFSETS` and
    :data:`FORMATION_STARTS`; further ones are placed on a grid behind the leader."""
    from orchestration import arguments as arg

    n_followers = arg.whole("n_followers", n_followers)
    step = arg.positive("step", step)
    arg.text("method", method)
    arg.text("name", name)
    comps = [Component("leader", "MecanumLeader", {}, step)]
    conns: list[Connection] = []
    for i in range(1, n_followers + 1):
        if i <= len(FORMATION_OFFSETS):
            offset, start = FORMATION_OFFSETS[i - 1], FORMATION_STARTS[i - 1]
        else:
            row, col = divmod(i - 1, 2)
            offset = (-GRID_ROW_SPACING * row, GRID_LATERAL if col == 0 else -GRID_LATERAL)
            start = (offset[0] - GRID_START_BEHIND, offset[1] / 2)
        c, k = follower_chain(i, offset, start, step, method)
        comps += c
        conns += k
    system = System(name=name, components=comps, connections=conns, start_time=0.0, stop_time=PAPER_STOP,
                    step=step, coupling="gauss-seidel")
    validate(system)
    return system


BUILT_IN = {
    "paper": lambda: paper(),
    "paper-euler": lambda: paper(step=EULER_STEP, method="euler", name="paper-euler"),
    "formation": lambda: formation(4),
}
#: One line on each built-in scenario (the command line's help lists them).
DESCRIPTIONS = {
    "paper": f"Section 5: one leader, one follower, {PAPER_STOP:g} s, RK4 at h = {PAPER_STEP:g} s",
    "paper-euler": f"the same with forward Euler at h = {EULER_STEP:g} s, which reproduces Table 2",
    "formation": f"one leader, four followers at distinct offsets, {PAPER_STOP:g} s",
}


def describe(name: str) -> str:
    return DESCRIPTIONS[name]


def resolve(scenario_or_file: str) -> System:
    """A built-in scenario by name, or a system file (TOML) by path."""
    if scenario_or_file in BUILT_IN:
        return BUILT_IN[scenario_or_file]()
    path = Path(scenario_or_file)
    if path.suffix == ".toml" or path.exists():
        return load(path)
    raise ValueError(f"scenario {scenario_or_file!r} is neither a built-in ({', '.join(BUILT_IN)}) nor a file")
