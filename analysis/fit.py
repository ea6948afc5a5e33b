"""Fit free settings of a study to infants' data (`infantsim fit`).

The distance between simulation and data is a chi-square over the cells and measures the
data hold: sum ((simulated mean - observed mean)^2 / (se_obs^2 + se_sim^2)). Every
candidate runs the same simulated infants (the study's seed: common random numbers), so
differences between candidates come from the setting, not from sampling. The search is a
grid (geometric when the range is positive and spans 4x or more), then a bounded
refinement with scipy.optimize (`minimize_scalar` for one setting, Powell for two) around
the best grid point; for three or four, a global search (differential evolution) over
their box, with each setting's profile read as the lower envelope of the evaluated
points in `grid` bins of its range (`_profiles`). Each setting's profile interval holds the values whose (profile)
distance is within 3.84 (chi-square, 1 df, 95%) of the minimum, read off every evaluated
point and widened out to the nearest evaluated point outside it (`profile_interval`).
An estimate on a bound, an interval reaching a bound and one spanning the whole range
(not identified) are flagged (`flags`).

A parameter-recovery check simulates new data at the estimate (another seed) and fits it
again: each setting's truth must lie inside the refit's interval, and no interval may span
the whole range; otherwise it is "not recovered", and `infantsim fit` exits 1.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import optimize

from infantsim.errors import InfantsimError

CHI2_95_1DF = 3.841458820694124
# Three or more free settings: a global search, scipy's differential evolution (ours, set
# before any result: the smallest population scipy advises, 5 per setting, and up to
# GLOBAL_ITERATIONS generations; every candidate is a whole simulated sample, and the
# Sobol start rounds the population up to a power of two, so a fit of 3 settings runs at
# most 16 x 13 = 208 simulations, and 3 x `grid` more for the slices). MAX_FREE: ours,
# for time.
MAX_FREE, GLOBAL_POPSIZE, GLOBAL_ITERATIONS = 4, 5, 12


def parse_free(items) -> dict[str, tuple[float, float]]:
    out = {}
    for item in items or []:
        key, sep, rng = item.partition("=")
        lo, sep2, hi = rng.partition(":")
        try:
            lo, hi = float(lo), float(hi)
        except ValueError:
            raise InfantsimError(f"--free {item!r}: expected KEY=LOW:HIGH, e.g. "
                                 "experience.watched_actions=0.25:4") from None
        if not sep or not sep2 or not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
            raise InfantsimError(f"--free {item!r}: expected KEY=LOW:HIGH with LOW < HIGH")
        if key in out:
            raise InfantsimError(f"--free {key}: given twice; give each setting once")
        out[key] = (lo, hi)
    if not 1 <= len(out) <= MAX_FREE:
        raise InfantsimError(f"give one to {MAX_FREE} --free KEY=LOW:HIGH settings to fit")
    return out


def cell_stats(df: pd.DataFrame, measures) -> pd.DataFrame:
    g = df.groupby(["condition", "age_months"])
    rows = []
    for (c, a), block in g:
        for m in measures:
            x = block[m].dropna().to_numpy(dtype=float)
            if len(x):
                rows.append({"condition": c, "age_months": float(a), "measure": m, "mean": x.mean(),
                             "se": x.std(ddof=1) / math.sqrt(len(x)) if len(x) > 1 else math.nan})
    return pd.DataFrame(rows)


class Objective:
    """The distance of a candidate setting from the data, cached by candidate."""

    def __init__(self, simulate, observed: pd.DataFrame, measures, free, n: int, seed: int):
        self.simulate, self.measures, self.free, self.n, self.seed = simulate, measures, free, n, seed
        self.obs = cell_stats(observed, measures)
        self.cache: dict[tuple, float] = {}

    def __call__(self, values) -> float:
        key = tuple(round(float(v), 10) for v in np.atleast_1d(values))
        if key not in self.cache:
            self.cache[key] = self.distance(self.infants(dict(zip(self.free, key))))[0]
        return self.cache[key]

    def infants(self, values: dict) -> pd.DataFrame:
        """Simulated infants at `values`, in the observed cells."""
        return self.simulate(values, sorted(set(self.obs.condition)),
                             sorted(set(self.obs.age_months)), self.n, self.seed)

    def distance(self, data: pd.DataFrame) -> tuple[float, pd.DataFrame]:
        """The chi-square distance of simulated infants from the observed cell means, and
        the cells side by side."""
        sim = cell_stats(data, self.measures)
        both = self.obs.merge(sim, on=["condition", "age_months", "measure"],
                              suffixes=("_obs", "_sim"))
        var = both.se_obs.fillna(0) ** 2 + both.se_sim.fillna(0) ** 2
        var = var.where(var > 0, 1e-4)            # a cell without variance: a small floor
        both["chi2"] = (both.mean_obs - both.mean_sim) ** 2 / var
        return float(both.chi2.sum()), both


def _grid(lo: float, hi: float, k: int) -> np.ndarray:
    return np.geomspace(lo, hi, k) if lo > 0 and hi / lo >= 4 else np.linspace(lo, hi, k)


def profile_interval(xs, ds, dmin: float, lo: float, hi: float) -> tuple[float, float]:
    """The 95% profile interval read off evaluated points, conservatively: from the nearest
    evaluated point outside it below to the nearest outside it above (the boundary lies
    somewhere between an inside and an outside point), or the range's bound where no point
    outside it was evaluated. So one inside point alone still gives an interval as wide as
    the evaluation's resolution there, not a single value."""
    xs, ds = np.asarray(xs, float), np.asarray(ds, float)
    order = np.argsort(xs)
    xs, ds = xs[order], ds[order]
    inside = np.flatnonzero(ds <= dmin + CHI2_95_1DF)
    i0, i1 = int(inside[0]), int(inside[-1])
    return (float(xs[i0 - 1]) if i0 > 0 else float(lo),
            float(xs[i1 + 1]) if i1 < len(xs) - 1 else float(hi))


