"""Random FMI call sequences on every FMU (run in a subprocess by test_call_sequences.py): any order of
setup, initialisation, steps with odd times and sizes, NaN/inf/huge values, wrongly typed or late parameters,
state get/set/serialize, reset and terminate.  Exit code 0 and the line "survived" mean the host lived."""

import math
import random
import sys

from orchestration.loop.fmu import ComponentError, FMUArchive, FMUComponent

BAD_REALS = (0.0, math.nan, math.inf, 1e308, -5.0)
BAD_TIMES = (0.0, 0.1, -1.0, 1e300)
BAD_STEPS = (0.01, 0.1, 0.0, -0.1, math.nan)


def main(fmu_dir: str, seed: int, trials: int, calls: int) -> None:
    from pathlib import Path

    archives = {p.stem: FMUArchive(p) for p in sorted(Path(fmu_dir).glob("*.fmu"))}
    rng = random.Random(seed)
    statuses = 0
    for trial in range(trials):
        name = rng.choice(sorted(archives))
        c = FMUComponent(archives[name], f"seq{trial}")
        c.instantiate()
        variables = archives[name].md.modelVariables
        reals = [v.valueReference for v in variables if v.type == "Real"]
        states = []
        for _ in range(calls):
            op = rng.randrange(11)
            try:
                if op == 0:
                    c.setup(0.0)
                elif op == 1:
                    c.enter_initialization()
                elif op == 2:
                    c.exit_initialization()
                elif op == 3:
                    c.do_step(rng.choice(BAD_TIMES), rng.choice(BAD_STEPS))
                elif op == 4:
                    c.get_real(reals)
                elif op == 5:
                    v = rng.choice(variables)
                    c.set_real([v.valueReference], [rng.choice(BAD_REALS)])  # any variable, any type
                elif op == 6:
                    states.append(c.get_state())
                elif op == 7 and states:
                    c.set_state(rng.choice(states))
                elif op == 8 and states:
                    c.set_state(c.deserialize_state(c.serialize_state(rng.choice(states))))
                elif op == 9:
                    c.reset()
                else:
                    c.terminate()
            except ComponentError:
                statuses += 1
        c.free()
    for a in archives.values():
        a.cleanup()
    print(f"survived {trials} instances x {calls} calls; {statuses} error statuses")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
