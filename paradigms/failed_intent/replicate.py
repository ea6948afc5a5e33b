"""`infantsim demo failed_intent`: the instructor's failed attempt, then the infant's
re-enactment of the intended act."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from infantsim.records import write_gif

from .acts import FAILED, TARGET
from .env import draw_scene
from .acts import HUMAN_GRIP, INFANT_GRIP, SLIP_GRIP, noisy
from .toys import Scene


def _play(toy, frames, grip, caption, out):
    s = Scene(toy)
    s.hand.position = (frames[0].x, frames[0].y)
    for k, (target, g) in enumerate(s.hand_path(frames)):
        s.step_frame(target, g, grip)
        if k % 2 == 0:
            img = draw_scene(s).copy()
            cv2.putText(img, caption, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.38, (0, 0, 0), 1)
            out.append(img)
    return s


def demo(out: Path, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    frames = []
    for toy in ("dumbbell", "cylinder"):
        for kind, prog in FAILED[toy][:2]:
            _play(toy, noisy(prog, rng, 0.002), SLIP_GRIP if kind == "slip" else HUMAN_GRIP,
                  f"adult tries ({kind}) and fails: {toy}", frames)
        s = _play(toy, noisy(TARGET[toy], rng, 0.004), INFANT_GRIP, f"18-month-old re-enacts the goal: {toy}", frames)
        frames += [frames[-1]] * 8
        assert s is not None
    write_gif(out, frames, 50)
