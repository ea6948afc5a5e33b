"""Arm geometry and the instructor's movement styles, as joint-angle programs.

Frontal view of an actor at a table, in the actor's local frame (metres): table top at
y = 0, shoulders at (-0.2, 0.7) and (0.2, 0.7), upper arm and forearm 0.35 m each. A box
0.3 x 0.2 m rests with its centre at (0, 0.1); its sides, at mid-height, are the grasp
points. A program is a (frames x 4) array of joint angles: left shoulder, left elbow,
right shoulder, right elbow, one row per 1/40 s control frame.

Lift styles (the instructor's habits; ours): which hands (right, left, both) x elbow
posture (down: elbows out and below the hand path; up: the other arm configuration for the
same hand path) x approach (high: from above; low: along the table). Every style lifts
the box to chest height (y = 0.55). The instructor picks each factor with the
probabilities in `HANDS`, `ELBOW` and `APPROACH`. Its lifts still miss the goal now and
then, from its own motor noise (protocol.py).
"""

from __future__ import annotations

import math

import numpy as np

SHOULDERS = ((-0.2, 0.7), (0.2, 0.7))
L1 = L2 = 0.35
BOX_W, BOX_H = 0.3, 0.2
REST = ((-0.35, 0.3), (0.35, 0.3))
CHEST = 0.55
FPS = 40
APPROACH_FRAMES, GRASP_FRAMES, LIFT_FRAMES, HOLD_FRAMES = 20, 4, 40, 8
FRAMES = APPROACH_FRAMES + GRASP_FRAMES + LIFT_FRAMES + HOLD_FRAMES

HANDS = {"right": 0.5, "both": 0.3, "left": 0.2}
APPROACH = {"high": 0.75, "low": 0.25}
ELBOW = {"down": 0.7, "up": 0.3}
STYLES = tuple(f"{h}_{e}_{a}" for h in HANDS for e in ELBOW for a in APPROACH)
PUSHES = ("forward", "left", "right")


def style_weights(styles) -> np.ndarray:
    w = []
    for s in styles:
        h, e, a = s.split("_")
        w.append(HANDS[h] * ELBOW[e] * APPROACH[a])
    w = np.array(w)
    return w / w.sum()


def ik(target, shoulder, side: int, elbow: str = "down") -> tuple[float, float]:
    """Joint angles (shoulder, elbow) that put the hand at target. With elbow "down" the
    elbows point outwards; "up" is the other solution."""
    x, y = target[0] - shoulder[0], target[1] - shoulder[1]
    r2 = min(x * x + y * y, (L1 + L2 - 1e-6) ** 2)
    d = max(-1.0, min(1.0, (r2 - L1 * L1 - L2 * L2) / (2 * L1 * L2)))
    t2 = -side * math.acos(d) * (1 if elbow == "down" else -1)
    t1 = math.atan2(y, x) - math.atan2(L2 * math.sin(t2), L1 + L2 * math.cos(t2))
    return t1, t2


def fk(t1: float, t2: float, shoulder, scale: float = 1.0) -> tuple[float, float]:
    """Hand position for joint angles, with limb lengths scaled by `scale`."""
    return (shoulder[0] + scale * (L1 * math.cos(t1) + L2 * math.cos(t1 + t2)),
            shoulder[1] + scale * (L1 * math.sin(t1) + L2 * math.sin(t1 + t2)))


def _smooth(n: int) -> np.ndarray:
    """Minimum-jerk profile from 0 to 1 over n frames."""
    u = np.linspace(0.0, 1.0, n)
    return 10 * u**3 - 15 * u**4 + 6 * u**5


def _segment(a, b, n):
    s = _smooth(n)[:, None]
    return np.asarray(a) + s * (np.asarray(b) - np.asarray(a))


def hand_path(side: int, approach: str, active: bool) -> np.ndarray:
    """(FRAMES x 2) hand positions of one arm (side -1 left, +1 right)."""
    rest = np.array(REST[0 if side < 0 else 1])
    if not active:
        return np.repeat(rest[None], FRAMES, axis=0)
    grasp = np.array([side * BOX_W / 2, BOX_H / 2])
    via = np.array([side * 0.25, 0.45]) if approach == "high" else np.array([side * 0.32, 0.06])
    half = APPROACH_FRAMES // 2
    top = np.array([side * BOX_W / 2, CHEST])
    return np.concatenate([_segment(rest, via, half), _segment(via, grasp, APPROACH_FRAMES - half),
                           np.repeat(grasp[None], GRASP_FRAMES, axis=0),
                           _segment(grasp, top, LIFT_FRAMES), np.repeat(top[None], HOLD_FRAMES, axis=0)])


def lift_program(style: str) -> np.ndarray:
    """The noise-free joint-angle program of a lift style."""
    hands, elbow, approach = style.split("_")
    cols = []
    for k, side in enumerate((-1, 1)):
        active = hands == "both" or (hands == "left") == (side < 0)
        path = hand_path(side, approach, active)
        cols.append(np.array([ik(p, SHOULDERS[k], side, elbow if active else "down") for p in path]))
    return np.concatenate(cols, axis=1)


def shift(program: np.ndarray, lags, gains=(1.0, 1.0)) -> np.ndarray:
    """Execution noise: each arm runs `lag` seconds late (or early), its excursion from the
    first frame scaled by `gain`. Frames are interpolated."""
    out = np.empty_like(program)
    t = np.arange(len(program)) / FPS
    for k in range(2):
        for j in range(2):
            c = 2 * k + j
            col = np.interp(t - lags[k], t, program[:, c])
            out[:, c] = program[0, c] + gains[k] * (col - program[0, c])
    return out


# ---- pushes (top view of the table, one arm) ----------------------------------------
PUSH_SHOULDER = (0.0, -0.45)


def push_hand_path(direction: str) -> np.ndarray:
    """Hand path of a push: to the side of the box opposite the push, then 0.1 m through."""
    d = {"forward": (0.0, 1.0), "left": (-1.0, 0.0), "right": (1.0, 0.0)}[direction]
    rest = np.array([0.15, -0.25])
    contact = -np.array(d) * 0.1           # box centre at the origin, 0.15 m wide
    via = np.array([contact[0] - 0.04 * d[0], -0.17])     # come round the box, not through it
    end = contact + np.array(d) * 0.12
    return np.concatenate([_segment(rest, via, 8), _segment(via, contact, 8),
                           np.repeat(contact[None], 4, axis=0), _segment(contact, end, 20)])


def push_program(direction: str) -> np.ndarray:
    return np.array([ik(p, PUSH_SHOULDER, 1) for p in push_hand_path(direction)])
