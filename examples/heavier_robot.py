"""The paper's scenario through the FMUs, then again with a heavier follower, and a plot of both.

The follower's true mass and yaw inertia are 1.3 x the nominal ones its controllers assume (model mismatch);
ESO-ASMC (the paper's controller) should keep the formation error of the nominal run after the transient.

    python examples/heavier_robot.py [--out DIR] [--engine fmpy|direct] [--stop-time S]

Writes DIR/heavier_robot.png and prints Table 3's IAVE of both runs.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from orchestration import api as mwmr  # noqa: E402

#: How much heavier the follower truly is than its controllers assume (mass and yaw inertia).
SCALE = 1.3


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/example-heavier", help="output folder")
    parser.add_argument("--engine", default="fmpy", choices=mwmr.ENGINES)
    parser.add_argument("--stop-time", type=float, default=None, help="default: the scenario's 80 s")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    nominal = mwmr.scenario("paper")
    if args.stop_time is not None:
        nominal = nominal.with_overrides(stop_time=args.stop_time)
    plant = nominal.component("plant1")
    robot = plant.params()["robot"]  # the true parameters of the follower (a RobotParams dataclass)
    heavier = nominal.with_component(plant.with_params("robot", m=SCALE * robot.m, Iz=SCALE * robot.Iz))

    fig, ax = plt.subplots(figsize=(7, 4), layout="tight")
    for label, system in (("nominal", nominal), (f"{SCALE:g} x mass and inertia", heavier)):
        result = mwmr.run(system, engine=args.engine, progress=False)
        if not result.ok:
            print(f"{label}: {result.status}")
            return 1
        first = mwmr.metrics(result)["followers"][0]
        print(f"{label}: IAVE per wheel {[round(v, 3) for v in first['table3']['IAVE']]}, final formation error "
              f"{first['formation_error_final_m']:.2e} m")
        frame = result.to_pandas()  # indexed by time; pandas is optional (to_numpy() needs nothing)
        lx_d, ly_d, _ = system.component("mpc1").params()["mpc"].offset  # the desired offset, Eq. (23)
        error = ((frame["mpc1.lx"] - lx_d) ** 2 + (frame["mpc1.ly"] - ly_d) ** 2) ** 0.5  # Eq. (14) against it
        ax.semilogy(frame.index, error, label=label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("formation error [m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.savefig(out / "heavier_robot.png", dpi=100)
    print(f"wrote {out / 'heavier_robot.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
