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
result: the paradigms' own default ages and N, failed intent's sweep ages of docs/development.md.
It prints a markdown table and writes `graded.csv` (atomically) to DIR.

Two additions made after the first table was seen (issue 26), to tell a shape from its
measurement; neither changes a verdict:

* "share 95% CI": the largest step share's percentile interval over 2,000 bootstrap
  resamples of the subjects within each age (a resample whose rise is not positive counts
  as an infinite share), and "P(graded)", the share of resamples that meet the bar. At 16
  per cell a cell mean's standard error is about a quarter of a step, and the point
  verdict alone cannot say whether a curve is graded;
* "maze intent rises, monthly": the maze at every month from birth to 6 months, to show
  whether the default ages' birth-to-3-months step is a switch or the grid.

`--subjects N` runs every effect at N per cell instead of the paradigm's default.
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
MAZE_MONTHLY = (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)   # added after the first table (see above)
BOOTSTRAP = 2000        # resamples for the share's interval (ours; a percentile CI's usual size)

# (effect, paradigm, measure, condition, ages (None: default), N (None: default), sign)
EFFECTS = (
    ("maze intent rises", "maze_world", "intent_accuracy", None, None, None, 1),
    ("maze intent rises, monthly", "maze_world", "intent_accuracy", None, MAZE_MONTHLY, None, 1),
    ("failed intent DI rises", "failed_intent", "target_acts", "demonstration_intention", FI_AGES, 16, 1),
    ("gaze eyes-closed falls", "gaze_following", "prop_correct", "eyes_closed", None, None, -1),
    ("facial associative rises", "facial_imitation", "matching_contrast", "associative", FACIAL_AGES, None, 1),
)


def largest_share(means: np.ndarray, sign: int) -> float:
    """The largest step between neighbouring ages as a share of the signed rise (inf when
    the rise is not positive)."""
    rise = sign * float(means[-1] - means[0])
    return float(np.max(sign * np.diff(means)) / rise) if rise > 0 else float("inf")


def effect_row(subjects: pd.DataFrame, measure: str, sign: int,
               rng: np.random.Generator) -> dict:
    """The means by age, the signed rise, the largest neighbouring step's share of it, and
    that share's bootstrap interval (subjects resampled within each age)."""
    m = subjects.groupby("age_months")[measure].mean().sort_index()
    rise = sign * float(m.iloc[-1] - m.iloc[0])
    share = largest_share(m.to_numpy(), sign)
    cells = [subjects.loc[subjects.age_months == a, measure].to_numpy(float) for a in m.index]
    boot = np.array([largest_share(np.array([rng.choice(c, c.size).mean() for c in cells]), sign)
                     for _ in range(BOOTSTRAP)])
    lo, hi = (float(np.quantile(boot, q, method="inverted_cdf")) for q in (0.025, 0.975))
    return {"means by age": ", ".join(f"{a:g}: {v:.2f}" for a, v in m.items()),
            "rise": rise, "direction holds": rise > 0,
            "largest step share": share if rise > 0 else float("nan"),
            "share 95% CI": f"[{lo:.2f}, {hi:.2f}]",
            "P(graded)": float(np.mean(boot <= GRADED_SHARE)),
            "graded": bool(rise > 0 and share <= GRADED_SHARE)}


def rows(odds: float, seed: int, workers: int | None, subjects: int | None = None) -> list[dict]:
    from infantsim.lab import registry
    out = []
    for i, (name, paradigm, measure, cond, ages, n, sign) in enumerate(EFFECTS):
        p = registry.get(paradigm)
        conds = [cond] if cond else None
        n = subjects or n or p.default_n
        s = batch(paradigm, n, seed, ages, conds, workers, prior_odds=odds)[0]
        rng = np.random.default_rng([seed, i, int(round(odds * 1000))])
        out.append({"prior odds": odds, "effect": name, "N per cell": n,
                    **effect_row(s, measure, sign, rng)})
        if paradigm == "facial_imitation":
            aim = batch(paradigm, n, seed, (0.0,), ["aim"], workers, prior_odds=odds)[0]
            d = float(aim[measure].mean() - s.loc[s.age_months == 0.0, measure].mean())
            out.append({"prior odds": odds, "effect": "facial AIM over associative at birth",
                        "N per cell": n, "means by age": f"0: difference {d:.2f}", "rise": d,
                        "direction holds": d > 0, "largest step share": float("nan"),
                        "share 95% CI": "", "P(graded)": float("nan"), "graded": float("nan")})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m infantsim.lab.graded", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--odds", type=float, nargs="+", default=[0.5, 1.0, 2.0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--subjects", type=int, default=None)
    ap.add_argument("--out", default="graded")
    a = ap.parse_args(argv)
    if any(not (o >= 0) for o in a.odds) or (a.subjects is not None and a.subjects < 2):
        print("graded: --odds must be numbers >= 0 and --subjects at least 2; "
              "fix the value and rerun", file=sys.stderr)
        return 2
    table = [r for o in a.odds for r in rows(o, a.seed, a.workers, a.subjects)]
    write_and_print(pd.DataFrame(table), Path(a.out) / "graded.csv", "{:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
