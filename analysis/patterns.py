"""Planned comparisons and published patterns: each tested in the sign convention's order,
a predicted null judged by equivalence (TOST), the family corrected together (see
`infantsim.analysis.stats` for the conventions)."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pandas as pd

from .stats import TestResult, adjust, compare, correct, fmt_level, level_order

def oriented_expect(pattern, df: pd.DataFrame, orders) -> tuple[tuple, str]:
    """A pattern's two levels in the sign convention's order, and its expectation in that
    order ("greater" becomes "less" when the levels swap)."""
    levels, swapped = oriented(pattern.levels, df, pattern.factor, orders)
    expect = pattern.expect
    if swapped and expect != "none":
        expect = {"greater": "less", "less": "greater"}[expect]
    return levels, expect

def oriented(levels, df: pd.DataFrame, factor: str, orders) -> tuple[tuple, bool]:
    """Two levels in the sign convention's order, and whether they were swapped."""
    order = [v for v in level_order(df, factor, orders.get(factor)) if v in set(levels)]
    if len(order) == 2 and tuple(order) != tuple(levels):
        return tuple(order), True
    return tuple(levels), False

def planned_contrasts(df: pd.DataFrame, contrasts, factors, orders=None, equal_var: bool = False,
                      correction: str = "holm") -> list[TestResult]:
    """Each planned two-level comparison, within each level of the other factors: one
    family, corrected together."""
    out, orders = [], orders or {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for c in contrasts:
            if c.factor not in df or not set(c.levels) <= set(df[c.factor]):
                continue                      # a run without one of the levels: nothing to compare
            levels, _ = oriented(c.levels, df, c.factor, orders)
            others = [f for f in factors if f != c.factor and f in df.columns]
            blocks = [((), df)] if not others else list(df.groupby(others, sort=True))
            for key, block in blocks:
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(others, key))
                groups = [block.loc[block[c.factor] == lev, c.measure].to_numpy() for lev in levels]
                r = compare(c.measure, "continuous", c.factor, within,
                            [fmt_level(v) for v in levels], groups, equal_var)
                label = "; ".join(x for x in (c.label, r.note) if x)
                out.append(replace(r, note=label))
    return correct(out, correction)

def tost(a, b, sesoi_d: float, equal_var: bool = False) -> float:
    """The p of two one-sided tests that |mean(a) - mean(b)| < sesoi_d pooled SDs."""
    from statsmodels.stats.weightstats import ttost_ind
    na, nb = len(a), len(b)
    sp = math.sqrt(((na - 1) * a.var(ddof=1) + (nb - 1) * b.var(ddof=1)) / (na + nb - 2))
    if sp <= 0:
        return 0.0 if a.mean() == b.mean() else 1.0
    bound = sesoi_d * sp
    return float(ttost_ind(a, b, -bound, bound, usevar="pooled" if equal_var else "unequal")[0])

def pattern_check(df: pd.DataFrame, pattern, orders=None, equal_var: bool = False
                  ) -> tuple[str, TestResult | None, float, str]:
    """Whether a published pattern is reproduced (module text): the verdict, the test in
    the sign convention's order, the TOST p, and the expectation in that order."""
    orders = orders or {}
    block = df
    for k, v in pattern.at.items():
        block = block[block[k] == v]
    levels, expect = oriented_expect(pattern, df, orders)
    a, b = (block.loc[block[pattern.factor] == lev, pattern.measure].to_numpy(dtype=float) for lev in levels)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    where = ", ".join(f"{k} = {fmt_level(v)}" for k, v in pattern.at.items())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t = compare(pattern.measure, "continuous", pattern.factor, where,
                    [fmt_level(v) for v in levels], [a, b], equal_var)
        p_eq = tost(a, b, pattern.sesoi, equal_var) if t.test != "none" else math.nan
    words = {"greater": f"{fmt_level(levels[0])} > {fmt_level(levels[1])}",
             "less": f"{fmt_level(levels[0])} < {fmt_level(levels[1])}",
             "none": f"no {fmt_level(levels[0])} vs {fmt_level(levels[1])} difference "
                     f"(|d| < {pattern.sesoi:g})"}[expect]
    if t.test == "none":
        return ("not testable", t, p_eq, words)
    return (verdict(expect, t.statistic, t.p, p_eq, pattern.alpha), t, p_eq, words)

def verdict(expect: str, statistic: float, p: float, p_tost: float, alpha: float = 0.05) -> str:
    """The verdict on a published pattern from the test's p and the TOST's p (both
    corrected for the family of patterns, when the caller corrects)."""
    sig = p < alpha
    if expect == "none":
        return "reproduced" if p_tost < alpha else ("not reproduced" if sig else "inconclusive")
    right = statistic > 0 if expect == "greater" else statistic < 0
    if sig:
        return "reproduced" if right else "not reproduced"
    return "not reproduced" if p_tost < alpha else "inconclusive"

def pattern_verdicts(patterns, subjects: pd.DataFrame, orders: dict, equal_var: bool = False,
                     correction: str = "holm") -> list[dict]:
    """The report's verdict on each published pattern the run has the groups for. One
    family: the tests and the equivalence tests behind the verdicts are each corrected
    over the patterns, and the verdicts use the corrected p."""
    pats = [pat for pat in patterns if _pattern_applies(pat, subjects)]
    checked = [pattern_check(subjects, pat, orders, equal_var) for pat in pats]
    rows = []
    if checked:
        p_adj = adjust([t.p for _, t, _, _ in checked], correction)
        eq_adj = adjust([eq for _, _, eq, _ in checked], correction)
        for pat, (v, t, eq, words), pa, ea in zip(pats, checked, p_adj, eq_adj):
            if v != "not testable":
                v = verdict(oriented_expect(pat, subjects, orders)[1], t.statistic, pa, ea,
                            pat.alpha)
            rows.append({"pattern": pat, "verdict": v, "test": t, "p_tost": eq,
                         "expected": words, "p_adj": pa, "p_tost_adj": ea})
    return rows

def _pattern_applies(pat, subjects: pd.DataFrame) -> bool:
    """A published pattern is checked only in a run that has its groups (its ages, both
    levels) and produced its measure."""
    if pat.measure not in subjects or subjects[pat.measure].isna().all():
        return False
    block = subjects
    for k, v in pat.at.items():
        block = block[block[k] == v]
    return set(pat.levels) <= set(block[pat.factor])
