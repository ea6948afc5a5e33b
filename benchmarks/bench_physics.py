"""Physics paradigms: one object-lift subject on one core, and env steps per second of
the pymunk envs. Prints a table; --json FILE writes the numbers too."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from infantsim.lab import registry
from infantsim.lab.runner import plan, run_one
from infantsim.threads import single_threaded
from infantsim.paradigms.body_babbling.env import BodyBabblingEnv
from infantsim.paradigms.object_lift.env import ObjectLiftEnv
from infantsim.paradigms.object_lift.motions import lift_program


def steps_per_second(env, actions, n: int) -> float:
    env.reset(seed=0)
    t = time.perf_counter()
    for i in range(n):
        if not env.agents:
            env.reset(seed=i)
        env.step(actions[i % len(actions)])
    return n / (time.perf_counter() - t)


def subject_seconds(paradigm: str, condition: str, n: int) -> list[float]:
    """Seconds per simulated subject, one at a time on this core."""
    out = []
    for s in plan(registry.get(paradigm), n, 0, conditions=[condition]):
        t = time.perf_counter()
        run_one(s)
        out.append(time.perf_counter() - t)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--subjects", type=int, default=3, help="subjects of each paradigm to time")
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args(argv)
    single_threaded()
    times = subject_seconds("object_lift", "frames_differ", args.subjects)
    rng = np.random.default_rng(0)
    bb = steps_per_second(BodyBabblingEnv(max_cycles=10**9),
                          [{"learner": int(a)} for a in rng.integers(0, 9, 1000)], 20_000)
    prog = lift_program("both_down_high")
    ol = steps_per_second(ObjectLiftEnv(), [{"instructor": r, "learner": r} for r in prog], 5_000)
    fi_times = subject_seconds("failed_intent", "demonstration_intention", args.subjects)
    rows = [("object-lift subject (25 demos, 40 tries), s, worst of "
             f"{len(times)}", f"{max(times):.2f}", "<= 10", max(times) <= 10),
            (f"failed-intent subject (5 toys), s, worst of {len(fi_times)}", f"{max(fi_times):.2f}",
             "<= 5", max(fi_times) <= 5),
            ("body_babbling env steps per second", f"{bb:,.0f}", "", None),
            ("object_lift env steps per second (2 scenes)", f"{ol:,.0f}", "", None)]
    from targets import print_targets
    status = print_targets(rows)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"object_lift_subject_seconds": times, "failed_intent_subject_seconds": fi_times,
                       "body_babbling_steps_per_second": bb,
                       "object_lift_steps_per_second": ol}, f, indent=2)
    return status


if __name__ == "__main__":
    sys.exit(main())
