"""The block protocol: all memory in the state, so a restored state reruns bit for bit."""

import json

import numpy as np
import pytest

from mwmr_blocks import (
    ControllerParams,
    FormationMPC,
    Leader,
    MPCParams,
    Plant,
    WheelController,
    state_from_json,
    state_to_json,
)
from mwmr_blocks.qp import STATUS_SOLVED


def _random_inputs(block, rng, k):
    base = {"x_l": 0.04 * k, "y_l": 0.0, "theta_l": 0.0, "vx_l": 0.04375, "vy_l": 0.03, "omega_l": 0.0,
            "x_f": -0.2 + 0.04 * k, "y_f": 0.01 * k, "theta_f": 0.001}
    out = {}
    for name in block.inputs:
        out[name] = base.get(name, 0.0) + rng.normal(scale=0.05)
    return out


BLOCKS = [
    ("plant", lambda: Plant(), 0.01),
    ("leader", lambda: Leader(), 0.01),
    ("mpc-osqp", lambda: FormationMPC(MPCParams(qp="osqp")), 0.1),
    ("mpc-dnn", lambda: FormationMPC(MPCParams(qp="dnn")), 0.1),
    ("eso-asmc", lambda: WheelController(ControllerParams(controller="eso-asmc")), 0.01),
    ("smc", lambda: WheelController(ControllerParams(controller="smc")), 0.01),
    ("ratsmc", lambda: WheelController(ControllerParams(controller="ratsmc")), 0.01),
]


def _run(block, state, inputs_seq, t0, dt):
    outs = []
    for k, inputs in enumerate(inputs_seq):
        state, out = block.step(t0 + k * dt, state, inputs, dt)
        outs.append({key: v for key, v in out.items() if key != "qp_solve_time"})
    return state, outs


