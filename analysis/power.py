"""Simulation-based power for a study file's hypotheses (`infantsim power study.toml`).

For each hypothesis, power is the share of simulated studies of N infants per cell whose
test comes out as the hypothesis predicts: Welch's t in the predicted direction with
p < alpha, or, for a predicted null (`direction = "none"`), the TOST against ±sesoi
(in pooled SDs) with p < alpha. Each power value has its Wilson 95% interval over the
replications, and the N for 80%, 90% and 95% power is the smallest N on the grid whose
power reaches it.

Pooled (the default): each cell's population of M simulated infants is run once, and
every simulated study draws its N infants per cell from it without replacement. This
is valid because the infants of a cell are independent draws from the model: a study
drawn from the population is a draw from the model's distribution up to the population's
own sampling error, which shrinks as 1/sqrt(M). We take M = max(`population`, 10 x the
largest N): then the population's mean of a cell is within about 0.1 of its SD's
sampling error of a study of N (sqrt(N/M) <= 0.32 of the study's own SE), well inside a
power CI from 1,000 replications (about ±0.03). The same population is used at every N
(common random numbers), so the curve is smooth in N. `--fresh` runs new infants for
every replication instead (slow; for checking the pooled estimate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from infantsim.analysis.stats import wilson

TARGETS = (0.80, 0.90, 0.95)


@dataclass(frozen=True)
class Cell:
    condition: str
    age: float


def cells_of(hypothesis: dict, conditions, ages) -> tuple[Cell, Cell]:
    """The two cells a hypothesis compares."""
    at = dict(hypothesis.get("at") or {})
    a, b = hypothesis["levels"]
    if hypothesis["factor"] == "condition":
        age = float(at.get("age_months", ages[0]))
        return Cell(a, age), Cell(b, age)
    cond = at.get("condition", conditions[0])
    return Cell(cond, float(a)), Cell(cond, float(b))


def _welch(xa: np.ndarray, xb: np.ndarray):
    """Row by row (replications x N): the difference of means, its Welch SE and df."""
    va, vb = xa.var(axis=1, ddof=1) / xa.shape[1], xb.var(axis=1, ddof=1) / xb.shape[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        df = (va + vb) ** 2 / (va ** 2 / (xa.shape[1] - 1) + vb ** 2 / (xb.shape[1] - 1))
    return xa.mean(axis=1) - xb.mean(axis=1), np.sqrt(va + vb), df


def welch_p(xa: np.ndarray, xb: np.ndarray, direction: str) -> np.ndarray:
    """One-sided Welch p in the predicted direction, row by row (replications x N)."""
    diff, se, df = _welch(xa, xb)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = diff / se
        # no variance in either group: a difference is certain, no difference is no evidence
        t = np.where(se > 0, t, np.where(diff == 0, 0.0, np.sign(diff) * np.inf))
    df = np.where(se > 0, df, xa.shape[1] + xb.shape[1] - 2)
    return stats.t.sf(t if direction == "greater" else -t, df)


def tost_p(xa: np.ndarray, xb: np.ndarray, sesoi: float) -> np.ndarray:
    """The TOST p (the larger of the two one-sided Welch p) against ±sesoi pooled SDs."""
    na, nb = xa.shape[1], xb.shape[1]
    sp = np.sqrt(((na - 1) * xa.var(axis=1, ddof=1) + (nb - 1) * xb.var(axis=1, ddof=1)) / (na + nb - 2))
    bound = sesoi * sp
    diff, se, df = _welch(xa, xb)
    with np.errstate(divide="ignore", invalid="ignore"):
        lower = stats.t.sf((diff + bound) / se, df)        # H0: diff <= -bound
        upper = stats.t.cdf((diff - bound) / se, df)       # H0: diff >= +bound
    p = np.maximum(lower, upper)
    return np.where(se > 0, p, np.where(np.abs(diff) < bound, 0.0, 1.0))


def study_passes(xa, xb, hypothesis: dict) -> np.ndarray:
    alpha = float(hypothesis.get("alpha", 0.05))
    if hypothesis["direction"] == "none":
        return tost_p(xa, xb, float(hypothesis.get("sesoi", 0.5))) < alpha
    return welch_p(xa, xb, hypothesis["direction"]) < alpha


def power_from_population(pop_a: np.ndarray, pop_b: np.ndarray, ns, replications: int,
                          hypothesis: dict, rng: np.random.Generator) -> list[dict]:
    """Power at each N from two cell populations (draws without replacement)."""
    out = []
    # one permutation per replication and cell, reused at every N (common random numbers)
    perm_a = np.argsort(rng.random((replications, len(pop_a))), axis=1)
    perm_b = np.argsort(rng.random((replications, len(pop_b))), axis=1)
    for n in ns:
        xa, xb = pop_a[perm_a[:, :n]], pop_b[perm_b[:, :n]]
        out.append(_row(n, int(study_passes(xa, xb, hypothesis).sum()), replications))
    return out


def _row(n: int, hits: int, reps: int) -> dict:
    lo, hi = wilson(hits, reps)
    return {"n_per_cell": n, "power": hits / reps, "ci_low": lo, "ci_high": hi,
            "replications": reps}


def n_for(rows: list[dict], target: float):
    """The smallest N on the grid whose power reaches the target (None: not reached)."""
    for r in sorted(rows, key=lambda r: r["n_per_cell"]):
        if r["power"] >= target:
            return r["n_per_cell"]
    return None


def population_size(ns, population: int) -> int:
    return max(int(population), 10 * max(ns))


def simulate_cells(simulate, cells, m: int, seed: int) -> dict[Cell, pd.DataFrame]:
    """M simulated infants in each needed cell (one batch of conditions x ages)."""
    conditions = sorted({c.condition for c in cells})
    ages = sorted({c.age for c in cells})
    subj = simulate({}, conditions, ages, m, seed)
    return {c: subj[(subj.condition == c.condition) & (subj.age_months == c.age)] for c in cells}


def run_power(study: dict, simulate, ns, replications: int, fresh: bool = False,
              population: int = 500, seed: int | None = None) -> pd.DataFrame:
    """Power against N per cell for every hypothesis of a loaded study file. `simulate`
    (values, conditions, ages, n, seed) gives a subjects table: the lab's
    `runner.study_simulator(study)`."""
    from infantsim.protocol import subject_seed
    seed = study["seed"] if seed is None else seed
    hyps = study["hypotheses"]
    if not hyps:
        from infantsim.errors import InfantsimError
        raise InfantsimError("the study file has no [[hypothesis]]; add one (see `infantsim init`)")
    conds = study["conditions"] or list(study["paradigm"].default_conditions)
    ages = study["ages"] or list(study["paradigm"].default_ages)
    pairs = [cells_of(h, conds, ages) for h in hyps]
    needed = sorted({c for pair in pairs for c in pair}, key=lambda c: (c.condition, c.age))
    rows = []
    if not fresh:
        m = population_size(ns, population)
        pops = simulate_cells(simulate, needed, m, seed)
        for k, (h, (ca, cb)) in enumerate(zip(hyps, pairs)):
            rng = np.random.default_rng(subject_seed(seed, "power", k))
            a = pops[ca][h["measure"]].to_numpy(dtype=float)
            b = pops[cb][h["measure"]].to_numpy(dtype=float)
            for r in power_from_population(a, b, ns, replications, h, rng):
                rows.append({"hypothesis": h.get("name", f"hypothesis {k + 1}"), "method": "pooled",
                             "population_per_cell": m, **r})
    else:
        # every replication's infants are new: replications x N_max per cell, run once;
        # replication j uses its own block, and its first N infants at each N
        big = max(ns) * replications
        pops = simulate_cells(simulate, needed, big, seed + 1)
        for k, (h, (ca, cb)) in enumerate(zip(hyps, pairs)):
            a = pops[ca][h["measure"]].to_numpy(dtype=float).reshape(replications, max(ns))
            b = pops[cb][h["measure"]].to_numpy(dtype=float).reshape(replications, max(ns))
            for n in ns:
                hits = int(study_passes(a[:, :n], b[:, :n], h).sum())
                rows.append({"hypothesis": h.get("name", f"hypothesis {k + 1}"), "method": "fresh",
                             "population_per_cell": math.nan, **_row(n, hits, replications)})
    return pd.DataFrame(rows)


def summary_rows(df: pd.DataFrame) -> list[dict]:
    out = []
    for (h, method), g in df.groupby(["hypothesis", "method"], sort=False):
        recs = g.to_dict("records")
        out.append({"hypothesis": h, "method": method,
                    **{f"N for {int(t * 100)}%": n_for(recs, t) for t in TARGETS}})
    return out


def plot(df: pd.DataFrame, path) -> None:
    from infantsim.analysis import style
    fig, ax = style.figure(figsize=(8, 4))
    for k, ((h, method), g) in enumerate(df.groupby(["hypothesis", "method"], sort=False)):
        c = style.COLOURS[k % len(style.COLOURS)]
        ax.errorbar(g.n_per_cell, g.power, yerr=[g.power - g.ci_low, g.ci_high - g.power],
                    fmt="o-", ms=4, capsize=3, color=c,
                    label=f"{h} ({method}, {int(g.replications.iloc[0])} replications)")
    for t in TARGETS:
        ax.axhline(t, color="0.6", lw=0.8, ls=":")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("infants per cell (N)"); ax.set_ylabel("power (Wilson 95% CI)")
    ax.set_title("Power by simulation: dotted lines at 80%, 90% and 95%")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    style.save(fig, path)
