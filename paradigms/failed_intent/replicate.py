"""`infantsim demo failed_intent`: the instructor's failed attempt, then the infant's
re-enactment of the intended act."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from infantsim.records import write_gif

from .acts import FAILED, MANIPULATE, TARGET
from .acts import HUMAN_GRIP, INFANT_GRIP, SLIP_GRIP, noisy
from .env import FailedIntentEnv, perform
from .toys import PART_SITE


def _play(env, agent, toy, frames, grip, caption, out):
    """Perform an act through the env, filming it with a caption; what the other agent saw."""
    film = []
    ok, seen = perform(env, agent, toy, frames, grip, film=film)
    for img in film:
        img = img.copy()
        cv2.putText(img, caption, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1)
        out.append(img)
    return seen


def demo(out: Path, seed: int = 0) -> None:
    """One simulated 18-month-old who has lived the experience schedule: it watches an
    adult fail on two new toys, infers the goal (Eq. 6-8, with its Like-Me
    correspondence), and does what its models choose: the target act or play."""
    from .experience import body_points, intent, live, perceive
    from .protocol import PARADIGM
    rng = np.random.default_rng(seed)
    p = PARADIGM.parameters({}, "demonstration_intention")
    learner, motor, body, _ = live(p, 18.0, rng)
    env = FailedIntentEnv(max_cycles=10**9)
    frames = []
    for toy in ("dumbbell", "cylinder"):
        watched, pts = [], []
        for kind, prog in FAILED[toy]:
            keys, grip = noisy(prog, rng, 0.002), SLIP_GRIP if kind == "slip" else HUMAN_GRIP
            seen = _play(env, "instructor", toy, keys, grip, f"adult tries ({kind}) and fails: {toy}",
                         frames)
            watched.append(perceive(seen, PART_SITE[toy]))
            pts.append(body_points(seen, "hand", rng))
        p_goal = body.correspondence(np.concatenate(pts)) * intent(learner, watched, p["intent"])
        pursue = p_goal > p["threshold"]
        prog = TARGET[toy] if pursue else MANIPULATE[toy]
        what = "pursues the inferred goal" if pursue else "plays with the toy"
        _play(env, "learner", toy, noisy(prog, rng, p["motor_noise"]), INFANT_GRIP,
              f"infant: P(goal) {p_goal:.2f}, {what}", frames)
        frames += [frames[-1]] * 8
    write_gif(out, frames, 50,
              caption="Failed intent (Meltzoff 1995), condition demonstration_intention, one "
              "simulated 18-month-old: the adult's failed attempts on a new toy, then what the "
              "infant does (its decision comes from its own models).",
              legend="Brown: the toy's fixed parts; blue: its moving parts; the hand is pale red, "
              "dark red while it grips. Top text: who acts, and the infant's P(target goal | "
              "watched), Eq. 8 times its Like-Me correspondence.")
