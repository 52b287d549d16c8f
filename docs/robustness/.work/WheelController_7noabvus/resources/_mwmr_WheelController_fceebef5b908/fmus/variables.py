"""Units and descriptions of every input and output, written once, and the SI unit definitions.

Parameter variables take their unit and description from the metadata of the parameter dataclasses in
:mod:`mwmr_blocks.params`; inputs and outputs take them from :data:`SIGNALS` below.
"""

from __future__ import annotations

import math
import re

#: FMI 2.0 ``BaseUnit`` exponents of every unit used (kg, m, s, rad); "1" is dimensionless.
UNITS: dict[str, dict[str, int]] = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "rad": {"rad": 1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "m/s": {"m": 1, "s": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
}

#: Display units offered per unit (name, factor: display value = factor * value), declared in UnitDefinitions.
DISPLAY_UNITS: dict[str, tuple[tuple[str, float], ...]] = {
    "rad": (("deg", 180.0 / math.pi),),
    "rad/s": (("deg/s", 180.0 / math.pi), ("rpm", 30.0 / math.pi)),
    "rad/s2": (("deg/s2", 180.0 / math.pi),),
}


def display_unit(unit: str, description: str) -> str | None:
    """The display unit a variable is shown in by default: degrees for angles and yaw rates, rpm for wheel
    speeds (their description says "wheel"), None for the others."""
    if unit == "rad/s":
        return "rpm" if "wheel" in description else "deg/s"
    offered = DISPLAY_UNITS.get(unit)
    return offered[0][0] if offered else None


_WHEEL = ("front-left", "front-right", "rear-left", "rear-right")


def _wheels(prefix: str, unit: str, text: str, sep: str = "") -> dict[str, tuple[str, str]]:
    return {f"{prefix}{sep}{i + 1}": (unit, f"{text}, wheel {i + 1} ({_WHEEL[i]})") for i in range(4)}


#: name -> (unit, description) of every input and output of the four FMUs.
SIGNALS: dict[str, tuple[str, str]] = {
    "x": ("m", "x position in the world frame, Eq. (4)"),
    "y": ("m", "y position in the world frame, Eq. (4)"),
    "theta": ("rad", "heading, Eq. (4)"),
    "vx": ("m/s", "longitudinal body velocity, Eq. (1)"),
    "vy": ("m/s", "lateral body velocity, Eq. (1)"),
    "omega": ("rad/s", "yaw rate, Eq. (1)"),
    **_wheels("w", "rad/s", "wheel speed"),
    **_wheels("f", "rad/s2", "true total disturbance f_dis, Eq. (29)"),
    **_wheels("tau_sat", "N.m", "applied (saturated) torque over the last step, Eq. (30)"),
    **_wheels("tau", "N.m", "commanded wheel torque (the plant saturates it), Eqs. (42), (45), (46)"),
    "x_l": ("m", "leader x position"),
    "y_l": ("m", "leader y position"),
    "theta_l": ("rad", "leader heading"),
    "vx_l": ("m/s", "leader longitudinal body velocity"),
    "vy_l": ("m/s", "leader lateral body velocity"),
    "omega_l": ("rad/s", "leader yaw rate"),
    "x_f": ("m", "follower x position"),
    "y_f": ("m", "follower y position"),
    "theta_f": ("rad", "follower heading"),
    **_wheels("w_d", "rad/s", "desired wheel speed w_d = J+ (v_l + u)"),
    **_wheels("w_d_dot", "rad/s2", "desired wheel acceleration (backward difference over Ts)"),
    "u1": ("m/s", "MPC input u = v_f - v_l, x component, Eq. (16)"),
    "u2": ("m/s", "MPC input u = v_f - v_l, y component, Eq. (16)"),
    "u3": ("rad/s", "MPC input u = v_f - v_l, yaw component, Eq. (16)"),
    "du1": ("m/s", "MPC input increment du(k), x component, Eq. (18)"),
    "du2": ("m/s", "MPC input increment du(k), y component, Eq. (18)"),
    "du3": ("rad/s", "MPC input increment du(k), yaw component, Eq. (18)"),
    "lx": ("m", "formation state lx (follower x in the leader frame), Eq. (14)"),
    "ly": ("m", "formation state ly (follower y in the leader frame), Eq. (14)"),
    "theta_e": ("rad", "formation heading error, Eq. (14)"),
    "qp_status": ("1", "QP status: 0 solved, 1 solved inaccurately (used), 2 failed (fallback du = 0)"),
    "qp_iterations": ("1", "QP solver iterations"),
    "qp_solve_time": ("s", "QP wall-clock solve time (not reproducible)"),
    **_wheels("f_hat", "rad/s2", "disturbance estimate, Eqs. (32), (46)"),
    **_wheels("s", "rad/s", "sliding variable, Eqs. (38), (46)"),
    **_wheels("e1", "rad/s", "velocity error e1 = w_d - w, Eq. (37)", sep="_"),
    **_wheels("e2", "rad", "angle error e2 = int e1, Eq. (37)", sep="_"),
}


#: Outputs that are FMI Integer variables (variability discrete): counts and codes, not measurements.
INTEGER_SIGNALS = ("qp_status", "qp_iterations")


def element_units(unit: str, count: int) -> list[str]:
    """Units of the elements of a vector parameter: ``"m/s, m/s, rad/s"`` -> three units."""
    parts = [p.strip() for p in unit.split(",")] if unit else []
    if len(parts) == count:
        return [p or "1" for p in parts]
    return [unit or "1"] * count


def check_unit(unit: str) -> str:
    """The unit itself, or ValueError if it has no SI definition in :data:`UNITS`."""
    if unit not in UNITS:
        raise ValueError(f"unit {unit!r} has no definition in fmus.variables.UNITS")
    return unit


_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def check_name(name: str) -> str:
    """Flat FMI names only (pythonfmu reads a dotted name as an attribute path)."""
    if not _IDENT.match(name):
        raise ValueError(f"variable name {name!r} is not a flat identifier")
    return name