def flags(estimate: dict, interval: dict, free: dict) -> dict[str, list[str]]:
    """What an estimate cannot claim: on a bound of its range (the best value may lie
    beyond it), an interval reaching a bound (open there), or one spanning the whole range
    (the data do not identify the setting)."""
    out = {}
    for k, (lo, hi) in free.items():
        f, v = [], estimate[k]
        tol = 1e-6 * (hi - lo)
        if abs(v - lo) <= tol or abs(v - hi) <= tol:
            f.append(f"on the bound {lo:g}" if abs(v - lo) <= tol else f"on the bound {hi:g}")
        if k in interval:
            a, b = interval[k]
            if a <= lo + tol and b >= hi - tol:
                f.append("not identified: the interval spans the whole range")
            elif a <= lo + tol or b >= hi - tol:
                f.append("the interval reaches a bound of the range")
        out[k] = f
    return out


def _profiles(cache: dict, keys: list[str], free: dict | None = None,
              bins: int | None = None) -> dict[str, tuple[list, list]]:
    """Each setting's profile over the evaluated points: for each value of it evaluated,
    the least distance over the other settings' values evaluated with it. With `bins`
    (the global search, whose points rarely share a value) the values are grouped into
    that many equal bins of the range, each represented by its best point: the lower
    envelope of what was evaluated (the search's points and the slices through its best,
    `_global`). It can only overstate a profile distance (the exact profile minimises over
    the other settings), so with settings that trade off against each other the interval
    may be narrower than the exact profile's; it says so in docs/real-data.md."""
    out = {}
    for j, k in enumerate(keys):
        best: dict[float, tuple[float, float]] = {}
        for point, d in cache.items():
            x = point[j]
            if bins:
                lo, hi = free[k]
                x = min(int((x - lo) / (hi - lo) * bins), bins - 1)
            if d < best.get(x, (math.inf, 0.0))[0]:
                best[x] = (d, point[j])
        xs = sorted(best, key=lambda b: best[b][1])
        out[k] = ([best[x][1] for x in xs], [best[x][0] for x in xs])
    return out


