"""`infantsim bench`: learners through each paradigm's battery, side by side (issue 28).

For each paradigm that takes a learner (`learner` among its settings) and each learner,
the paradigm's default battery (its ages and conditions; its default N per cell, at most
BENCH_N; `--quick`: 4 per cell at its first and last age) is run in memory with that
learner as the infant. What is scored is what the learner did:

- each measure the paradigm scores from behaviour, per age, as a mean with a 95%
  bootstrap interval (infants resampled within the cell, BOOTSTRAP resamples);
- each published effect the paradigm carries (`Design.patterns`), with the report's
  verdict;
- each learner's difference from the Bayesian learner per measure, pooled over ages
  (infants resampled within each age), with its 95% interval.

- agreement with the infant data the paradigm carries, as a share of a noise ceiling
  (`agreement`, below), per published cell and age bin, per paradigm, and as a mean over
  the paradigms that carry infant data.

A paradigm that runs only the toolkit's own learner has a row that says so; a learner
that does not apply to a paradigm (it refuses in `begin`) has a row with its reason.
Nothing is written but the leaderboard's files: `leaderboard.md`, `leaderboard.csv`,
`gaps.csv`, `effects.csv`, `agreement.csv` and `leaderboard.png`.

The agreement score. The infant data a paradigm carries are its published values
(`Design.published`) that give the sampling error a comparison needs: a cell mean with
its infants' N (and SD where the source gives one), or an effect size with its 95% CI.
Other published values (the paper's own robot and simulation figures, descriptions) are
not scored. No paradigm ships per-infant data, so the ceiling comes from the published
sampling error, not from split-half resampling (`infantsim compare` does that for a
user's own infants). For each such value and each age of the battery it applies to, the
learner's group there (its infants at that condition and age; every condition, where the
value names none) gives z = (simulated - published) / sqrt(v):
- a cell mean: v = SD^2 / N + s^2 / n (s the learner's SD, n its infants), with SD the
  published SD or, where the source gives none, the largest SD a measure bounded in
  [lo, hi] can have at the published mean (Bhatia & Davis 2000: SD^2 <= (hi - mean) x
  (mean - lo)). That SD is the same for every learner (a property of the infant data,
  not of the model; the accounts table's use of the model's own spread would give each
  learner its own ceiling, and a learner with no spread none), and it can only overstate
  the infants' error, so it errs towards agreement;
- an effect size: the learner's d_z (`stats.dz_with_variance`), v = SE^2 + var(d_z), with
  SE the published CI's half-width / 1.96.
The cell's score is exp(-z^2 / 2) / CEILING, where CEILING = 1/sqrt(2) is the expected
exp(-z^2 / 2) of a model whose population values are the infants' (z ~ N(0, 1)). So 1 is
the noise ceiling: what a model that is the infants scores on average (where the infants'
SD is the Bhatia-Davis bound, which can only overstate it, such a model scores at least
1); 0 is a model infinitely far off; a model can exceed 1 by luck (at most sqrt(2)). Ours,
set before any learner was scored: the Brain-Score convention of dividing a raw score by
the ceiling's, on the likelihood of the published values. A cell's 95% interval is the
percentile interval of z over BOOTSTRAP resamples of the learner's infants in the cell
(each cell a stream of its own), mapped through the score (`_cell_interval`). A
paradigm's score is the mean over its cells; the bench's, the mean over the paradigms
every learner was scored in; their intervals are the means of the cells' bounds
(conservative).
"""

from __future__ import annotations

import math
import time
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
# the default N per cell: each paradigm's default N, at most BENCH_N. Ours, for time, not
# for any result: at the paradigms' own defaults (up to 40 per cell) the whole bench took
# 9 min 58 s on 2 cores, at the edge of issue 28's 10 minutes; 16 is gaze following's
# default (Brooks & Meltzoff's 32 per age, half per condition). --subjects sets any N.
BENCH_N = 16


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
    return batch(p.name, QUICK_N if quick else (n or min(p.default_n, BENCH_N)), seed, ages,
                 list(p.default_conditions), workers, learner=spec)[0]


