"""Every parameter class validates every field and names it in the error."""

import dataclasses
import math

import pytest

from mwmr_blocks import params as P

CLASSES = [P.RobotParams, P.DisturbanceParams, P.PlantParams, P.LeaderParams, P.MPCParams, P.ESOParams,
           P.ESOASMCParams, P.SMCParams, P.RATSMCParams, P.ControllerParams]


def _bad_values(meta):
    if meta["choices"] is not None:
        return ["bogus", 3]
    bad = [math.nan, "abc"]
    if not meta["allow_inf"]:
        bad.append(math.inf)
    if meta["lo"] is not None:
        bad.append(meta["lo"] - 1.0 if not meta["lo_open"] else meta["lo"])
    if meta["hi"] is not None:
        bad.append(meta["hi"] + 1.0 if not meta["hi_open"] else meta["hi"])
    if meta["integer"]:
        bad.append(1.5)
    return bad


CASES = []
for cls in CLASSES:
    for f in dataclasses.fields(cls):
        if not f.metadata:
            continue
        for bad in _bad_values(f.metadata):
            value = (bad,) * f.metadata["length"] if f.metadata["length"] else bad
            CASES.append((cls, f.name, value))
        if f.metadata["length"]:
            CASES.append((cls, f.name, (0.0,) * (f.metadata["length"] + 1)))


@pytest.mark.parametrize("cls, name, value", CASES, ids=[f"{c.__name__}.{n}={v!r}" for c, n, v in CASES])
def test_bad_value_rejected_with_field_name(cls, name, value):
    with pytest.raises(ValueError) as err:
        cls(**{name: value})
    msg = str(err.value)
    assert f"{cls.__name__}.{name}" in msg
    assert "must be" in msg


@pytest.mark.parametrize("cls", CLASSES)
def test_defaults_valid_and_documented(cls):
    inst = cls()
    for row in cls.describe():
        assert row["doc"], f"{cls.__name__}.{row['name']} has no description"
    described = {row["name"] for row in cls.describe()}
    assert described == {f.name for f in dataclasses.fields(inst) if f.metadata}, cls.__name__


def test_cross_field_check():
    with pytest.raises(ValueError, match="MPCParams.x_min"):
        P.MPCParams(x_min=(0.0, 0.0, 0.0), x_max=(1.0, 0.0, 1.0))


def test_replace_validates():
    with pytest.raises(ValueError, match=r"RobotParams.m = -1"):
        dataclasses.replace(P.RobotParams(), m=-1)


def test_paper_values():
    r = P.RobotParams()
    assert (r.m, r.Iz, r.Iw, r.R, r.L, r.l, r.lam) == (300, 200, 5, 0.05, 0.8, 0.5, 0.5)
    m = P.MPCParams()
    assert (m.Ts, m.Np, m.q, m.p) == (0.1, 3, 1200, 200)
    assert P.ESOParams().kz1 == 20 and P.ESOParams().kz2 == 150


def test_an_unbounded_state_bound_is_finite_as_a_value_and_infinite_for_the_qp():
    """x_min and x_max default to -+1e30 (UNBOUNDED, OSQP's infinity), not -+inf, so that no FMU variable starts
    infinite; the MPC hands the QP infinite bounds for them, exactly what explicit infinities give, and a finite
    bound given for one component stays that bound."""
    import numpy as np

    from mwmr_blocks.mpc import constant_data

    default = P.MPCParams()
    assert all(abs(b) == P.UNBOUNDED for b in (*default.x_min, *default.x_max))
    explicit = P.MPCParams(x_min=(-np.inf,) * 3, x_max=(np.inf,) * 3)
    a, b = constant_data(default, 2), constant_data(explicit, 2)
    for key in ("x_min", "x_max"):
        assert np.array_equal(a[key], b[key]) and np.all(np.isinf(a[key]))
    one = constant_data(P.MPCParams(x_min=(-P.UNBOUNDED, 5.0, -P.UNBOUNDED)), 1)
    assert list(one["x_min"]) == [-np.inf, 5.0, -np.inf]
