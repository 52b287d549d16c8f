"""The follower chains of a system (controller -> plant, MPC -> controller, leader -> MPC, found from its
connections) and the signals of a recorded run that the metrics, the figures and the divergence monitor read
of them: the samplers' columns on their sample times, the desired formation offset and the formation error.
"""

from __future__ import annotations

import numpy as np

from mwmr_blocks import controllers as C
from mwmr_blocks import metrics as M
from mwmr_blocks import mpc as MPC
from mwmr_blocks.kinematics import NULL_DIRECTION

#: The formation error is judged after this time (the issue's target: below 1 mm after 20 s), s.
SETTLING_TIME = 20.0
#: The metrics' key of the largest formation error after :data:`SETTLING_TIME` (``formation_error_max_after_20s_m``).
AFTER_SETTLING_KEY = f"formation_error_max_after_{SETTLING_TIME:g}s_m"
#: The metrics' key of the largest wheel-speed error |e1| (Eq. (37)) of any wheel after :data:`SETTLING_TIME`.
SPEED_ERROR_AFTER_KEY = f"wheel_speed_error_max_after_{SETTLING_TIME:g}s_rad_s"
WHEELS = (1, 2, 3, 4)
#: Constraint (3): w1 + w2 - w3 - w4 = 0, the null direction of J (:data:`mwmr_blocks.kinematics.NULL_DIRECTION`).
CONSTRAINT3 = NULL_DIRECTION


def followers(system) -> list[dict[str, str]]:
    """Each follower's components, found from the connections: ctrl.tau -> plant (a MecanumPlant), mpc.w_d -> ctrl
    (a FormationMPC), leader.x -> mpc.x_l (None where a connection is missing or comes from another kind of
    component: a wheel controller whose w_d a plant feeds has no MPC)."""
    kind = {c.name: c.fmu for c in system.components}
    out = []
    for c in system.components:
        if c.fmu != "WheelController":
            continue
        plant = next((k.dst for k in system.connections if k.src == c.name and k.src_var == C.TAU[0]
                      and kind.get(k.dst) == "MecanumPlant"), None)
        mpc = next((k.src for k in system.connections if k.dst == c.name and k.dst_var == C.W_D[0]
                    and kind.get(k.src) == "FormationMPC"), None)
        leader = next((k.src for k in system.connections if k.dst == mpc and k.dst_var == MPC.LEADER_POSE[0]), None)
        out.append({"ctrl": c.name, "plant": plant, "mpc": mpc, "leader": leader,
                    "controller": c.params()["controller"].controller})
    return out


def sampled(result, column: str) -> np.ndarray:
    """A sampler's column on the sample times ``t_0..t_N`` (its value at ``t_k`` is recorded at
    ``t_{k+1}``; the last entry repeats and is not used by the left rule)."""
    v = result[column]
    return np.concatenate([v[1:], v[-1:]])


def formation_offset(parameters: dict, mpc: str) -> tuple[float, float]:
    """The desired formation offset (lx_d, ly_d) of the MPC instance ``mpc``, from ``parameters`` (instance ->
    FMU parameter values) through the model table (defaults for the values not given)."""
    from fmus.models import model

    offset = model("FormationMPC").params(parameters.get(mpc, {}))["mpc"].offset
    return offset[0], offset[1]


def formation_error(result, f: dict) -> np.ndarray:
    """Distance of (lx, ly) from the desired offset on the sample times ``t_0..t_{N-1}`` (the MPC's measurement
    of (14), shifted onto its sample times by :func:`sampled`)."""
    lx, ly = sampled(result, f"{f['mpc']}.lx")[:-1], sampled(result, f"{f['mpc']}.ly")[:-1]
    offset = formation_offset(result.parameters, f["mpc"])
    return M.formation_error(np.column_stack([lx, ly]), offset)
