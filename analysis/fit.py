"""Fit one or two free settings of a study to infants' data (`infantsim fit`).

The distance between simulation and data is a chi-square over the cells and measures the
data hold: sum ((simulated mean - observed mean)^2 / (se_obs^2 + se_sim^2)). Every
candidate runs the same simulated infants (the study's seed: common random numbers), so
differences between candidates come from the setting, not from sampling. The search is a
grid (geometric when the range is positive and spans 4x or more), then a bounded
refinement with scipy.optimize (`minimize_scalar` for one setting, Powell for two) around
the best grid point. The profile interval of one setting is the range whose distance is
within 3.84 (chi-square, 1 df, 95%) of the minimum, read off every evaluated point (the
grid, the refinement and `local` points across the grid cells beside the estimate).

A parameter-recovery check simulates new data at the estimate (another seed) and fits it
again: the estimate should lie inside the refit's interval.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import optimize

from infantsim.errors import InfantsimError

CHI2_95_1DF = 3.841458820694124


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
    if not 1 <= len(out) <= 2:
        raise InfantsimError("give one or two --free KEY=LOW:HIGH settings to fit")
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
            data = self.simulate(dict(zip(self.free, key)), sorted(set(self.obs.condition)),
                                 sorted(set(self.obs.age_months)), self.n, self.seed)
            sim = cell_stats(data, self.measures)
            both = self.obs.merge(sim, on=["condition", "age_months", "measure"],
                                  suffixes=("_obs", "_sim"))
            var = both.se_obs.fillna(0) ** 2 + both.se_sim.fillna(0) ** 2
            var = var.where(var > 0, 1e-4)            # a cell without variance: a small floor
            self.cache[key] = float(((both.mean_obs - both.mean_sim) ** 2 / var).sum())
        return self.cache[key]


def _grid(lo: float, hi: float, k: int) -> np.ndarray:
    return np.geomspace(lo, hi, k) if lo > 0 and hi / lo >= 4 else np.linspace(lo, hi, k)


def fit(study: dict, simulate, observed: pd.DataFrame, measures, free: dict, n: int | None = None,
        seed: int | None = None, grid: int = 9, local: int = 9) -> dict:
    """The estimate of the free setting(s), the distance, and (one setting) the profile
    interval. `simulate` (values, conditions, ages, n, seed) gives a subjects table with
    the free settings set to `values`: the lab's `runner.study_simulator(study)`."""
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
        res = optimize.minimize_scalar(lambda x: f([x]), bounds=(a, b), method="bounded",
                                       options={"xatol": (b - a) / 50, "maxiter": 12})
        best = float(res.x) if res.fun <= vals[i] else float(pts[i])
        dmin = min(f([best]), min(vals))
        # the interval is read off evaluated points: fill the neighbouring grid cells
        for x in np.linspace(a, b, local):
            f([x])
        dmin = min(f.cache.values())
        seen = sorted((k[0], v) for k, v in f.cache.items())
        inside = [x for x, v in seen if v <= dmin + CHI2_95_1DF]
        return {"estimate": {keys[0]: best}, "distance": dmin,
                "interval": {keys[0]: (min(inside), max(inside))}, "evaluations": len(f.cache),
                "cells": len(f.obs), "n_per_cell": n}
    grids = [_grid(*free[k], max(3, grid // 2)) for k in keys]
    pts = [(x, y) for x in grids[0] for y in grids[1]]
    vals = [f(p) for p in pts]
    start = pts[int(np.argmin(vals))]
    res = optimize.minimize(f, start, method="Powell", bounds=[free[k] for k in keys],
                            options={"maxfev": 30, "xtol": 1e-2})
    best = tuple(res.x) if res.fun <= min(vals) else start
    return {"estimate": dict(zip(keys, map(float, best))), "distance": float(min(res.fun, min(vals))),
            "interval": {}, "evaluations": len(f.cache), "cells": len(f.obs), "n_per_cell": n}


def recovery(study: dict, simulate, measures, free: dict, truth: dict, n: int, seed: int,
             grid: int = 9) -> dict:
    """Simulate infants at `truth` (another seed) and fit them: is the truth recovered?"""
    conds = study["conditions"] or list(study["paradigm"].default_conditions)
    ages = study["ages"] or list(study["paradigm"].default_ages)
    data = simulate(truth, conds, ages, n, seed + 7919)
    got = fit(study, simulate, data, measures, free, n=n, seed=seed, grid=grid)
    out = {"truth": truth, **got}
    if got["interval"]:
        k = next(iter(truth))
        lo, hi = got["interval"][k]
        out["recovered"] = bool(lo <= truth[k] <= hi)
    return out