def _global(f, keys: list[str], free: dict, seed: int, grid: int) -> None:
    """Differential evolution over the free settings' box (three or more settings), then
    for each setting a slice through the best point: `grid` values of it, the others at
    the best point's. The slices are what tell an unidentified setting (flat along its
    own axis) from one the search merely left unexplored."""
    optimize.differential_evolution(f, [free[k] for k in keys], popsize=GLOBAL_POPSIZE,
                                    maxiter=GLOBAL_ITERATIONS, seed=seed, polish=False,
                                    init="sobol", tol=1e-3)
    best = np.array(min(f.cache, key=f.cache.get))
    for j, k in enumerate(keys):
        for x in _grid(*free[k], grid):
            point = best.copy()
            point[j] = x
            f(point)


def fit(study: dict, simulate, observed: pd.DataFrame, measures, free: dict, n: int | None = None,
        seed: int | None = None, grid: int = 9, local: int = 9) -> dict:
    """The estimate of the free setting(s), the distance, each setting's 95% profile
    interval (`profile_interval`) and its flags (`flags`). `simulate` (values, conditions,
    ages, n, seed) gives a subjects table with the free settings set to `values`: the lab's
    `runner.study_simulator(study)`. With two settings the profile of each is taken over
    the grid's values of the other (a grid of `grid` // 2 + 1 values each, then Powell);
    with three or four, differential evolution searches their box (`_global`) and each
    profile is the lower envelope of the evaluated points in `grid` bins (`_profiles`)."""
    n = n or study["n"] or 20
    seed = study["seed"] if seed is None else seed
    f = Objective(simulate, observed, measures, list(free), n, seed)
    keys = list(free)
    if len(keys) == 1:
        lo, hi = free[keys[0]]
        pts = _grid(lo, hi, grid)
        vals = [f([x]) for x in pts]
        i = int(np.argmin(vals))
        a, b = pts[max(i - 1, 0)], pts[min(i + 1, len(pts) - 1)]
        optimize.minimize_scalar(lambda x: f([x]), bounds=(a, b), method="bounded",
                                 options={"xatol": (b - a) / 50, "maxiter": 12})
        # the interval is read off evaluated points: fill the neighbouring grid cells
        for x in np.linspace(a, b, local):
            f([x])
        estimate = {keys[0]: float(min(f.cache, key=f.cache.get)[0])}
    elif len(keys) == 2:
        grids = [_grid(*free[k], max(3, grid // 2 + 1)) for k in keys]
        pts = [(x, y) for x in grids[0] for y in grids[1]]
        vals = [f(p) for p in pts]
        start = pts[int(np.argmin(vals))]
        optimize.minimize(f, start, method="Powell", bounds=[free[k] for k in keys],
                          options={"maxfev": 30, "xtol": 1e-2})
    else:
        _global(f, keys, free, seed, grid)
    if len(keys) > 1:
        estimate = dict(zip(keys, map(float, min(f.cache, key=f.cache.get))))
    dmin = min(f.cache.values())
    prof = _profiles(f.cache, keys, free, grid if len(keys) > 2 else None)
    interval = {k: profile_interval(*prof[k], dmin, *free[k]) for k in keys}
    return {"estimate": estimate, "distance": dmin, "interval": interval,
            "flags": flags(estimate, interval, free), "profile": prof,
            "evaluations": len(f.cache), "cells": len(f.obs), "n_per_cell": n}


def tables(res: dict, rec: dict | None) -> dict[str, pd.DataFrame]:
    """What `fit --out` writes: estimates (with intervals and flags), each setting's
    profile over its evaluated values, and the recovery check."""
    est = pd.DataFrame([{"setting": k, "estimate": v, "ci_low": res["interval"][k][0],
                         "ci_high": res["interval"][k][1], "flags": "; ".join(res["flags"][k]),
                         "distance": res["distance"], "cells": res["cells"],
                         "n_per_cell": res["n_per_cell"]} for k, v in res["estimate"].items()])
    prof = pd.DataFrame([{"setting": k, "value": x, "distance": d}
                         for k, (xs, ds) in res["profile"].items() for x, d in zip(xs, ds)])
    out = {"estimates": est, "profile": prof}
    if rec is not None:
        out["recovery"] = pd.DataFrame([{"setting": k, "truth": rec["truth"][k], "refit": v,
                                         "ci_low": rec["interval"][k][0], "ci_high": rec["interval"][k][1],
                                         "flags": "; ".join(rec["flags"][k]),
                                         "recovered": rec["recovered_each"][k]}
                                        for k, v in rec["estimate"].items()])
    return out


def plot_profile(res: dict, path, title: str) -> None:
    from infantsim.analysis import style
    keys = list(res["profile"])
    fig, axes = style.figure(1, len(keys), figsize=(4.2 * len(keys), 3.6), squeeze=False)
    for ax, k in zip(axes[0], keys):
        xs, ds = res["profile"][k]
        ax.plot(xs, ds, "o-", ms=3, color=style.COLOURS[0], label="profile distance")
        ax.axhline(res["distance"] + CHI2_95_1DF, color="0.5", ls="--", lw=0.8,
                   label="minimum + 3.84 (95%)")
        lo, hi = res["interval"][k]
        ax.axvspan(lo, hi, color=style.COLOURS[0], alpha=0.12, label="95% interval")
        ax.axvline(res["estimate"][k], color="k", lw=0.8, label="estimate")
        ax.set_xlabel(k)
        ax.set_ylabel("chi-square distance")
        ax.legend(frameon=False, fontsize=7)
    fig.suptitle(title)
    style.save(fig, path)


def recovery(study: dict, simulate, measures, free: dict, truth: dict, n: int, seed: int,
             grid: int = 9) -> dict:
    """Simulate infants at `truth` (another seed) and fit them: is the truth recovered?
    Recovered: every setting's truth inside its refit interval, and no interval spanning
    the whole range (a setting the data do not identify is not recovered)."""
    conds = study["conditions"] or list(study["paradigm"].default_conditions)
    ages = study["ages"] or list(study["paradigm"].default_ages)
    data = simulate(truth, conds, ages, n, seed + 7919)
    got = fit(study, simulate, data, measures, free, n=n, seed=seed, grid=grid)
    each = {k: bool(got["interval"][k][0] <= truth[k] <= got["interval"][k][1]
                    and not any(f.startswith("not identified") for f in got["flags"][k]))
            for k in truth}
    return {"truth": truth, **got, "recovered_each": each, "recovered": all(each.values())}


def holdout(simulate, observed: pd.DataFrame, measures, estimate: dict, n: int, seed: int) -> dict:
    """The fitted model scored on infants the fit never saw (`fit --holdout`): the
    chi-square distance over their cell means at the estimate and, for reference, at the
    study's own settings (unfitted), and each measure's per-infant score
    (`agreement.per_infant`: model against chance, an age-only baseline and the
    infants' split-half ceiling). The same seed and N per cell as the fit."""
    from .agreement import per_infant
    f = Objective(simulate, observed, measures, list(estimate), n, seed)
    fitted = f.infants(estimate)
    d_fit, cells = f.distance(fitted)
    d_own, _ = f.distance(f.infants({}))
    _, scores = per_infant(fitted, observed, measures)
    return {"distance": d_fit, "distance_unfitted": d_own, "cells": cells, "scores": scores}
