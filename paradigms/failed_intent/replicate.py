"""`infantsim demo failed_intent`: the instructor's failed attempt, then the infant's
re-enactment of the intended act."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from infantsim.records import DemoTrial, write_gif

from .acts import FAILED, MANIPULATE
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


def demo(out: Path, seed: int = 0) -> DemoTrial:
    """One simulated 18-month-old who has lived the experience schedule: it watches an
    adult fail on two new toys, infers the goal (Eq. 6-8, with its Like-Me
    correspondence), and does what its models choose: it pursues the goal with its own
    commands (planned by Eq. 5, corrected in the physics), or plays. Returned with, at each
    frame, P(goal) for each toy from the attempts watched so far."""
    from .experience import TARGET_GOAL, body_points, intent, live, perceive, try_and_correct
    from .protocol import PARADIGM
    rng = np.random.default_rng(seed)
    p = PARADIGM.parameters({}, "demonstration_intention")
    learner, body, _, _ = live(p, 18.0, rng)
    env = FailedIntentEnv(max_cycles=10**9)
    toys = ("dumbbell", "prong")
    frames, belief, now = [], [], [None] * len(toys)
    for t, toy in enumerate(toys):
        watched, pts = [], []
        for kind, prog in FAILED[toy]:
            keys, grip = noisy(prog, rng, 0.002), SLIP_GRIP if kind == "slip" else HUMAN_GRIP
            seen = _play(env, "instructor", toy, keys, grip, f"adult tries ({kind}) and fails: {toy}",
                         frames)
            belief += [tuple(now)] * (len(frames) - len(belief))
            watched.append(perceive(seen, PART_SITE[toy]))
            pts.append(body_points(seen, "hand", rng))
            # the belief after this attempt, as the decision below reads it after the last
            now[t] = float(body.correspondence(np.concatenate(pts))
                           * intent(learner, watched, p["intent"]))
        p_goal = now[t]
        film = []
        if p_goal > p["threshold"]:
            res = try_and_correct(env, toy, learner, TARGET_GOAL, p, rng, film=film)
            what = (f"its own means, {res['attempts']} attempts, "
                    f"{'done' if res['done'] else 'not done'}")
        else:
            _play(env, "learner", toy, noisy(MANIPULATE[toy], rng, p["motor_noise"]), INFANT_GRIP,
                  "", film)
            what = "plays with the toy"
        for img in film:
            img = img.copy()
            cv2.putText(img, f"infant: P(goal) {p_goal:.2f}, {what}", (4, 14),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1)
            frames.append(img)
        frames += [frames[-1]] * 8
        belief += [tuple(now)] * (len(frames) - len(belief))
    shown = write_gif(out, frames, 50,
              caption="Failed intent (Meltzoff 1995), condition demonstration_intention, one "
              "simulated 18-month-old: the adult's failed attempts on a new toy, then what the "
              "infant does (its decision and its commands come from its own models).",
              legend="Brown: the toy's fixed parts; blue: its moving parts; the hand is pale red, "
              "dark red while it grips. Top text: who acts, and the infant's P(target goal | "
              "watched), Eq. 8 times its Like-Me correspondence.")
    return DemoTrial(shown, f"P(the adult's goal | attempts watched), Eq. 8 x Like-Me; the "
                     f"infant pursues it above {p['threshold']:g}",
                     toys, tuple(belief))
