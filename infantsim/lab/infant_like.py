"""Infant-like behaviour? Issue 27's bars for the variant mechanisms, measured.

    python -m infantsim.lab.infant_like [--subjects 32] [--seed 0] [--workers 2]
    python -m infantsim.lab.infant_like --failed-intent [--subjects 40] [--seed 1]

Gaze following (the default):
With three targets (`n_objects=3`) and the eyes open, for each variant of the gaze
paradigm (`geometry`, `response`; see `infantsim.paradigms.gaze_following.protocol`) and
for the learned geometry with the schedule's watched actions removed (0) and tenfold
(10, a sensitivity row, not a calibration): the mean share of first looks to the target,
the share of trials with a look at all, and the mean latency, by age. Issue 27's bar:
eyes-open below 0.6 at 8 months, a rise of at least 0.2 by 18 months, some no-shift
trials, and near chance (1/3) without watched actions. The table prints whatever the
model does; nothing here was set after its first output (the variants' constants are
documented where they live).

Failed intent (`--failed-intent`): baseline infants at 18 months, under `free_play=handle`
(the default), `free_play=reproduce` (issue 27's variant) and `free_play=habit` (a second
variant, designed after reproduce's row was seen), each variant also without object
play. Issue 27's bar: 0.3-1.5 target acts (of 5), falling to 0 without object play.
Printed: mean target acts with a 95% interval, and the share of toys on which the infant
sought a part at its site in free play.
"""

from __future__ import annotations

import argparse
import math

import pandas as pd

from .runner import batch

AGES = (8.0, 10.0, 12.0, 14.0, 18.0)
ROWS = (("given, immediate (the paper's)", {}),
        ("given, hazard", {"response": "hazard"}),
        ("learned, hazard", {"geometry": "learned", "response": "hazard"}),
        ("learned, hazard, no watched actions",
         {"geometry": "learned", "response": "hazard", "experience.watched_actions": 0}),
        ("learned, hazard, watched actions x10",
         {"geometry": "learned", "response": "hazard", "experience.watched_actions": 10}))


def measure(n: int, seed: int, workers: int) -> pd.DataFrame:
    """One row per variant and age: prop_correct, prop_shift, latency_s means."""
    out = []
    for label, sets in ROWS:
        s = batch("gaze_following", n, seed, AGES, ["eyes_open"], workers, n_objects=3, **sets)[0]
        g = s.groupby("age_months")
        m = g[["prop_correct", "prop_shift", "latency_s"]].mean()
        for age, r in m.iterrows():
            x = g.get_group(age).prop_correct
            out.append({"variant": label, "age_months": age, **r.to_dict(),
                        "var_mean": x.var(ddof=1) / len(x)})
    return pd.DataFrame(out)


def rise(r: pd.DataFrame) -> tuple[float, float, float]:
    """prop_correct at 18 minus at 8 months, with its 95% Welch interval (normal quantile)."""
    d = r.prop_correct[18.0] - r.prop_correct[8.0]
    half = 1.959964 * math.sqrt(r.var_mean[18.0] + r.var_mean[8.0])
    return d, d - half, d + half


def table(m: pd.DataFrame) -> str:
    """A markdown table: per variant, prop_correct by age (and the rise 8 -> 18), shifts, latency."""
    head = ("| variant | " + " | ".join(f"{a:g} mo" for a in AGES)
            + " | rise 8→18 [95% CI] | trials with a look | mean latency (s) |")
    lines = [head, "|" + " --- |" * (len(AGES) + 4)]
    for label, _ in ROWS:
        r = m[m.variant == label].set_index("age_months")
        pc = r.prop_correct
        lat = r.latency_s.mean()
        d, lo, hi = rise(r)
        lines.append(f"| {label} | " + " | ".join(f"{pc[a]:.2f}" for a in AGES)
                     + f" | {d:+.2f} [{lo:+.2f}, {hi:+.2f}] | {r.prop_shift.mean():.2f} | "
                     + ("—" if pd.isna(lat) else f"{lat:.2f}") + " |")
    return "\n".join(lines)


FI_ROWS = (("handle (the default)", {}),
           ("reproduce", {"free_play": "reproduce"}),
           ("reproduce, no object play", {"free_play": "reproduce", "experience.object_play": 0}),
           ("habit (designed after reproduce's row was seen)", {"free_play": "habit"}),
           ("habit, no object play", {"free_play": "habit", "experience.object_play": 0}))


def failed_intent_table(n: int, seed: int, workers: int) -> str:
    """Baseline infants at 18 months under each free play: target acts and seeking."""
    lines = ["| free play | N | target acts M [95% CI] | toys on which it sought a part at its site |",
             "| --- | --- | --- | --- |"]
    for label, sets in FI_ROWS:
        s, t = batch("failed_intent", n, seed, [18.0], ["baseline"], workers, **sets)
        x = s.target_acts
        half = 1.959964 * x.std(ddof=1) / math.sqrt(len(x))
        sought = (t.response == "plays, seeking an outcome of its own play").mean()
        lines.append(f"| {label} | {len(x)} | {x.mean():.2f} [{max(0.0, x.mean() - half):.2f}, "
                     f"{x.mean() + half:.2f}] | {sought:.3f} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(prog="python -m infantsim.lab.infant_like", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--failed-intent", action="store_true",
                    help="failed intent's baseline under each free play, instead of gaze")
    ap.add_argument("--subjects", type=int, default=None,
                    help="infants per cell (32 for gaze, 40 for failed intent)")
    ap.add_argument("--seed", type=int, default=None, help="seed (0 for gaze, 1 for failed intent)")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    if a.subjects is not None and a.subjects < 2:
        ap.error("--subjects must be at least 2")
    if a.failed_intent:
        n, seed = a.subjects or 40, 1 if a.seed is None else a.seed
        print(f"failed intent, baseline, 18 months, {n} infants per row, seed {seed}")
        print(failed_intent_table(n, seed, a.workers))
        return
    a.subjects, a.seed = a.subjects or 32, 0 if a.seed is None else a.seed
    print(f"gaze following, eyes open, 3 targets, {a.subjects} per age, seed {a.seed}")
    print(table(measure(a.subjects, a.seed, a.workers)))


if __name__ == "__main__":
    main()
