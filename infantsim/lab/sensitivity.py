"""Sensitivity of the headline age effects to the experience schedule's rates.

`python -m infantsim.lab.sensitivity [--out DIR] [--subjects N] [--seed S]` runs, for every kind
of experience with its rate halved, as set and doubled (`experience.KIND=0.5|1|2`):

* the maze (ages 0, 3, 6, 9, 12, 18 and 24 months): per-step intent accuracy at 0, 9 and
  24 months, the largest step between adjacent ages as a share of the rise from 0 to 24,
  and the mean age at which each term first counts as usable;
* failed intent, demonstration-intention (ages 6, 12 and 18 months): mean target acts;
* gaze following: correct first looks after an eyes-closed and a blindfolded turn at 9
  and 18 months;
* facial imitation: the associative account's d_z at 6 weeks.

It prints a markdown table and writes `sensitivity.csv` (atomically) to DIR.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.development import KINDS, TERMS
from infantsim.records import atomic_write, table_bytes
from infantsim.lab.runner import batch

from infantsim.analysis.stats import dz_with_variance

MAZE_AGES = (0, 3, 6, 9, 12, 18, 24)
FI_AGES = (6, 12, 18)
GAZE_AGES = (9, 18)
FACIAL_AGE = 1.38          # 6 weeks


def _run(name: str, ages, n: int, seed: int, conditions=None, **sets) -> pd.DataFrame:
    return batch(name, n, seed, ages, conditions, **sets)[0]


def row(kind: str | None, factor: float, n: int, seed: int) -> dict:
    sets = {} if kind is None else {f"experience.{kind}": factor}
    maze = _run("maze_world", MAZE_AGES, n, seed, **sets)
    m = maze.groupby("age_months")["intent_accuracy"].mean().reindex(MAZE_AGES).to_numpy()
    rise = m[-1] - m[0]
    out = {"kind": kind or "(as set)", "factor": factor,
           "maze intent 0": m[0], "maze intent 9": m[3], "maze intent 24": m[-1],
           "largest step share": float(np.diff(m).max() / rise) if rise > 0 else float("nan")}
    old = maze[maze.age_months == MAZE_AGES[-1]]
    for t in TERMS:
        out[f"usable age {t}"] = old[f"usable_age_{t}"].mean()
    fi = _run("failed_intent", FI_AGES, max(4, n // 3), seed,
              conditions=["demonstration_intention"], **sets)
    for a in FI_AGES:
        out[f"DI {a}"] = fi.loc[fi.age_months == a, "target_acts"].mean()
    gz = _run("gaze_following", GAZE_AGES, n, seed, conditions=["eyes_closed", "blindfold"], **sets)
    for c in ("eyes_closed", "blindfold"):
        for a in GAZE_AGES:
            out[f"gaze {c} {a}"] = gz.loc[(gz.age_months == a) & (gz.condition == c), "prop_correct"].mean()
    fa = _run("facial_imitation", (FACIAL_AGE,), n, seed, conditions=["associative"], **sets)
    out["associative d_z 6 weeks"] = dz_with_variance(fa["matching_contrast"])[0]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m infantsim.lab.sensitivity", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="sensitivity")
    ap.add_argument("--subjects", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    rows = [row(None, 1.0, a.subjects, a.seed)]
    for kind in KINDS:
        for f in (0.5, 2.0):
            rows.append(row(kind, f, a.subjects, a.seed))
            print(f"done {kind} x {f:g}", file=sys.stderr)
    write_and_print(pd.DataFrame(rows), Path(a.out) / "sensitivity.csv", "{:.2f}")
    return 0


def write_and_print(df: pd.DataFrame, path: Path, number: str) -> None:
    """Write a sweep's table as CSV (atomically) and print it as markdown."""
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, table_bytes(df))
    head = list(df.columns)
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in df.itertuples(index=False):
        print("| " + " | ".join(number.format(v) if isinstance(v, float) else str(v) for v in r) + " |")


if __name__ == "__main__":
    sys.exit(main())
