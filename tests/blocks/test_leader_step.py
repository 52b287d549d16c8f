"""The leader's accuracy bound on its step (MAX_TURN_PER_SUBSTEP): against the closed form of a robot turning at a
constant yaw rate (a circle), the bound keeps RK4 accurate where a step beyond it is far off, and a step beyond
it is refused, by the block and by system validation (and by the FMU: tests/fmus/test_fmus.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mwmr_blocks.leader import MAX_TURN_PER_SUBSTEP, Leader
from mwmr_blocks.params import LeaderParams

#: The circle: forward speed (m/s) and yaw rate (rad/s).
SPEED, YAW = 0.5, 0.25


def circle(t: float) -> tuple[float, float, float]:
    """The pose from (0, 0, 0) under v = (SPEED, 0, YAW) in the body frame, Eq. (4) integrated in closed form."""
    th = YAW * t
    return SPEED / YAW * math.sin(th), SPEED / YAW * (1.0 - math.cos(th)), th


def _pose_after(leader: Leader, dt: float, n_steps: int) -> np.ndarray:
    state = leader.initial_state()
    for k in range(n_steps):
        state, _, _ = leader.update(k * dt, state, (), dt)  # (update: the integration without the step rule)
    return np.array(state)


def test_the_bound_keeps_rk4_on_the_circle_and_a_step_beyond_it_is_far_off():
    leader = Leader(LeaderParams(kind="body-velocity", v0=(SPEED, 0.0, YAW)))
    assert leader.fastest_rate() == YAW
    revolution = 2 * math.pi / YAW
    at_bound = MAX_TURN_PER_SUBSTEP / YAW
    n = round(revolution / at_bound)
    exact = np.array(circle(n * at_bound))
    err_at = np.abs(_pose_after(leader, at_bound, n) - exact).max()
    coarse = 10 * at_bound  # (2 rad per step)
    err_beyond = np.abs(_pose_after(leader, coarse, n // 10) - np.array(circle((n // 10) * coarse))).max()
    assert err_at < 1e-4 * SPEED / YAW and err_beyond > 100 * err_at, (err_at, err_beyond)
    leader.check_step(at_bound)  # at the bound: taken
    with pytest.raises(ValueError, match="accuracy bound") as info:
        leader.check_step(coarse)
    assert "substeps = 10 or more" in str(info.value)
    Leader(LeaderParams(kind="body-velocity", v0=(SPEED, 0.0, YAW), substeps=10)).check_step(coarse)


def test_a_straight_constant_leader_takes_any_step_exactly():
    leader = Leader(LeaderParams(kind="body-velocity", v0=(0.3, -0.1, 0.0)))
    assert leader.fastest_rate() == 0.0
    leader.check_step(1e6)
    assert np.allclose(_pose_after(leader, 1e6, 1), [0.3e6, -0.1e6, 0.0], rtol=1e-12)


def test_the_paper_leader_takes_the_scenarios_steps_and_validation_refuses_a_thousand_seconds():
    """(the FMU's fmi2Discard for the same step: tests/fmus/test_fmus.py)"""
    from orchestration.systems.scenarios import paper
    from orchestration.systems.system import SystemError_, validate

    leader = Leader()
    for dt in (0.01, 0.1, 0.16, 1.0):  # the paper's, the Euler variant's, the Compliance Checker's default, 1 s
        leader.check_step(dt)
    system = paper()
    system.components = [c if c.fmu != "MecanumLeader" else c.__class__(c.name, c.fmu, c.parameters, 1000.0,
                                                                         c.inputs) for c in system.components]
    with pytest.raises(SystemError_, match="accuracy bound"):
        validate(system)
