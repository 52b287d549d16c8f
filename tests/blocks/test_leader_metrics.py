"""The leader (47) against its closed form; the metrics against analytic integrals."""

import numpy as np
import pytest

from mwmr_blocks import Leader, LeaderParams, metrics


def test_paper_leader_follows_closed_form():
    leader = Leader()
    state = leader.initial_state()
    h = 0.01
    for k in range(8000):
        state, out = leader.step(k * h, state, {}, h)
    t = 80.0
    assert out["x"] == pytest.approx(0.04375 * t, abs=1e-10)
    assert out["y"] == pytest.approx(0.3125 * np.sin(0.1 * t), abs=1e-10)
    assert out["theta"] == pytest.approx(0.0, abs=1e-14)
    assert out["vx"] == pytest.approx(0.04375, abs=1e-15)
    assert out["vy"] == pytest.approx(0.03125 * np.cos(0.1 * t), abs=1e-15)
    assert out["w1"] == pytest.approx(0.875 - 0.625 * np.cos(0.1 * t))
    assert out["w2"] == pytest.approx(0.875 + 0.625 * np.cos(0.1 * t))


def test_body_velocity_leader_turns_on_a_circle():
    v, r = 0.2, 2.0
    leader = Leader(LeaderParams(kind="body-velocity", v0=(v, 0.0, v / r)))
    state = leader.initial_state()
    h = 0.01
    T = 2 * np.pi * r / v  # one full turn
    n = int(round(T / h))
    for k in range(n):
        state, out = leader.step(k * h, state, {}, T / n)
    assert np.hypot(out["x"], out["y"]) < 1e-6
    w = np.array([out[f"w{i}"] for i in range(1, 5)])
    assert abs(w[0] + w[1] - w[2] - w[3]) < 1e-12


def test_integrals_against_analytic_values():
    t = np.linspace(0.0, np.pi, 20001)
    v = np.column_stack([np.sin(t), np.cos(t)])
    np.testing.assert_allclose(metrics.integral_abs(t, v, "trapezoid"), [2.0, 2.0], rtol=1e-7)
    np.testing.assert_allclose(metrics.integral_square(t, v, "trapezoid"), [np.pi / 2] * 2, rtol=1e-7)
    np.testing.assert_allclose(metrics.integral_abs(t, v, "left"), [2.0, 2.0], rtol=1e-3)
    # the left rule weighs the first sample a full step: exactly what a forward-Euler integrator sums
    assert metrics.integral(np.array([0.0, 0.1, 0.2]), np.array([1.0, 0.0, 5.0]))[0] == pytest.approx(0.1)


def test_convergence_time_of_an_exponential():
    t = np.linspace(0, 10, 10001)
    err = np.exp(-t)[:, None] * np.array([1.0, 2.0])
    ct = metrics.convergence_time(t, err, threshold=0.05)
    np.testing.assert_allclose(ct, [np.log(1 / 0.05), np.log(2 / 0.05)], atol=2e-3)
    tab = metrics.table2(t, err, np.zeros_like(err), threshold=0.05, rule="trapezoid")
    np.testing.assert_allclose(tab["IAE"], [1 - np.exp(-10), 2 * (1 - np.exp(-10))], rtol=1e-6)


def test_table3_keys_and_bad_rule():
    t = np.linspace(0, 1, 11)
    res = metrics.table3(t, np.ones((11, 4)), np.zeros((11, 4)))
    assert set(res) == {"IAVE", "ISVE", "IAAE", "ISAE"}
    np.testing.assert_allclose(res["IAVE"], 1.0)
    with pytest.raises(ValueError, match="rule = 'simpson'"):
        metrics.integral(t, np.ones(11), "simpson")