def _effects(p, subjects: pd.DataFrame, spec: str) -> list[dict]:
    """The report's verdicts on the paradigm's published patterns (Holm-corrected over
    those run, as in the report); a pattern whose groups the battery lacks is said."""
    from infantsim.analysis.patterns import pattern_verdicts
    got = {id(r["pattern"]): r["verdict"] for r in pattern_verdicts(p.design.patterns, subjects, {})}
    return [{"paradigm": p.name, "learner": spec, "effect": pat.source,
             "verdict": got.get(id(pat), "not run at this design")} for pat in p.design.patterns]


# E[exp(-z^2/2)] for z ~ N(0, 1), derived, not set: the score's scale (ours, chosen before
# any learner was scored: the Brain-Score convention; see the docstring)
CEILING = 1.0 / math.sqrt(2.0)


def scorable(p) -> list:
    """The published values that are infant data with a sampling error (module docstring)."""
    return [pub for pub in p.design.published
            if isinstance(pub.value, (int, float)) and not isinstance(pub.value, bool)
            and ((pub.scale == "M" and pub.n) or (pub.scale == "d" and pub.ci))]


def infant_sd(pub, measure, params) -> float | None:
    """The infants' SD for a published cell mean: the source's, or the Bhatia-Davis bound
    of its measure's range at the published mean (None: the measure is unbounded)."""
    if pub.sd:
        return float(pub.sd)
    lo, hi = measure.bounds(params)
    if lo is None or hi is None:
        return None
    return math.sqrt(max(0.0, (hi - pub.value) * (pub.value - lo)))


