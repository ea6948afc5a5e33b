"""Descriptive and inferential statistics for any declared design (scipy.stats only).

Descriptives per group: N, M, SD (n-1), and the 95% CI of the mean from the t
distribution. Tests: for each between-subjects factor with more than one level, within
each level of the other factors: two groups -> Student's t (scipy.stats.ttest_ind) with
Cohen's d (pooled SD); more -> one-way ANOVA (scipy.stats.f_oneway) with eta squared;
binary measures -> chi-square test of independence (scipy.stats.chi2_contingency, with
its default Yates correction for 2x2 tables) with Cramer's V.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats


@dataclass(frozen=True)
class Describe:
    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float


def describe(values) -> Describe:
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    n = len(x)
    if n == 0:
        return Describe(0, math.nan, math.nan, math.nan, math.nan)
    m = float(x.mean())
    if n < 2:
        return Describe(1, m, math.nan, math.nan, math.nan)
    sd = float(x.std(ddof=1))
    if sd == 0.0:
        return Describe(n, m, 0.0, m, m)
    lo, hi = stats.t.interval(0.95, n - 1, loc=m, scale=sd / math.sqrt(n))
    return Describe(n, m, sd, float(lo), float(hi))


@dataclass(frozen=True)
class TestResult:
    measure: str
    factor: str
    within: str            # the levels of the other factors, e.g. "condition = standard"
    test: str              # "t", "F", "chi2" or "none"
    df: tuple[float, ...]
    statistic: float
    p: float
    effect_name: str
    effect: float
    n: int
    note: str = ""


def _clean(groups):
    return [np.asarray(g, dtype=float)[~np.isnan(np.asarray(g, dtype=float))] for g in groups]


def compare(measure: str, kind: str, factor: str, within: str, labels, groups) -> TestResult:
    """The test that fits `groups` (one array per level of `factor`)."""
    groups = _clean(groups)
    keep = [(lab, g) for lab, g in zip(labels, groups) if len(g) > 0]
    groups = [g for _, g in keep]
    n = int(sum(len(g) for g in groups))
    none = lambda note: TestResult(measure, factor, within, "none", (), math.nan, math.nan,
                                   "", math.nan, n, note)
    if len(groups) < 2:
        return none("fewer than two groups with data")
    if kind == "binary":
        table = np.array([[np.sum(g == 0), np.sum(g == 1)] for g in groups], dtype=float)
        table = table[:, table.sum(axis=0) > 0]
        if table.shape[1] < 2:
            return none("no variance: every subject has the same outcome")
        chi2, p, dof, _ = stats.chi2_contingency(table)
        v = math.sqrt(chi2 / (n * (min(table.shape) - 1)))
        return TestResult(measure, factor, within, "chi2", (float(dof),), float(chi2), float(p),
                          "V", v, n)
    small = [lab for lab, g in keep if len(g) < 2]
    if small:
        keep = [(lab, g) for lab, g in keep if len(g) >= 2]
        groups = [g for _, g in keep]
        n = int(sum(len(g) for g in groups))
        if len(groups) < 2:
            return none("fewer than two groups with two or more subjects")
        note = f"{factor} = {', '.join(small)} left out (fewer than two subjects with data)"
        r = compare(measure, kind, factor, within, [lab for lab, _ in keep], groups)
        return TestResult(*[getattr(r, f) for f in ("measure", "factor", "within", "test", "df",
                          "statistic", "p", "effect_name", "effect", "n")], note=note)
    if all(np.ptp(g) == 0 for g in groups):
        return none("no variance within groups")
    if len(groups) == 2:
        a, b = groups
        res = stats.ttest_ind(a, b)
        sp = math.sqrt(((len(a) - 1) * a.var(ddof=1) + (len(b) - 1) * b.var(ddof=1))
                       / (len(a) + len(b) - 2))
        d = (a.mean() - b.mean()) / sp if sp > 0 else math.nan
        return TestResult(measure, factor, within, "t", (float(len(a) + len(b) - 2),),
                          float(res.statistic), float(res.pvalue), "d", float(d), n)
    res = stats.f_oneway(*groups)
    allx = np.concatenate(groups)
    ss_total = float(((allx - allx.mean()) ** 2).sum())
    ss_between = float(sum(len(g) * (g.mean() - allx.mean()) ** 2 for g in groups))
    eta2 = ss_between / ss_total if ss_total > 0 else math.nan
    return TestResult(measure, factor, within, "F", (float(len(groups) - 1), float(n - len(groups))),
                      float(res.statistic), float(res.pvalue), "eta2", eta2, n)


def contrast_test(measure: str, within: str, x) -> TestResult:
    """A within-subject contrast against 0: one-sample t (scipy.stats.ttest_1samp), d_z."""
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    n = len(x)
    if n < 2 or np.ptp(x) == 0:
        return TestResult(measure, "contrast vs 0", within, "none", (), math.nan, math.nan, "",
                          math.nan, n, "no variance" if n >= 2 else "fewer than two subjects")
    res = stats.ttest_1samp(x, 0.0)
    return TestResult(measure, "contrast vs 0", within, "t", (float(n - 1),), float(res.statistic),
                      float(res.pvalue), "d", float(x.mean() / x.std(ddof=1)), n)


def design_tests(df: pd.DataFrame, measures, factors) -> list[TestResult]:
    """Every test the between-subjects design supports, measure by measure; a
    within-subject contrast is also tested against 0 in every group."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # near-constant groups: scipy says so
        return _design_tests(df, measures, factors)


