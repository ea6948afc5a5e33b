"""Motor programs for each toy: the target act, failed attempts, manipulation."""

from __future__ import annotations

from .toys import Keyframe as K

HUMAN_GRIP, SLIP_GRIP, INFANT_GRIP = 20.0, 3.0, 20.0    # N: a slip is a 3 N grip
PERIOD = 20.0                               # seconds of response per toy
DEMOS = {"demonstration_target": "target", "demonstration_intention": "failed",
         "adult_manipulation": "manipulate", "baseline": None, "device": "failed"}
THRESHOLDS = (0.3, 0.4, 0.5, 0.6, 0.7)      # the sweep of the decision threshold


def sweep_measure(th: float) -> str:
    return f"target_acts_threshold_{int(round(th * 100))}"


def noisy(frames, rng, sd: float):
    """A motor program with Gaussian noise (SD `sd` m) on every keyframe's position."""
    return [K(k.t, k.x + rng.normal(0, sd), k.y + rng.normal(0, sd), k.grip) for k in frames]

# the successful act of each toy: (keyframes)
TARGET = {
    "dumbbell": [K(0, -0.2, 0.15, False), K(0.6, 0.045, 0.02, False), K(0.8, 0.045, 0.02, True),
                 K(1.6, 0.25, 0.02, True), K(1.8, 0.25, 0.05, False)],
    "box": [K(0, -0.1, 0.3, False), K(0.6, 0.0, 0.2, False), K(1.2, 0.0, 0.045, False),
            K(1.5, 0.0, 0.045, False), K(1.8, 0.0, 0.25, False)],
    "prong": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.035, False), K(0.8, -0.15, 0.035, True),
              K(1.6, 0.07, 0.26, True), K(2.0, 0.07, 0.222, True), K(2.2, 0.07, 0.222, False),
              K(2.5, -0.1, 0.3, False)],
    "cylinder": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.008, False), K(0.8, -0.15, 0.008, True),
                 K(1.6, 0.1, 0.16, True), K(1.9, 0.1, 0.14, True), K(2.0, 0.1, 0.14, False),
                 K(2.3, -0.1, 0.3, False)],
    "square": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.0075, False), K(0.8, -0.15, 0.0075, True),
               K(1.6, 0.1, 0.1, True), K(2.1, 0.1, 0.01, True), K(2.2, 0.1, 0.01, False),
               K(2.5, -0.1, 0.3, False)],
}


def _shift(frames, i_from: int, dx: float = 0.0, dy: float = 0.0):
    return [K(k.t, k.x + (dx if i >= i_from else 0), k.y + (dy if i >= i_from else 0), k.grip)
            for i, k in enumerate(frames)]


# failed attempts (Meltzoff 1995): hands slip, over-shoot, under-shoot. A failed attempt is
# the target act's program with a displaced end, or with a grip too weak to hold.
FAILED = {
    "dumbbell": [("slip", TARGET["dumbbell"]), ("slip", TARGET["dumbbell"]), ("slip", TARGET["dumbbell"])],
    "box": [("over", _shift(TARGET["box"], 1, dx=0.05)), ("under", _shift(TARGET["box"], 2, dy=0.07)),
            ("over", _shift(TARGET["box"], 1, dx=-0.05))],
    "prong": [("over", _shift(TARGET["prong"], 3, dx=-0.055)), ("under", _shift(TARGET["prong"], 3, dx=-0.045, dy=0.03)),
              ("over", _shift(TARGET["prong"], 3, dx=-0.055))],
    "cylinder": [("over", _shift(TARGET["cylinder"], 3, dx=0.05)), ("under", _shift(TARGET["cylinder"], 3, dx=-0.05)),
                 ("over", _shift(TARGET["cylinder"], 3, dx=0.05))],
    "square": [("over", _shift(TARGET["square"], 3, dx=0.035)), ("under", _shift(TARGET["square"], 3, dx=-0.035)),
               ("over", _shift(TARGET["square"], 3, dx=0.035))],
}

# adult manipulation: the same time with the toy, not towards the goal
MANIPULATE = {
    "dumbbell": [K(0, -0.2, 0.15, False), K(0.6, 0.045, 0.02, False), K(0.8, 0.045, 0.02, True),
                 K(1.2, 0.04, 0.03, True), K(1.6, 0.045, 0.02, True), K(1.8, 0.045, 0.05, False)],
    "box": [K(0, -0.1, 0.3, False), K(0.6, -0.11, 0.11, False), K(1.2, -0.09, 0.17, False),
            K(1.5, -0.12, 0.11, False), K(1.8, -0.1, 0.25, False)],
    "prong": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.035, False), K(0.8, -0.15, 0.035, True),
              K(1.6, -0.3, 0.1, True), K(2.0, -0.3, 0.04, True), K(2.2, -0.3, 0.04, False), K(2.5, -0.1, 0.3, False)],
    "cylinder": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.008, False), K(0.8, -0.15, 0.008, True),
                 K(1.6, -0.3, 0.1, True), K(1.9, -0.3, 0.03, True), K(2.0, -0.3, 0.03, False), K(2.3, -0.1, 0.3, False)],
    "square": [K(0, -0.2, 0.15, False), K(0.6, -0.15, 0.0075, False), K(0.8, -0.15, 0.0075, True),
               K(1.6, -0.3, 0.1, True), K(2.1, -0.3, 0.01, True), K(2.2, -0.3, 0.01, False), K(2.5, -0.1, 0.3, False)],
}


def familiar_target(toy) -> list:
    """The target act of a familiarisation toy: carry the block onto its site."""
    bx, sx, sy = toy.block_x, toy.site_x, toy.site_y
    top = max(sy, 0.07) + 0.06
    return [K(0, bx - 0.05, 0.15, False), K(0.5, bx, 0.016, False), K(0.7, bx, 0.016, True),
            K(1.2, bx, top, True), K(1.7, sx, top, True), K(2.1, sx, sy + 0.017, True),
            K(2.2, sx, sy + 0.017, False), K(2.5, sx - 0.1, 0.25, False)]


def familiar_manipulate(toy) -> list:
    """Handling a familiarisation toy for as long, away from its site."""
    bx = toy.block_x
    return [K(0, bx - 0.05, 0.15, False), K(0.5, bx, 0.016, False), K(0.7, bx, 0.016, True),
            K(1.2, bx - 0.04, 0.09, True), K(1.7, bx + 0.02, 0.06, True), K(2.1, bx - 0.02, 0.016, True),
            K(2.2, bx - 0.02, 0.016, False), K(2.5, bx - 0.1, 0.25, False)]
