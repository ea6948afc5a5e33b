"""Simulation-based power (issue 13): 8 N values x 1,000 replications for a two-condition
design, pooled, against --fresh in the same run. --fresh at 1,000 replications would run
128,000 infants, so it is timed at --fresh-replications (default 10) and scaled: its cost
is linear in the replications (every replication runs its own infants). Prints a table;
--json FILE writes the numbers."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from infantsim.analysis import power
from infantsim.lab import study
from infantsim.lab.runner import study_simulator
from targets import print_targets

STUDY = Path(__file__).resolve().parents[1] / "tests" / "data" / "gaze_power.toml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", default=None)
    ap.add_argument("--fresh-replications", type=int, default=10)
    args = ap.parse_args(argv)
    s = study.load(STUDY)
    ns = list(range(8, 65, 8))
    t0 = time.perf_counter()
    pooled = power.run_power(s, study_simulator(s, 2), ns, 1000)
    t_pooled = time.perf_counter() - t0
    t0 = time.perf_counter()
    power.run_power(s, study_simulator(s, 2), ns, args.fresh_replications, fresh=True)
    t_fresh = (time.perf_counter() - t0) * 1000 / args.fresh_replications
    res = {"pooled_seconds": t_pooled, "fresh_seconds_estimated": t_fresh,
           "speedup": t_fresh / t_pooled,
           "power": pooled[["n_per_cell", "power", "ci_low", "ci_high"]].to_dict("records")}
    rows = [("pooled power run, 8 N x 1,000 replications (s)", f"{t_pooled:.1f}", "< 60",
             t_pooled < 60),
            (f"--fresh, same run, scaled from {args.fresh_replications} replications (s)",
             f"{t_fresh:.0f}", "", None),
            ("pooled against --fresh (x faster)", f"{t_fresh / t_pooled:.0f}", ">= 20",
             t_fresh / t_pooled >= 20)]
    status = print_targets(rows)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return status


if __name__ == "__main__":
    sys.exit(main())
