"""How often gaze following's age contrasts hold over seeds (issue 11): the default design
(4 conditions, 8 ages) at 32 per cell, at seeds A..B-1, for each setting given; the
contrasts use 8 to 18 months (24 months is run but not in them). Prints a markdown
table, one row per setting.

    python -m infantsim.lab.gaze_seeds --seeds 0:10 \\
        --setting "" --setting "prior_odds=0.5 self_closed_share=0 self_covered_share=0"
"""

from __future__ import annotations

import argparse
import warnings

import numpy as np
from scipy import stats

from ..errors import InfantsimError
from . import registry
from .runner import batch

AGES = (8.0, 9.0, 10.0, 11.0, 12.0, 14.0, 18.0)


def _cell(s, condition, age):
    return s[(s.condition == condition) & (s.age_months == age)]


def greater(s, a, b, age) -> bool:
    """a > b at this age on the looking score (Welch's t, p < .05)."""
    with warnings.catch_warnings():     # eyes-open cells are often all 4s: scipy warns, rightly
        warnings.simplefilter("ignore", RuntimeWarning)
        r = stats.ttest_ind(_cell(s, a, age).looking_score, _cell(s, b, age).looking_score,
                            equal_var=False)
    return bool(r.statistic > 0 and r.pvalue < 0.05)


def contrasts(s) -> dict:
    """Issue 11's bar on one subjects table: the main contrasts and the three fine ones."""
    pc = s.groupby(["condition", "age_months"]).prop_correct.mean()
    m = np.array([pc["eyes_closed", a] for a in AGES])
    fall = m[0] - m[-1]
    d = lambda a, b, age: pc[a, age] - pc[b, age]  # noqa: E731
    return {
        "open > closed at 10, 11": all(greater(s, "eyes_open", "eyes_closed", a) for a in (10.0, 11.0)),
        "headband > blindfold at 14, 18": all(greater(s, "headband", "blindfold", a) for a in (14.0, 18.0)),
        "graded fall": bool(fall > 0.1 and (-np.diff(m)).max() <= 0.6 * fall),
        "9 < 11 months": bool(d("eyes_open", "eyes_closed", 9.0) < d("eyes_open", "eyes_closed", 11.0)),
        "headband 12 < 14, 18": bool(all(d("headband", "blindfold", 12.0) < d("headband", "blindfold", a)
                                         for a in (14.0, 18.0))),
        "fall": float(fall),
        "closed 12-18": float(np.mean([pc["eyes_closed", a] for a in (12.0, 14.0, 18.0)])),
    }


def _seeds(text: str) -> tuple[int, int]:
    a, sep, b = text.partition(":")
    if not (sep and a.isdigit() and b.isdigit() and int(a) < int(b)):
        raise argparse.ArgumentTypeError(f"expected A:B with whole numbers A < B, got {text!r}")
    return int(a), int(b)


FINE = ("graded fall", "9 < 11 months", "headband 12 < 14, 18")
MAIN = ("open > closed at 10, 11", "headband > blindfold at 14, 18")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="0:10", type=_seeds, help="A:B, the seeds A to B-1")
    ap.add_argument("--setting", action="append", default=None,
                    help='space-separated KEY=VALUE --set values ("" for the defaults); repeatable')
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    a, b = args.seeds
    known = registry.get("gaze_following").settings
    header = ("| setting | " + " | ".join(FINE) + " | all three | main contrasts (p < .05) "
              "| mean fall 8 to 18 months | eyes closed 12–18 months |\n" + "|---" * (len(FINE) + 5) + "|")
    for setting in args.setting or [""]:
        pairs = [kv.split("=", 1) for kv in setting.split()]
        keys = [kv[0] for kv in pairs]
        if any(len(kv) != 2 for kv in pairs):
            ap.error(f"--setting {setting!r}: expected space-separated KEY=VALUE pairs")
        if len(set(keys)) != len(keys):
            ap.error(f"--setting {setting!r}: a key is given twice; give each once")
        unknown = [k for k in keys if k not in known]
        if unknown:
            ap.error(f"--setting {setting!r}: {unknown[0]} is not a gaze_following setting "
                     "(see infantsim list gaze_following)")
        sets = dict(pairs)
        try:
            runs = [contrasts(batch("gaze_following", 32, seed, workers=args.workers, **sets)[0])
                    for seed in range(a, b)]
        except InfantsimError as e:
            ap.exit(2, f"infantsim.lab.gaze_seeds: {e}\n")
        n = len(runs)
        count = lambda keys: sum(all(r[k] for k in keys) for r in runs)  # noqa: E731
        cells = [f"{count([k])}/{n}" for k in FINE] + [f"{count(FINE)}/{n}", f"{count(MAIN)}/{n}",
                                                       f"{np.mean([r['fall'] for r in runs]):.2f}",
                                                       f"{np.mean([r['closed 12-18'] for r in runs]):.2f}"]
        label = ", ".join(f"`{kv}`" for kv in setting.split()) or "as set"
        if header:                  # printed once the first setting has run without error
            print(header)
            header = ""
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
