"""One figure style for every figure the toolkit writes: sizes, colours, words for the
variable names, offset error bars, and saving without clipping.

Use `figure()` for a new figure, `words()` for any label built from a variable or
condition name, `offsets()` to keep error bars of several groups apart, and `save()`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RC = {"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8,
      "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.spines.top": False,
      "axes.spines.right": False, "figure.dpi": 110, "savefig.dpi": 110}

# colour-blind-safe (Okabe & Ito 2008): one colour per role, the same in every figure
COLOURS = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000")
INSTRUCTOR, LEARNER, WALL, TRUE = "#D55E00", "#0072B2", "#8C6D46", "#D55E00"

WORDS = {
    "target_acts": "target acts (0-5)", "prop_correct": "proportion of correct first looks",
    "looking_score": "looking score (-4 to 4)", "p_follow": "P(she acts on what she turned to)",
    "imitation_success": "share of goals reached", "intent_accuracy": "intent accuracy",
    "matching_contrast": "matching contrast", "age_months": "age (months)",
    "demonstration_target": "demonstration of the target act (DT)",
    "demonstration_intention": "demonstration of the intention (DI)",
    "adult_manipulation": "adult manipulation (AM)", "baseline": "baseline",
    "device": "device (failed attempts by a machine)", "eyes_open": "eyes open",
    "eyes_closed": "eyes closed", "blindfold": "blindfold", "headband": "headband",
    "aim": "AIM (supramodal map at birth)", "associative": "associative (learned map)",
}


def words(name) -> str:
    """A variable or condition name in words (the name itself, spaced, if unknown)."""
    return WORDS.get(str(name), str(name).replace("_", " "))


def figure(*args, **kwargs):
    """plt.subplots with the house style."""
    plt.rcParams.update(RC)
    kwargs.setdefault("constrained_layout", True)
    return plt.subplots(*args, **kwargs)


def offsets(n: int, width: float) -> list[float]:
    """x offsets that keep n groups' error bars apart, centred on 0."""
    if n <= 1:
        return [0.0]
    step = width / (n - 1)
    return [-width / 2 + i * step for i in range(n)]


def save(fig, path: Path) -> None:
    """Write a figure as PNG (atomically), with nothing clipped."""
    from infantsim.records import save_figure
    save_figure(fig, Path(path))