def _cell_z(pub, x: np.ndarray, sd: float | None = None) -> np.ndarray:
    """z of the published value against each row of x (resamples x infants); `sd` the
    infants' SD for a cell mean (`infant_sd`)."""
    n = x.shape[1]
    if pub.scale == "d":
        spread = x.std(axis=1, ddof=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.where(spread > 0, x.mean(axis=1) / spread, np.nan)
        se = (pub.ci[1] - pub.ci[0]) / (2 * 1.959963984540054)
        v = se ** 2 + 1.0 / n + d * d / (2.0 * n)
        return (d - pub.value) / np.sqrt(v)
    m, var = x.mean(axis=1), x.var(axis=1, ddof=1)
    v = (sd ** 2 if sd is not None else var) / pub.n + var / n
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(v > 0, (m - pub.value) / np.sqrt(v), np.where(m == pub.value, 0.0, np.inf))


def _score(z) -> np.ndarray:
    """exp(-z^2/2) / CEILING; |z| held at 50 (exp(-1250): nought) so that inf cannot overflow."""
    z = np.clip(np.nan_to_num(np.asarray(z, dtype=float), nan=np.inf), -50.0, 50.0)
    return np.exp(-z ** 2 / 2) / CEILING


def _cell_interval(z0: float, zb: np.ndarray) -> tuple[float, float, float]:
    """A cell's score and 95% interval. The interval is the bootstrap's percentile interval
    of z, mapped through the score (monotone in |z|): its top is the ceiling's sqrt(2)
    where it holds z = 0. Resampling the score itself would count the simulated infants'
    sampling error twice (it is in v already), and set the interval below a good point."""
    zl, zh = (float(q) for q in np.quantile(np.nan_to_num(zb, nan=np.inf), [0.025, 0.975]))
    top = _score(0.0) if zl <= 0.0 <= zh else _score(min(abs(zl), abs(zh)))
    return float(_score(z0)), float(_score(max(abs(zl), abs(zh)))), float(top)


def agreement(p, subjects: pd.DataFrame, spec: str, seed: int) -> tuple[list[dict], tuple | None]:
    """Per published infant value, battery age and condition it applies to (one cell
    each: a value that names no condition applies to each group, as in the report): the
    learner's score with its interval (see the module docstring); and the paradigm's
    (score, low, high): the means over its cells (None: no cell scored)."""
    rows = []
    measures = {m.name: m for m in p.design.measures}
    params = {c: p.parameters({"learner": spec}, c) for c in dict.fromkeys(subjects.condition)}
    for k, pub in enumerate(scorable(p)):
        sd = None if pub.scale == "d" else infant_sd(pub, measures[pub.measure],
                                                     next(iter(params.values())))
        for age in sorted(set(subjects.age_months)):
            at = subjects[subjects.age_months == age]
            for c in dict.fromkeys(at.condition):
                if not pub.applies(c, float(age), params[c]):
                    continue
                x = at.loc[at.condition == c, pub.measure].to_numpy(float)
                x = x[np.isfinite(x)]
                if len(x) < 2:
                    continue
                # each cell's resamples a stream of its own (learner, value, age, condition)
                rng = np.random.default_rng([seed, zlib.crc32(f"{p.name}|{spec}|{k}|{age}|{c}".encode())])
                z0 = float(_cell_z(pub, x[None, :], sd)[0])
                score, lo, hi = _cell_interval(z0, _cell_z(pub, rng.choice(x, size=(BOOTSTRAP, len(x))), sd))
                rows.append({"paradigm": p.name, "learner": spec, "measure": pub.measure,
                             "published": pub.value, "scale": pub.scale, "source": pub.source,
                             "condition": c, "age_months": age, "n": len(x), "infant_sd": sd,
                             "z": z0, "score": score, "ci_low": lo, "ci_high": hi})
    if not rows:
        return rows, None
    return rows, tuple(float(np.mean([r[key] for r in rows])) for key in ("score", "ci_low", "ci_high"))


def _agreement_summary(per: dict) -> list[dict]:
    """Each learner's score per paradigm and, over the paradigms every learner scored
    anywhere was scored in (so that the means compare), its mean over them. The intervals of a paradigm and of
    the mean are the means of their cells' bounds: conservative, as if the cells' errors
    were all in one direction."""
    keys = ["score", "ci_low", "ci_high"]
    # the learners scored anywhere (one that applies nowhere with infant data has no row)
    specs = list(dict.fromkeys(sp for (_, sp), v in per.items() if v is not None))
    common = [n for n in dict.fromkeys(n for n, _ in per)
              if specs and all(per.get((n, sp)) is not None for sp in specs)]
    rows = []
    for spec in specs:
        mine = {name: v for (name, sp), v in per.items() if sp == spec and v is not None}
        rows += [{"learner": spec, "paradigm": name, **dict(zip(keys, v))} for name, v in mine.items()]
        if common:
            rows.append({"learner": spec, "paradigm": "mean over paradigms",
                         **{key: float(np.mean([mine[n][i] for n in common])) for i, key in enumerate(keys)}})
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
    """The leaderboard's tables: scores, gaps from the Bayesian learner, effects, and the
    agreement with the infant data (per cell, and per paradigm with the mean)."""
    scores, gaps, effects, cells, per = [], [], [], [], {}
    for name in paradigms:
        # each paradigm's bootstrap its own stream: its rows do not depend on the others run
        # (the agreement's cells each have their own, `agreement`)
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        p = registry.get(name)
        if "learner" not in p.settings:
            scores.append({"paradigm": name, "learner": "", "note": "runs only the toolkit's "
                           "own learner (it has no `learner` setting)"})
            continue
        runs = {}
        for spec in learners:
            progress(f"bench: {name} with {spec}")
            start = time.perf_counter()
            try:
                runs[spec] = s = _run(p, spec, n, seed, workers, quick)
            except agents.NotApplicable as e:
                scores.append({"paradigm": name, "learner": spec, "note": f"not applicable: {e}"})
                continue
            except InfantsimError as e:          # a learner that misbehaved: said, others run
                scores.append({"paradigm": name, "learner": spec, "note": f"failed: {e}"})
                continue
            progress(f"bench: {name} with {spec}: {time.perf_counter() - start:.0f} s")
            for (age,), block in s.groupby(["age_months"]):
                for m in behaviour_measures(p):
                    mean, lo, hi = _boot_mean(block[m].to_numpy(float), rng)
                    scores.append({"paradigm": name, "learner": spec, "age_months": age,
                                   "measure": m, "n": int(block[m].notna().sum()),
                                   "mean": mean, "ci_low": lo, "ci_high": hi, "note": ""})
            effects += _effects(p, s, spec)
            rows, per[(name, spec)] = agreement(p, s, spec, seed)
            cells += rows
        gaps += _gaps(p, runs, rng)
    return {"leaderboard": pd.DataFrame(scores), "gaps": pd.DataFrame(gaps),
            "effects": pd.DataFrame(effects, columns=["paradigm", "learner", "effect", "verdict"]),
            "agreement": pd.DataFrame(cells, columns=AGREEMENT_COLUMNS),
            "agreement_summary": pd.DataFrame(_agreement_summary(per),
                                              columns=["learner", "paradigm", "score", "ci_low", "ci_high"])}


AGREEMENT_COLUMNS = ["paradigm", "learner", "measure", "published", "scale", "source", "condition",
                     "age_months", "n", "infant_sd", "z", "score", "ci_low", "ci_high"]


def _fmt(r) -> str:
    return "—" if not np.isfinite(r["mean"]) else f"{r['mean']:.2f} [{r['ci_low']:.2f}, {r['ci_high']:.2f}]"


def _ci(r) -> str:
    return f"{r.score:.2f} [{r.ci_low:.2f}, {r.ci_high:.2f}]"


def _agreement_md(t: dict) -> list[str]:
    """The top table: each learner's agreement per paradigm and its mean, and how many of
    each paradigm's published effects it reproduced."""
    a, e = t.get("agreement_summary"), t["effects"]
    if a is None or a.empty:
        return ["No paradigm run here carries infant data with a sampling error to score.\n"]
    names = [n for n in dict.fromkeys(a.paradigm) if n != "mean over paradigms"]
    out = ["## Agreement with the infant data\n",
           "Score per paradigm as a share of the noise ceiling (1: what a model that is the "
           "infants scores on average; 0: infinitely far), mean [95% bootstrap CI]; the "
           "scoring is in `infantsim.lab.bench`. Effects: published effects reproduced, of "
           "those run.\n",
           "| learner | " + " | ".join(names) + " | mean over paradigms | effects reproduced |",
           "|---|" + "---|" * (len(names) + 2)]
    for spec, block in a.groupby("learner", sort=False):
        by = {r.paradigm: r for r in block.itertuples()}
        mine = e[(e.learner == spec) & ~e.verdict.str.startswith("not run")]
        won = int((mine.verdict == "reproduced").sum())
        out.append(f"| {spec} | " + " | ".join(_ci(by[n]) if n in by else "—" for n in names)
                   + f" | {_ci(by['mean over paradigms']) if 'mean over paradigms' in by else '—'}"
                   + f" | {won} of {len(mine)} |")
    return out + [""]


def _cells_md(t: dict, name: str) -> list[str]:
    c = t.get("agreement")
    c = c[c.paradigm == name] if c is not None and len(c) else None
    if c is None or c.empty:
        return []
    out = ["\nAgreement with the infant data, per published value and age [95% CI]:\n",
           "| learner | measure | condition | age | published | z | score |", "|---|---|---|---|---|---|---|"]
    for r in c.itertuples():
        out.append(f"| {r.learner} | {r.measure} | {r.condition} | {r.age_months:g} | "
                   f"{r.published:g} ({r.scale}, {r.source}) | {r.z:+.2f} | {_ci(r)} |")
    return out


def markdown(t: dict, header: str) -> str:
    """leaderboard.md: the agreement; per paradigm and measure, learners by age; the gaps;
    the agreement per cell; the effects."""
    lb, out = t["leaderboard"], [f"# infantsim bench\n\n{header}\n", *_agreement_md(t)]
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
        out += _cells_md(t, name)
        e = t["effects"]
        e = e[e.paradigm == name]
        out.append("\nPublished effects: " + ("none carried by this paradigm" if e.empty else ""))
        for r in e.itertuples():
            out.append(f"- {r.learner}: {r.effect}: {r.verdict}")
        out.append("")
    return "\n".join(out) + "\n"


def headline(p) -> list[str]:
    """A paradigm's measures the figure shows: the behaviour measures its published values
    and patterns are about, else its first behaviour measure."""
    own = behaviour_measures(p)
    named = [m for m in dict.fromkeys([x.measure for x in p.design.published]
                                      + [x.measure for x in p.design.patterns]) if m in own]
    return named or own[:1]


def plot(t: dict, path: Path) -> None:
    """leaderboard.png: the agreement with the infant data, then each paradigm's headline
    measures (`headline`) by age, each learner's mean with its CI; four panels a row."""
    from infantsim.analysis import style
    lb = t["leaderboard"]
    lb = lb[lb["measure"].notna()] if "measure" in lb.columns else lb.iloc[:0].assign(measure=[], paradigm=[])
    keys = [(name, m) for name in dict.fromkeys(lb.paradigm) for m in headline(registry.get(name))
            if m in set(lb.measure[lb.paradigm == name])]
    a = t.get("agreement_summary")
    first = 0 if a is None or a.empty else 1
    k = max(1, len(keys) + first)
    cols = min(k, 4)
    rows = -(-k // cols)
    fig, axes = style.figure(rows, cols, figsize=(3.6 * cols, 3.2 * rows), squeeze=False)
    panels = list(axes.ravel())
    if first:
        _plot_agreement(panels[0], a, style)
    for ax, (name, m) in zip(panels[first:], keys):
        block = lb[(lb.paradigm == name) & (lb.measure == m)]
        for i, spec in enumerate(dict.fromkeys(block.learner)):
            b = block[block.learner == spec].sort_values("age_months")
            ax.errorbar(b.age_months, b["mean"], yerr=[b["mean"] - b.ci_low, b.ci_high - b["mean"]],
                        marker="o", ms=3, capsize=2, color=style.COLOURS[i % len(style.COLOURS)],
                        label=spec)
        ax.set_title(f"{name}: {m}", fontsize=8)
        ax.set_xlabel("age (months)")
        ax.legend(frameon=False, fontsize=6)
    for ax in panels[len(keys) + first:]:
        ax.set_visible(False)
    style.save(fig, path)


def _plot_agreement(ax, a: pd.DataFrame, style) -> None:
    """The first panel: each learner's agreement per paradigm and its mean, with CIs."""
    names = list(dict.fromkeys(a.paradigm))
    specs = list(dict.fromkeys(a.learner))
    for i, spec in enumerate(specs):
        b = a[a.learner == spec].set_index("paradigm").reindex(names)
        x = np.arange(len(names)) + (i - (len(specs) - 1) / 2) * 0.12
        ax.errorbar(x, b.score, yerr=[b.score - b.ci_low, b.ci_high - b.score], fmt="o", ms=3,
                    capsize=2, color=style.COLOURS[i % len(style.COLOURS)], label=spec)
    ax.axhline(1.0, color="0.5", lw=0.8, ls="--")
    ax.set_xticks(range(len(names)), [n.replace("_", " ") for n in names], rotation=30, fontsize=6)
    ax.set_ylabel("agreement (1 = noise ceiling)")
    ax.set_title("agreement with the infant data", fontsize=8)
    ax.legend(frameon=False, fontsize=6)