@pytest.mark.parametrize("name, make, dt", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_restore_reruns_bit_identical(name, make, dt):
    rng = np.random.default_rng(7)
    block = make()
    seq = [_random_inputs(block, rng, k) for k in range(60)]
    state, _ = _run(block, block.initial_state(), seq[:20], 0.0, dt)
    saved = json.dumps(state_to_json(state))
    _, first = _run(block, state, seq[20:], 20 * dt, dt)
    # restore into a fresh instance through JSON: no hidden memory may survive
    fresh = make()
    _, second = _run(fresh, state_from_json(json.loads(saved)), seq[20:], 20 * dt, dt)
    assert first == second


@pytest.mark.parametrize("name, make, dt", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_step_does_not_mutate_its_input_state(name, make, dt):
    import copy

    block = make()
    rng = np.random.default_rng(3)
    s0, _ = _run(block, block.initial_state(), [_random_inputs(block, rng, k) for k in range(3)], 0.0, dt)
    snapshot = copy.deepcopy(s0)
    block.step(3 * dt, s0, _random_inputs(block, rng, 3), dt)
    assert json.dumps(state_to_json(s0)) == json.dumps(state_to_json(snapshot))


@pytest.mark.parametrize("name, make, dt", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_a_flat_state_is_named_by_its_layout(name, make, dt):
    """A flat state converts to its parts by name and back unchanged; a part of the wrong length is refused."""
    block = make()
    rng = np.random.default_rng(5)
    state, _ = _run(block, block.initial_state(), [_random_inputs(block, rng, k) for k in range(3)], 0.0, dt)
    if not isinstance(state, tuple):
        assert not block.state_layout  # the MPC: a dict of arrays (its warm start has a variable length)
        return
    parts = block.state_dict(state)
    assert [(k, len(v)) for k, v in parts.items()] == list(block.state_layout)
    assert block.state_from_dict(parts) == state
    first = block.state_layout[0][0]
    with pytest.raises(ValueError, match=f"state part {first} has"):
        block.state_from_dict({**parts, first: [0.0]})


@pytest.mark.parametrize("name, make, dt", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_non_finite_input_named(name, make, dt):
    block = make()
    if not block.inputs:
        pytest.skip("no inputs")
    inputs = {n: 0.0 for n in block.inputs}
    bad = block.inputs[-1]
    inputs[bad] = float("nan")
    with pytest.raises(ValueError, match=bad):
        block.step(0.0, block.initial_state(), inputs, dt)


def test_mpc_rejects_steps_that_do_not_divide_ts():
    mpc = FormationMPC()
    for dt in (0.03, 0.2):
        with pytest.raises(ValueError, match=f"dt = {dt}.*must divide the sampling period"):
            mpc.step(0.0, mpc.initial_state(), {n: 0.0 for n in mpc.inputs}, dt)


def test_mpc_at_a_divisor_of_ts_samples_every_ts_and_holds_between():
    """h = Ts / 10 (a single-rate host): the outputs equal those of calls every Ts, held in between."""
    inputs = dict(x_l=0.0, y_l=0.0, theta_l=0.0, vx_l=0.04375, vy_l=0.03125, omega_l=0.0,
                  x_f=-0.2, y_f=0.0, theta_f=0.0)
    slow, fast = FormationMPC(), FormationMPC()
    s_slow, s_fast = slow.initial_state(), fast.initial_state()
    for k in range(3):  # three periods; the follower moves between samples
        step_inputs = {**inputs, "x_f": -0.2 + 0.01 * k}
        s_slow, o_slow = slow.step(0.1 * k, s_slow, step_inputs, 0.1)
        for j in range(10):
            moving = {**step_inputs, "y_f": 0.001 * j}  # ignored between samples
            s_fast, o_fast = fast.step(0.1 * k + 0.01 * j, s_fast, moving if j else step_inputs, 0.01)
            ref = {n: v for n, v in o_slow.items() if n != "qp_solve_time"}
            assert {n: o_fast[n] for n in ref} == ref, (k, j)


def test_mpc_first_step_of_paper_scenario():
    mpc = FormationMPC()
    inputs = dict(x_l=0.0, y_l=0.0, theta_l=0.0, vx_l=0.04375, vy_l=0.03125, omega_l=0.0,
                  x_f=-0.2, y_f=0.0, theta_f=0.0)
    _, out = mpc.step(0.0, mpc.initial_state(), inputs, 0.1)
    assert out["qp_status"] == STATUS_SOLVED
    # far from the offset (lx = -0.2, ly = 0 against 0, 0.2): both increments hit their bound
    assert out["du1"] == pytest.approx(0.02, abs=1e-9)
    assert out["du2"] == pytest.approx(0.02, abs=1e-9)
    w_d = np.array([out[f"w_d{i}"] for i in range(1, 5)])
    assert abs(w_d[0] + w_d[1] - w_d[2] - w_d[3]) < 1e-12
    assert out["lx"] == pytest.approx(-0.2) and out["ly"] == pytest.approx(0.0)


def test_diagnostics_come_back_from_the_step():
    """A failed QP's reason is the step's note (no attribute of the block holds it); a solved one has none."""
    u = [0.0, 0.0, 0.0, 0.04375, 0.03, 0.0, -0.2, 0.05, 0.01]
    ok = FormationMPC()
    _, values, note = ok.step_values(0.0, ok.initial_state(), u, 0.1)
    assert note is None and values[ok.outputs.index("qp_status")] == STATUS_SOLVED
    starved = FormationMPC(MPCParams(max_iter=1))  # OSQP stops before it converges: the fallback du = 0
    _, values, note = starved.step_values(0.0, starved.initial_state(), u, 0.1)
    assert values[starved.outputs.index("qp_status")] == 2
    assert "QP failed at t = 0.0" in note and "maximum iterations" in note and "fallback du = 0" in note
    assert not hasattr(starved, "last_result")


def test_sampler_holds_between_samples():
    """The Sampler base: an MPC stepped at Ts / 4 samples at the first call and every fourth after, holding its
    outputs in between (by time: state t0, n)."""
    mpc = FormationMPC()
    state = mpc.initial_state()
    u = [0.0, 0.0, 0.0, 0.04375, 0.03, 0.0, -0.2, 0.05, 0.01]
    outs = []
    for k in range(8):
        u[6] = -0.2 + 0.01 * k  # the follower moves: a new sample sees it
        state, values, _ = mpc.step_values(0.025 * k, state, u, 0.025)
        outs.append(values[mpc.outputs.index("lx")])
    assert outs[0] == outs[1] == outs[2] == outs[3] != outs[4] == outs[5] == outs[6] == outs[7]


@pytest.mark.parametrize("name, make, dt", BLOCKS, ids=[b[0] for b in BLOCKS])
def test_a_step_size_is_checked_whatever_step_came_before(name, make, dt):
    """The rule on the step is remembered for the last accepted step size only: after good steps, a bad one (NaN, an
    array, a negative or a string) is still refused with its message."""
    block = make()
    rng = np.random.default_rng(11)
    state, _ = _run(block, block.initial_state(), [_random_inputs(block, rng, k) for k in range(2)], 0.0, dt)
    u = [float(_random_inputs(block, rng, 2)[k]) for k in block.inputs]
    for bad in (float("nan"), np.array([dt]), -dt, "0.01"):
        with pytest.raises(ValueError, match="step size dt = .* is invalid"):
            block.step_values(2 * dt, state, u, bad)
    block.step_values(2 * dt, state, u, dt)  # and the good one again


def test_a_sampler_with_a_period_refuses_a_step_other_than_its_first_and_samples_by_time():
    """The MPC's communication step is fixed (canHandleVariableCommunicationStepSize = false): after steps of
    0.05 s, one of 0.1 s is refused naming both (a host's steps 0.05, 0.1, 0.05 once made it sample at 0, 0.15 and
    0.25, counting calls); with its step kept it samples at t0 + n Ts by time, also from a restored state."""
    mpc = FormationMPC()
    u = [0.0, 0.0, 0.0, 0.04375, 0.03, 0.0, -0.2, 0.05, 0.01]
    state = mpc.initial_state()
    samples = []
    for k in range(6):
        new, values, _ = mpc.step_values(0.05 * k, state, u, 0.05)
        if new["n"] != state["n"]:
            samples.append(round(0.05 * k, 12))
        state = new
    assert samples == [0.0, 0.1, 0.2]  # (Ts = 0.1 s)
    with pytest.raises(ValueError, match=r"dt = 0.1 is invalid: it differs from this sampler's first step 0.05 s"):
        mpc.step_values(0.3, state, u, 0.1)
    after, _, _ = mpc.step_values(0.3, dict(state), u, 0.05)  # (a copy, as a restored state is)
    assert after["n"] == state["n"] + 1  # t = 0.3 is a sample time
    held, _, _ = mpc.step_values(0.35, after, u, 0.05)
    assert held["n"] == after["n"]  # t = 0.35 is not
