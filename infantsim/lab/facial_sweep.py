"""Neonatal imitation's predicted d across its free constants, beside MetaLab by age.

`python -m infantsim.lab.facial_sweep [--out DIR] [--subjects N] [--seed S]` runs both accounts
(aim, associative) at 0, 3 and 6 weeks with each free constant of the facial-imitation
paradigm halved, as set and doubled (probabilities capped at 1): the attempt rate, the
base rate, motor precision, the coder's reliability (detection and accuracy together),
and the two constants of the infant's life (how often it is imitated, how often it sees
its own hand) and the strength of AIM's innate map.

For each setting it reports each account's d_z of the matching contrast by age, and which
account the MetaLab effect sizes of infants that age favour (pooled over studies by random
effects; `infantsim.analysis.meta.by_age`), with the Bayes factor. It prints a markdown table and
writes `facial_sweep.csv` (atomically) to DIR.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

from infantsim.lab import registry
from infantsim.lab.runner import batch

from infantsim.analysis.meta import by_age, summary
from .sensitivity import write_and_print

CONSTANTS = {"attempt_rate": ("attempt_rate",), "base_rate": ("base_rate",),
             "motor_precision": ("motor_precision",),
             "coder reliability": ("coder_detection", "coder_accuracy"),
             "imitated_share": ("imitated_share",), "sees_own_hand": ("sees_own_hand",),
             "innate_strength": ("innate_strength",)}
PROBABILITIES = {"attempt_rate", "base_rate", "motor_precision", "coder_detection",
                 "coder_accuracy", "imitated_share", "sees_own_hand"}


def rows_for(label: str, factor: float, n: int, seed: int) -> list[dict]:
    p = registry.get("facial_imitation")
    sets = {}
    for key in CONSTANTS.get(label, ()):
        v = p.settings[key].default * factor
        sets[key] = str(min(v, 1.0) if key in PROBABILITIES else v)
    s = batch("facial_imitation", n, seed, **sets)[0]
    meta = summary(p.design.meta, s, ["condition", "age_months"])
    out = []
    for r in by_age(meta, s):
        if not r["published"].startswith("all "):
            continue
        row = {"constant": label, "factor": factor, "age_days": round(r["age_days"]),
               "published d": r["d"]}
        for c, (d, _, _) in r["simulated"].items():
            row[f"{c} d_z"] = d
        row.update({"data favour": r["favoured"], "Bayes factor": r["bf"]})
        out.append(row)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m infantsim.lab.facial_sweep", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="facial_sweep")
    ap.add_argument("--subjects", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    rows = rows_for("(as set)", 1.0, a.subjects, a.seed)
    for label in CONSTANTS:
        for f in (0.5, 2.0):
            rows += rows_for(label, f, a.subjects, a.seed)
            print(f"done {label} x {f:g}", file=sys.stderr)
    write_and_print(pd.DataFrame(rows), Path(a.out) / "facial_sweep.csv", "{:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
