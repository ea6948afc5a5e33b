"""`infantsim bench`: learners through each paradigm's battery, side by side (issue 28).

For each paradigm that takes a learner (`learner` among its settings) and each learner,
the paradigm's default battery (its ages and conditions, N per cell; `--quick`: 4 per
cell at its first and last age) is run in memory with that learner as the infant. What
is scored is what the learner did:

- each measure the paradigm scores from behaviour, per age, as a mean with a 95%
  bootstrap interval (infants resampled within the cell, BOOTSTRAP resamples);
- each published effect the paradigm carries (`Design.patterns`), with the report's
  verdict;
- each learner's difference from the Bayesian learner per measure, pooled over ages
  (infants resampled within each age), with its 95% interval.

A paradigm that runs only the toolkit's own learner so far has a row that says so; a
learner that does not apply to a paradigm (it refuses in `begin`) has a row with its
reason. Nothing is written but the leaderboard's files: `leaderboard.md`,
`leaderboard.csv`, `gaps.csv`, `effects.csv` and `leaderboard.png`.
"""

from __future__ import annotations

import math
import zlib
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim import agents
from infantsim.errors import InfantsimError

from . import registry
from .runner import batch

BOOTSTRAP = 2000     # ours, set before any result (as the report's bootstrap intervals)
QUICK_N = 4          # ours, for tests: the smallest cell with a bootstrap spread; no result read


def _boot_mean(x: np.ndarray, rng) -> tuple[float, float, float]:
    x = x[np.isfinite(x)]
    if len(x) == 0:
        return math.nan, math.nan, math.nan
    means = rng.choice(x, size=(BOOTSTRAP, len(x))).mean(axis=1)
    return float(x.mean()), float(np.quantile(means, 0.025)), float(np.quantile(means, 0.975))


def behaviour_measures(p) -> list[str]:
    """The measures a learner's behaviour gives (not those read from the Bayesian
    Learner's internals, which are empty for any other learner)."""
    own = set(getattr(p, "internal_measures", ()))
    return [m for m in p.measures if m not in own]


def _run(p, spec: str, n: int | None, seed: int, workers: int, quick: bool) -> pd.DataFrame:
    ages = list(p.default_ages)
    if quick:
        ages = sorted({ages[0], ages[-1]})
    return batch(p.name, QUICK_N if quick else (n or p.default_n), seed, ages,
                 list(p.default_conditions), workers, learner=spec)[0]


def _effects(p, subjects: pd.DataFrame, spec: str) -> list[dict]:
    from infantsim.analysis import stats
    rows = []
    for pat in p.design.patterns:
        ok = all(subjects[k].isin([v]).any() for k, v in pat.at.items()) and \
            set(pat.levels) <= set(subjects[pat.factor])
        got = stats.pattern_check(subjects, pat)[0] if ok else "not run at this design"
        rows.append({"paradigm": p.name, "learner": spec, "effect": pat.description,
                     "verdict": got})
    return rows


def _gaps(p, runs: dict, rng) -> list[dict]:
    """Each learner's difference from the Bayesian learner, pooled over ages."""
    base = runs.get(agents.DEFAULT)
    rows = []
    if base is None:
        return rows
    for spec, s in runs.items():
        if spec == agents.DEFAULT:
            continue
        for m in behaviour_measures(p):
            diffs, d0 = [], []
            for age in sorted(set(s.age_months)):
                a = s.loc[s.age_months == age, m].to_numpy(float)
                b = base.loc[base.age_months == age, m].to_numpy(float)
                a, b = a[np.isfinite(a)], b[np.isfinite(b)]
                if len(a) and len(b):
                    d0.append(a.mean() - b.mean())
                    diffs.append(rng.choice(a, (BOOTSTRAP, len(a))).mean(1)
                                 - rng.choice(b, (BOOTSTRAP, len(b))).mean(1))
            if d0:
                boot = np.mean(diffs, axis=0)
                rows.append({"paradigm": p.name, "learner": spec, "measure": m,
                             "minus_bayesian": float(np.mean(d0)),
                             "ci_low": float(np.quantile(boot, 0.025)),
                             "ci_high": float(np.quantile(boot, 0.975))})
    return rows


