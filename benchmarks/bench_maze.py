"""Maze-world speed: learning time against maze size, decision and intent-update time,
env steps per second. Prints a table; --json FILE writes the numbers too."""

from __future__ import annotations

import argparse
import copy
import json
import platform
import sys

import numpy as np

from infantsim.stages import Stage
from infantsim.paradigms.maze_world.env import MazeWorldEnv
from infantsim.paradigms.maze_world.protocol import PARADIGM, imitate, instructor_run, train
from infantsim.paradigms.maze_world.replicate import SIZES, loglog_slope, scaling
from targets import best_of, print_targets


def decision_and_intent(seed: int = 0, first_pass: bool = False, repeats: int = 5):
    """Seconds per decision (Eq. 5) and per intent update (Eq. 8, per-step and
    accumulated) of a trained learner, the best of `repeats` passes. The learner keeps what
    depends only on its models between learning events, so the later passes read it;
    `first_pass=True` times each pass on a copy that has forgotten it
    (`Learner.model_changed`; its histograms keep their own caches, as at the base)."""
    p = PARADIGM.parameters({}, "standard")
    rng = np.random.default_rng(seed)
    learner, env, instructor, _ = train(p, Stage.INFERRING_INTENT, rng)
    # states the learner really meets when imitating, and transitions it really watches
    visits = []
    for g in range(len(env.layout.goals)):
        _, _, path = imitate(learner, env, g, rng)
        visits += [(s, g) for s in path]
    watched = []
    for _ in range(10):
        g = int(rng.choice(3, p=p["goal_prior"]))
        (states, actions), _ = instructor_run(env, instructor, g, rng)
        watched += list(zip(states[:-1], actions, states[1:]))
    act_rng = np.random.default_rng(1)
    learner.model_changed()
    fresh = [copy.deepcopy(learner) for _ in range(2 * repeats)] if first_pass else []

    def decide():
        lrn = fresh.pop() if first_pass else learner
        lrn.begin_episode()
        for s, g in visits:
            lrn.act(s, g, act_rng)

    def infer():
        lrn = fresh.pop() if first_pass else learner
        tracker = lrn.intent_tracker()
        for s, a, s2 in watched:
            lrn.intent(s, a, s2)
            tracker.update(s, a, s2)

    return best_of(decide, repeats) / len(visits), best_of(infer, repeats) / len(watched)


def env_steps_per_second(steps: int = 50_000) -> float:
    env = MazeWorldEnv("paper", max_cycles=10**9)
    env.reset(seed=0)
    acts = np.random.default_rng(0).integers(0, 5, (steps, 2)).tolist()
    def run():
        for a, b in acts:
            env.step({"instructor": a, "learner": b})
    return steps / best_of(run, 3)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="3 mazes per size instead of 10")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    args = ap.parse_args(argv)

    rows = scaling(SIZES, mazes=3 if args.quick else 10)
    slope = loglog_slope(rows, 100, 10_000)
    decision, intent = decision_and_intent()
    sps = env_steps_per_second()

    print("learning time (50 trajectories; P(a|s,g), P(s|g), P(g))")
    print(f"{'states':>8} {'mean s':>10} {'steps':>8} {'us/step':>8}")
    out_sizes = []
    for n in sorted({r[0] for r in rows}):
        sel = [r for r in rows if r[0] == n]
        t, k = float(np.mean([r[1] for r in sel])), float(np.mean([r[2] for r in sel]))
        out_sizes.append({"n_states": n, "seconds": t, "observed_steps": k})
        print(f"{n:>8} {t:>10.5f} {k:>8.0f} {t / k * 1e6:>8.2f}")
    table = [
        ("log-log slope, 10x10-100x100", f"{slope:.3f}", "<= 1.1", slope <= 1.1),
        ("decision (Eq. 5), us", f"{decision * 1e6:.1f}", "", None),
        ("intent update (Eq. 8 + accumulated), us", f"{intent * 1e6:.1f}", "", None),
        ("decision + intent update, us", f"{(decision + intent) * 1e6:.1f}", "<= 100",
         (decision + intent) * 1e6 <= 100),
        ("env steps per second", f"{sps:,.0f}", ">= 20,000", sps >= 20_000),
    ]
    print()
    status = print_targets(table)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"scaling": out_sizes, "slope_10x10_100x100": slope,
                       "decision_us": decision * 1e6, "intent_update_us": intent * 1e6,
                       "env_steps_per_second": sps, "python": sys.version.split()[0],
                       "machine": platform.machine()}, f, indent=2)
    return status


if __name__ == "__main__":
    sys.exit(main())
