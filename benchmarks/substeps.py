"""Failed intent's physics resolution: how often scripted acts reach the target state at
3 to 10 physics steps per control frame (the toolkit uses 6). Why fewer steps are not a
speed-up but another model (issue 15). Prints a table; about 10 s.

    python benchmarks/substeps.py [--acts 40] [--steps 3 4 5 6 10]

For each toy: the target act, the failed attempts and the manipulation of Meltzoff
(1995), each with a little keyframe noise (SD 3 mm), with the adult's grip (a slipping
one for the dumbbell's failed attempts) and the infant's; the same noise at every step
count (one seed), so the columns differ by the physics alone.
"""

from __future__ import annotations

import argparse

import numpy as np

import infantsim.paradigms.failed_intent.toys as toys
from infantsim.paradigms.failed_intent.acts import (FAILED, HUMAN_GRIP, INFANT_GRIP, MANIPULATE,
                                                    SLIP_GRIP, TARGET, noisy)


def success(substeps: int, acts: int, seed: int = 5) -> dict[tuple[str, str], float]:
    """(toy, program) -> share of acts whose toy ends in its target state."""
    saved = toys.SUBSTEPS, toys.DT
    toys.SUBSTEPS, toys.DT = substeps, 1.0 / (toys.FPS * substeps)
    try:
        rng, out = np.random.default_rng(seed), {}
        for toy in toys.TOYS:
            for name, programs in (("target", [("target", TARGET[toy])]), ("failed", FAILED[toy]),
                                   ("manipulate", [("manipulate", MANIPULATE[toy])])):
                ok = []
                for i in range(acts):
                    kind, frames = programs[i % len(programs)]
                    for grip in (SLIP_GRIP if kind == "slip" else HUMAN_GRIP, INFANT_GRIP):
                        scene = toys.Scene(toy)
                        scene.run(noisy(frames, rng, 0.003), grip)
                        ok.append(scene.target_act())
                out[toy, name] = float(np.mean(ok))
        return out
    finally:
        toys.SUBSTEPS, toys.DT = saved


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--acts", type=int, default=40, help="acts per program and grip")
    ap.add_argument("--steps", type=int, nargs="+", default=[3, 4, 5, 6, 10])
    args = ap.parse_args(argv)
    cols = {n: success(n, args.acts) for n in args.steps}
    print("| toy | program | " + " | ".join(f"{n} steps" for n in args.steps) + " |")
    print("| --- | --- |" + " --- |" * len(args.steps))
    for key in cols[args.steps[0]]:
        print(f"| {key[0]} | {key[1]} | " + " | ".join(f"{cols[n][key]:.2f}" for n in args.steps) + " |")


if __name__ == "__main__":
    main()