def bench(learners: list[str], paradigms: list[str], seed: int, workers: int, quick: bool,
          n: int | None = None, progress=print) -> dict[str, pd.DataFrame]:
    """The leaderboard's tables: scores, gaps from the Bayesian learner, effects."""
    scores, gaps, effects = [], [], []
    for name in paradigms:
        # each paradigm's bootstrap its own stream: its rows do not depend on the others run
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        p = registry.get(name)
        if "learner" not in p.settings:
            scores.append({"paradigm": name, "learner": "", "note": "runs only the toolkit's "
                           "own learner so far (issue 28)"})
            continue
        runs = {}
        for spec in learners:
            progress(f"bench: {name} with {spec}")
            try:
                runs[spec] = s = _run(p, spec, n, seed, workers, quick)
            except agents.NotApplicable as e:
                scores.append({"paradigm": name, "learner": spec, "note": f"not applicable: {e}"})
                continue
            except InfantsimError as e:          # a learner that misbehaved: said, others run
                scores.append({"paradigm": name, "learner": spec, "note": f"failed: {e}"})
                continue
            for (age,), block in s.groupby(["age_months"]):
                for m in behaviour_measures(p):
                    mean, lo, hi = _boot_mean(block[m].to_numpy(float), rng)
                    scores.append({"paradigm": name, "learner": spec, "age_months": age,
                                   "measure": m, "n": int(block[m].notna().sum()),
                                   "mean": mean, "ci_low": lo, "ci_high": hi, "note": ""})
            effects += _effects(p, s, spec)
        gaps += _gaps(p, runs, rng)
    return {"leaderboard": pd.DataFrame(scores), "gaps": pd.DataFrame(gaps),
            "effects": pd.DataFrame(effects, columns=["paradigm", "learner", "effect", "verdict"])}


def _fmt(r) -> str:
    return "—" if not np.isfinite(r["mean"]) else f"{r['mean']:.2f} [{r['ci_low']:.2f}, {r['ci_high']:.2f}]"


def markdown(t: dict, header: str) -> str:
    """leaderboard.md: per paradigm and measure, learners by age; the gaps; the effects."""
    lb, out = t["leaderboard"], [f"# infantsim bench\n\n{header}\n"]
    for name, block in lb.groupby("paradigm", sort=False):
        out.append(f"## {name}\n")
        notes = block[block.get("note", "").astype(str) != ""] if "note" in block else block.iloc[:0]
        for r in notes.itertuples():
            out.append(f"- {r.learner or 'every learner'}: {r.note}")
        scored = block[block["measure"].notna()] if "measure" in block.columns else None
        if scored is None or scored.empty:
            out.append("")
            continue
        for m, mb in scored.groupby("measure", sort=False):
            ages = sorted(mb.age_months.unique())
            out.append(f"\n{m}, mean [95% bootstrap CI] by age (months):\n")
            out.append("| learner | " + " | ".join(f"{a:g}" for a in ages) + " |")
            out.append("|---|" + "---|" * len(ages))
            for spec, lb2 in mb.groupby("learner", sort=False):
                by = {r["age_months"]: r for _, r in lb2.iterrows()}
                out.append(f"| {spec} | " + " | ".join(_fmt(by[a]) if a in by else "—" for a in ages) + " |")
        g = t["gaps"]
        g = g[g.paradigm == name] if len(g) else g
        if len(g):
            out.append("\nDifference from the Bayesian learner, pooled over ages [95% CI]:\n")
            out.append("| learner | measure | minus bayesian |")
            out.append("|---|---|---|")
            for r in g.itertuples():
                out.append(f"| {r.learner} | {r.measure} | {r.minus_bayesian:+.2f} "
                           f"[{r.ci_low:+.2f}, {r.ci_high:+.2f}] |")
        e = t["effects"]
        e = e[e.paradigm == name]
        out.append("\nPublished effects: " + ("none carried by this paradigm" if e.empty else ""))
        for r in e.itertuples():
            out.append(f"- {r.learner}: {r.effect}: {r.verdict}")
        out.append("")
    return "\n".join(out) + "\n"


def plot(t: dict, path: Path) -> None:
    """leaderboard.png: each learner's mean per measure (pooled over ages) with its CI."""
    from infantsim.analysis import style
    lb = t["leaderboard"]
    lb = lb[lb["measure"].notna()] if "measure" in lb.columns else lb.iloc[:0].assign(measure=[], paradigm=[])
    keys = list(dict.fromkeys(zip(lb.paradigm, lb.measure)))
    fig, axes = style.figure(1, max(1, len(keys)), figsize=(3.6 * max(1, len(keys)), 3.4), squeeze=False)
    for ax, (name, m) in zip(axes[0], keys):
        block = lb[(lb.paradigm == name) & (lb.measure == m)]
        specs = list(dict.fromkeys(block.learner))
        for i, spec in enumerate(specs):
            b = block[block.learner == spec].sort_values("age_months")
            ax.errorbar(b.age_months, b["mean"], yerr=[b["mean"] - b.ci_low, b.ci_high - b["mean"]],
                        marker="o", ms=3, capsize=2, color=style.COLOURS[i % len(style.COLOURS)],
                        label=spec)
        ax.set_title(f"{name}: {m}", fontsize=8)
        ax.set_xlabel("age (months)")
        ax.legend(frameon=False, fontsize=6)
    style.save(fig, path)
