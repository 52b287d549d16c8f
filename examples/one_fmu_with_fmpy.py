"""Drive one FMU alone with FMPy, as a unit test would: MecanumPlant under constant torques against Eq. (29) solved
by hand.

With no disturbance, wheels at rest and the same torque tau on every wheel, the wheel speeds stay equal (the
vector of ones is an eigenvector of M_n, Eqs. (7)-(8), with eigenvalue c + f = m R^2/4 + I_w), so (29) is a scalar
first-order system: ``w(t) = (tau / lambda) (1 - exp(-t / T))``, ``T = (m R^2/4 + I_w) / lambda``; the robot drives
straight ahead (Eq. (1): vx = R w) and ``x(t) = x0 + R (tau / lambda) (t - T (1 - exp(-t / T)))``.

    python examples/one_fmu_with_fmpy.py [--fmu-dir DIR]

Prints the largest differences from the closed form; exits 1 if one is above 1e-8.
"""

import argparse
import math

import numpy as np
from fmpy import simulate_fmu

from orchestration import api as mwmr

#: The torque on every wheel, N m (below tau_max = 50 N m: no saturation).
TORQUE = 2.0
#: Simulated time, s, and the communication step, s.
STOP, STEP = 30.0, 0.01
#: The largest difference from the closed form accepted (RK4 at 0.01 s is far closer).
TOLERANCE = 1e-8


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", default=None, help="where the FMUs are (built there if missing)")
    args = parser.parse_args()
    fmu = mwmr.build_fmus(args.fmu_dir)["MecanumPlant"]

    robot, plant = mwmr.RobotParams(), mwmr.PlantParams()  # the FMU's defaults, as dataclasses
    start = {"dist_kind": "none", **{f"w0_{i}": 0.0 for i in range(1, 5)}}
    torques = np.array([(0.0, *([TORQUE] * 4))], dtype=[("time", float)] + [(f"tau{i}", float) for i in range(1, 5)])
    result = simulate_fmu(str(fmu), start_time=0.0, stop_time=STOP, step_size=STEP, output_interval=STEP,
                          start_values=start, input=torques, output=["x", "y", "theta", "w1", "w2", "w3", "w4"])

    t = result["time"]
    w_ss, T = TORQUE / robot.lam, (robot.m * robot.R**2 / 4 + robot.Iw) / robot.lam
    w = w_ss * (1 - np.exp(-t / T))
    x = plant.x0 + robot.R * w_ss * (t - T * (1 - np.exp(-t / T)))
    errors = {"w1..w4": max(np.abs(result[f"w{i}"] - w).max() for i in range(1, 5)),
              "x": np.abs(result["x"] - x).max(),
              "y, theta": max(np.abs(result["y"] - plant.y0).max(), np.abs(result["theta"]).max())}
    for name, err in errors.items():
        print(f"{name}: largest difference from the closed form {err:.2e}")
    print(f"time constant T = {T:.3f} s, final speed {result['w1'][-1]:.6f} rad/s of {w_ss:g} "
          f"({100 * (1 - math.exp(-STOP / T)):.1f} % of the way)")
    return 0 if max(errors.values()) <= TOLERANCE else 1


if __name__ == "__main__":
    raise SystemExit(main())
