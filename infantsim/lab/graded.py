"""Are the age effects graded, and how do they move with the prior odds? (issue 26)

`python -m infantsim.lab.graded [--odds 0.5 1 2] [--seed S] [--workers W] [--out DIR]`
runs, at each prior odds of the Learner's one rule (`--set prior_odds=`), the age effects
the default battery showed before the graded rule:

* maze: per-step intent accuracy at the paradigm's default ages (rises);
* failed intent: target acts after the demonstration of an intention at 12, 15, 18 and
  24 months, 16 per age (rises from 12 to 18 months);
* gaze following: correct first looks after an eyes-closed turn at the default ages,
  default N (falls);
* facial imitation: the associative account's matching contrast at 0, 3 and 6 weeks,
  default N (rises), and AIM over associative at birth.

For each effect: the means by age, its rise (last age minus first, signed so that the
expected direction is positive), whether the direction holds, and the largest step
between neighbouring ages as a share of the rise ("graded" when at most 0.6; the bar of
issue 26, set in the issue before any result). The design is fixed here, before any
result: the paradigms' own default ages and N, failed intent's sweep ages of the README.
It prints a markdown table and writes `graded.csv` (atomically) to DIR.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.lab.runner import batch
from infantsim.lab.sensitivity import write_and_print

GRADED_SHARE = 0.6      # issue 26's bar: no step between neighbouring ages over 60% of the rise
FI_AGES = (12.0, 15.0, 18.0, 24.0)
FACIAL_AGES = (0.0, 0.69, 1.38)

# (effect, paradigm, measure, condition, ages (None: default), N (None: default), sign)
EFFECTS = (
    ("maze intent rises", "maze_world", "intent_accuracy", None, None, None, 1),
    ("failed intent DI rises", "failed_intent", "target_acts", "demonstration_intention", FI_AGES, 16, 1),
    ("gaze eyes-closed falls", "gaze_following", "prop_correct", "eyes_closed", None, None, -1),
    ("facial associative rises", "facial_imitation", "matching_contrast", "associative", FACIAL_AGES, None, 1),
)


def effect_row(subjects: pd.DataFrame, measure: str, sign: int) -> dict:
    """The means by age, the signed rise, and the largest neighbouring step's share of it."""
    m = subjects.groupby("age_months")[measure].mean().sort_index()
    steps = sign * np.diff(m.to_numpy())
    rise = sign * float(m.iloc[-1] - m.iloc[0])
    share = float(steps.max() / rise) if rise > 0 else float("nan")
    return {"means by age": ", ".join(f"{a:g}: {v:.2f}" for a, v in m.items()),
            "rise": rise, "direction holds": rise > 0,
            "largest step share": share, "graded": bool(rise > 0 and share <= GRADED_SHARE)}


def rows(odds: float, seed: int, workers: int | None) -> list[dict]:
    out = []
    for name, paradigm, measure, cond, ages, n, sign in EFFECTS:
        from infantsim.lab import registry
        p = registry.get(paradigm)
        conds = [cond] if cond else None
        s = batch(paradigm, n or p.default_n, seed, ages, conds, workers, prior_odds=odds)[0]
        out.append({"prior odds": odds, "effect": name, **effect_row(s, measure, sign)})
        if paradigm == "facial_imitation":
            aim = batch(paradigm, n or p.default_n, seed, (0.0,), ["aim"], workers, prior_odds=odds)[0]
            d = float(aim[measure].mean() - s.loc[s.age_months == 0.0, measure].mean())
            out.append({"prior odds": odds, "effect": "facial AIM over associative at birth",
                        "means by age": f"0: difference {d:.2f}", "rise": d,
                        "direction holds": d > 0, "largest step share": float("nan"),
                        "graded": float("nan")})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m infantsim.lab.graded", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--odds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--out", default="graded")
    a = ap.parse_args(argv)
    if any(not (o >= 0) for o in a.odds):
        ap.error("--odds must be numbers >= 0")
    table = [r for o in a.odds for r in rows(o, a.seed, a.workers)]
    write_and_print(pd.DataFrame(table), Path(a.out) / "graded.csv", "{:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
