"""Agreement that means something (`infantsim compare`; issue 27): per cell the infants'
and the simulated infants' means side by side with the difference and its interval, and
per infant how probable its own response is under the model, beside a chance model, an
age-only baseline and a noise ceiling.

* **Cells.** Per measure, condition and age bin: each side's N and mean, and the
  difference simulated − infants, each with a 95% percentile interval over 2,000
  bootstrap resamples of each side (seeded, so the same files give the same bytes).
* **Labs.** With a `lab` column, the same mixed model for the infants and, in a run of
  twins, for their twins (`labs`).
* **Per infant.** Each infant's value of a measure is scored by its log-probability
  under a distribution over the measure's values:
  - *model*: the simulated infants' values in its cell;
  - *chance*: every value the measure takes in either data set equally likely;
  - *age only*: the other infants' values in its age bin, all conditions pooled
    (leave-one-out, so an infant is never scored on its own value);
  - *ceiling*: the infants' own split-half agreement. Each cell's infants are split at
    random into halves, and each half is scored under the other's distribution; the mean
    over `SPLITS` random splits. A half holds half the data, so the ceiling is a little
    pessimistic.
  Each distribution is a histogram over the values the measure takes in the two data
  sets (at most `MAX_SUPPORT` distinct values; more, and it is binned into that many
  equal bins), smoothed with `SMOOTHING` pseudo-observations per value.
  - *score*: (model − chance) / (ceiling − chance), the share of what the data allow
    beyond chance that the model attains. It is not computable when the ceiling is not
    above chance.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

# Provenance of all four: ours, set before any result. 2,000 resamples is a percentile
# interval's usual size; 200 splits make the ceiling's Monte Carlo error small beside its
# spread; 20 values keep a histogram's cells filled at a study's N; half a
# pseudo-observation per value is the Jeffreys prior of a multinomial, the usual choice
# that keeps an unseen value possible
BOOTSTRAP = 2000
SPLITS = 200
MAX_SUPPORT = 20
SMOOTHING = 0.5
SEED = 20070101          # the bootstrap's and the splits' seed: fixed, so the output is too


def _support(values: np.ndarray) -> tuple[np.ndarray, callable]:
    """The values a measure takes, and a function from values to their index."""
    u = np.unique(values[np.isfinite(values)])
    if len(u) <= MAX_SUPPORT:
        return u, lambda x: np.searchsorted(u, x)
    edges = np.linspace(u[0], u[-1], MAX_SUPPORT + 1)
    return edges[:-1], lambda x: np.clip(np.searchsorted(edges, x, side="right") - 1, 0, MAX_SUPPORT - 1)


def _logp(train_idx: np.ndarray, k: int) -> np.ndarray:
    counts = np.bincount(train_idx, minlength=k) + SMOOTHING
    return np.log(counts / counts.sum())


def cells(sim: pd.DataFrame, obs: pd.DataFrame, measures) -> pd.DataFrame:
    """Per measure x condition x age: both sides' N and mean, and simulated − infants with
    its bootstrap interval."""
    rng = np.random.default_rng(SEED)
    rows = []
    for m in measures:
        for (c, a), o in obs.groupby(["condition", "age_months"]):
            x = o[m].dropna().to_numpy(float)
            y = sim.loc[(sim.condition == c) & (sim.age_months == a), m].dropna().to_numpy(float)
            if not len(x) or not len(y):
                continue
            bx = np.array([rng.choice(x, len(x)).mean() for _ in range(BOOTSTRAP)])
            by = np.array([rng.choice(y, len(y)).mean() for _ in range(BOOTSTRAP)])
            q = lambda v: np.quantile(v, [0.025, 0.975])
            (xl, xh), (yl, yh), (dl, dh) = q(bx), q(by), q(by - bx)
            rows.append({"measure": m, "condition": c, "age_months": a, "infants_n": len(x),
                         "infants_mean": x.mean(), "infants_ci_low": xl, "infants_ci_high": xh,
                         "simulated_n": len(y), "simulated_mean": y.mean(),
                         "simulated_ci_low": yl, "simulated_ci_high": yh,
                         "difference": y.mean() - x.mean(), "difference_ci_low": dl,
                         "difference_ci_high": dh})
    return pd.DataFrame(rows)


def per_infant(sim: pd.DataFrame, obs: pd.DataFrame, measures) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(each infant's log-probabilities, per measure the means and the score)."""
    rng = np.random.default_rng(SEED + 1)
    rows, summary = [], []
    for m in measures:
        o = obs[["subject", "condition", "age_months", m]].dropna()
        s = sim[["condition", "age_months", m]].dropna()
        if o.empty or s.empty:
            continue
        support, index = _support(np.r_[o[m].to_numpy(float), s[m].to_numpy(float)])
        k = len(support)
        o_idx, s_idx = index(o[m].to_numpy(float)), index(s[m].to_numpy(float))
        chance = -math.log(k)
        model = {key: _logp(s_idx[g], k) for key, g in s.groupby(["condition", "age_months"]).indices.items()}
        by_age = {a: np.bincount(o_idx[g], minlength=k) for a, g in o.groupby("age_months").indices.items()}
        for i, r in enumerate(o.itertuples(index=False)):
            lp = model.get((r.condition, r.age_months))
            if lp is None:
                continue
            others = by_age[r.age_months] - np.bincount([o_idx[i]], minlength=k)   # leave one out
            age_only = np.log((others + SMOOTHING) / (others + SMOOTHING).sum())
            rows.append({"measure": m, "subject": r.subject, "condition": r.condition,
                         "age_months": r.age_months, "value": getattr(r, m),
                         "model": lp[o_idx[i]], "chance": chance, "age_only": age_only[o_idx[i]]})
        ceiling = []
        groups = [np.flatnonzero(((o.condition == c) & (o.age_months == a)).to_numpy())
                  for (c, a) in o.groupby(["condition", "age_months"]).groups]
        for _ in range(SPLITS):
            scores = []
            for g in groups:
                if len(g) < 2:
                    continue
                g = rng.permutation(g)
                half_a, half_b = g[: len(g) // 2], g[len(g) // 2:]
                for test, train in ((half_a, half_b), (half_b, half_a)):
                    lp = _logp(o_idx[train], k)
                    scores.extend(lp[o_idx[test]])
            if scores:
                ceiling.append(float(np.mean(scores)))
        got = pd.DataFrame([r for r in rows if r["measure"] == m])
        if got.empty:
            continue
        ceil = float(np.mean(ceiling)) if ceiling else math.nan
        model, age_only = float(got.model.mean()), float(got.age_only.mean())
        score = (model - chance) / (ceil - chance) if ceil > chance + 1e-12 else math.nan
        summary.append({"measure": m, "infants": len(got), "values": k, "model": model,
                        "chance": chance, "age_only": age_only, "ceiling": ceil, "score": score,
                        "note": "" if math.isfinite(score) else
                        "not computable: the infants' split halves agree no better than chance"})
    return pd.DataFrame(rows), pd.DataFrame(summary)


def plot(table: pd.DataFrame, path, title: str) -> None:
    """Infants and simulated infants by age, per measure and condition, with intervals."""
    from infantsim.analysis import style
    ms = list(dict.fromkeys(table.measure))
    fig, axes = style.figure(1, len(ms), figsize=(4.6 * len(ms), 3.8), squeeze=False)
    for ax, m in zip(axes[0], ms):
        g = table[table.measure == m]
        for j, (c, h) in enumerate(g.groupby("condition", sort=False)):
            colour = style.COLOURS[j % len(style.COLOURS)]
            h = h.sort_values("age_months")
            for who, fmt, shift in (("infants", "o-", -0.06), ("simulated", "s--", 0.06)):
                mean = h[f"{who}_mean"]
                ax.errorbar(h.age_months + shift, mean,
                            yerr=[mean - h[f"{who}_ci_low"], h[f"{who}_ci_high"] - mean],
                            fmt=fmt, ms=4, capsize=2, color=colour,
                            alpha=1.0 if who == "infants" else 0.6, label=f"{c}: {who} (95% CI)")
        ax.set_xlabel("age (months)")
        ax.set_ylabel(style.words(m))
        ax.legend(frameon=False, fontsize=7)
    fig.suptitle(title)
    style.save(fig, path)


def labs(sim: pd.DataFrame, obs: pd.DataFrame, measures, twin_lab: dict | None) -> pd.DataFrame:
    """Several labs: the same mixed model fitted to the infants and to their twins,
    measure ~ condition (+ age in months, where there are several ages) with a random
    intercept per lab (statsmodels MixedLM, REML), on each infant's value. The twins carry
    their infants' labs (`twin_lab`: simulated subject -> lab; a run of twins only).
    A model that cannot be fitted (one lab, one level, no variance) is a "not computable"
    row, never an error."""
    import warnings

    import statsmodels.formula.api as smf
    rows = []
    sides = [("infants", obs)]
    if twin_lab:
        sides.append(("simulated", sim.assign(lab=sim.subject.map(twin_lab))))
    for m in measures:
        for who, d in sides:
            d = d[["lab", "condition", "age_months", m]].dropna()
            d = d.rename(columns={m: "y"})
            terms = [t for t, col in (("C(condition)", "condition"), ("age_months", "age_months"))
                     if d[col].nunique() > 1]
            why = ("one lab" if d.lab.nunique() < 2 else "no variance" if d.y.std() == 0
                   else "no condition or age varies" if not terms else "")
            if why:
                rows.append({"measure": m, "data": who, "term": "", "note": f"not computable: {why}"})
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    fit = smf.mixedlm("y ~ " + " + ".join(terms), d, groups=d["lab"]).fit(reml=True)
            except (ValueError, np.linalg.LinAlgError) as e:
                rows.append({"measure": m, "data": who, "term": "",
                             "note": f"not computable: {str(e).splitlines()[0][:80]}"})
                continue
            ci = fit.conf_int()
            for term in fit.fe_params.index:
                rows.append({"measure": m, "data": who, "term": term, "estimate": fit.fe_params[term],
                             "se": fit.bse_fe[term], "ci_low": ci.loc[term, 0], "ci_high": ci.loc[term, 1],
                             "p": fit.pvalues[term], "lab_variance": float(fit.cov_re.iloc[0, 0]),
                             "labs": d.lab.nunique(), "n": len(d), "note": ""})
    return pd.DataFrame(rows)