def _design_tests(df: pd.DataFrame, measures, factors) -> list[TestResult]:
    out = []
    factors = [f for f in factors if f in df.columns]
    for m in measures:
        if m.name not in df.columns:
            continue
        if m.kind == "contrast":
            for key, block in df.groupby(factors, sort=True):
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(factors, key))
                out.append(contrast_test(m.name, within, block[m.name]))
        for f in factors:
            levels = sorted(df[f].unique().tolist())
            if len(levels) < 2:
                continue
            others = [o for o in factors if o != f]
            blocks = [((), df)] if not others else list(df.groupby(others, sort=True))
            for key, block in blocks:
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(others, key))
                groups = [block.loc[block[f] == lev, m.name].to_numpy() for lev in levels]
                out.append(compare(m.name, m.kind, f, within, [fmt_level(l) for l in levels],
                                   groups))
    return out


def fmt_level(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def planned_contrasts(df: pd.DataFrame, contrasts, factors) -> list[TestResult]:
    """Each planned two-level comparison, within each level of the other factors."""
    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for c in contrasts:
            if c.factor not in df or not set(c.levels) <= set(df[c.factor]):
                continue                      # a run without one of the levels: nothing to compare
            others = [f for f in factors if f != c.factor and f in df.columns]
            blocks = [((), df)] if not others else list(df.groupby(others, sort=True))
            for key, block in blocks:
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(others, key))
                groups = [block.loc[block[c.factor] == lev, c.measure].to_numpy() for lev in c.levels]
                r = compare(c.measure, "continuous", f"{c.levels[0]} vs {c.levels[1]}", within,
                            list(c.levels), groups)
                out.append(TestResult(*[getattr(r, f) for f in ("measure", "factor", "within", "test",
                                       "df", "statistic", "p", "effect_name", "effect", "n")],
                                      note=(c.label + (f"; {r.note}" if r.note else "")) if c.label else r.note))
    return out


def pattern_check(df: pd.DataFrame, pattern) -> tuple[str, TestResult | None]:
    """Whether a published pattern is reproduced, with the t test behind the verdict."""
    block = df
    for k, v in pattern.at.items():
        block = block[block[k] == v]
    a = block.loc[block[pattern.factor] == pattern.levels[0], pattern.measure].to_numpy()
    b = block.loc[block[pattern.factor] == pattern.levels[1], pattern.measure].to_numpy()
    where = ", ".join(f"{k} = {fmt_level(v)}" for k, v in pattern.at.items())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t = compare(pattern.measure, "continuous", pattern.factor, where, list(pattern.levels), [a, b])
    if t.test == "none":
        return ("not testable", t)
    sig = t.p < 0.05
    ok = {"greater": sig and t.statistic > 0, "less": sig and t.statistic < 0, "none": not sig}[pattern.expect]
    return ("reproduced" if ok else "not reproduced", t)


def random_effects(d, v) -> dict:
    """DerSimonian-Laird random-effects pooled estimate of effect sizes d with variances v."""
    d, v = np.asarray(d, dtype=float), np.asarray(v, dtype=float)
    keep = np.isfinite(d) & np.isfinite(v) & (v > 0)
    d, v = d[keep], v[keep]
    w = 1.0 / v
    fixed = (w * d).sum() / w.sum()
    q = (w * (d - fixed) ** 2).sum()
    c = w.sum() - (w ** 2).sum() / w.sum()
    tau2 = max(0.0, (q - (len(d) - 1)) / c) if c > 0 else 0.0
    ws = 1.0 / (v + tau2)
    est = (ws * d).sum() / ws.sum()
    se = math.sqrt(1.0 / ws.sum())
    return {"k": int(len(d)), "d": float(est), "ci_low": float(est - 1.96 * se),
            "ci_high": float(est + 1.96 * se), "tau2": float(tau2), "Q": float(q)}


def dz_with_variance(x) -> tuple[float, float]:
    """d_z = mean / SD of a within-subject contrast and its sampling variance 1/n + d^2/(2n)."""
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    n = len(x)
    d = x.mean() / x.std(ddof=1)
    return float(d), float(1.0 / n + d * d / (2.0 * n))


def apa_p(p: float) -> str:
    if math.isnan(p):
        return "p = n/a"
    if p < 0.001:
        return "p < .001"
    return "p = " + f"{p:.3f}".lstrip("0")


def _num(x: float, digits: int = 2) -> str:
    return f"{x:.{digits}f}"


def _no_zero(x: float, digits: int = 2) -> str:
    s = f"{x:.{digits}f}"
    return s.replace("0.", ".", 1) if abs(x) < 1 else s


def apa(t: TestResult) -> str:
    """APA-style report, e.g. 't(58) = 3.21, p = .002, d = 0.83'."""
    if t.test == "none":
        return f"not tested ({t.note})"
    text = _apa(t)
    return f"{text} ({t.note})" if t.note else text


def _apa(t: TestResult) -> str:
    if t.test == "t":
        return f"t({t.df[0]:g}) = {_num(t.statistic)}, {apa_p(t.p)}, d = {_num(t.effect)}"
    if t.test == "F":
        return (f"F({t.df[0]:g}, {t.df[1]:g}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                f"η² = {_no_zero(t.effect)}")
    return (f"χ²({t.df[0]:g}, N = {t.n}) = {_num(t.statistic)}, {apa_p(t.p)}, "
            f"V = {_no_zero(t.effect)}")
