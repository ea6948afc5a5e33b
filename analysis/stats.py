"""Descriptive and inferential statistics for any declared design.

Intervals (`describe`), by the measure's kind (`infantsim.protocol.Measure`):
* binary (0/1 per subject): the Wilson score interval of the proportion;
* proportion, count, score, latency, and any measure with a declared bound: the bootstrap
  percentile interval of the mean (2,000 resamples), which cannot leave the range the
  data can take;
* continuous or contrast without bounds: the t interval of the mean.
All intervals are 95%.

Tests (one sign convention everywhere: a two-level effect is the first level minus the
second, with conditions in the order the run lists them and ages older minus younger):
* two groups: Welch's t by default (`equal_var=True` for Student's), Cohen's d with the
  pooled SD and its 95% CI (normal approximation, Hedges & Olkin 1985);
* more groups: Welch's one-way ANOVA by default (Student: the classic F), eta squared;
* binary measures: chi-square test of independence (Yates-corrected for 2 x 2), Cramer's V;
* a within-subject contrast: one-sample t against 0, d_z and its CI;
* a factorial design (two between-subjects factors, each with two or more levels): OLS
  with sum-to-zero contrasts and type III sums of squares (statsmodels `anova_lm`), F
  for each main effect and the interaction, partial eta squared with its 90% CI (the
  interval that matches a one-sided F test at .05; Steiger 2004), then the simple effects.
Families (each table) are corrected with Holm's method by default (`correction`), and both
the raw and the adjusted p are reported.
Published patterns get a verdict: a predicted null is "reproduced" only when an
equivalence test (TOST, Welch) against the pattern's smallest effect size of interest
is significant; a predicted direction needs that direction and p < alpha. Otherwise
"not reproduced" (the opposite, or equivalence where an effect was predicted) or
"inconclusive".
"""

from __future__ import annotations

import math
import warnings
import zlib
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy import optimize, stats

BOOTSTRAP = 2000
CORRECTIONS = ("holm", "bonferroni", "fdr_bh", "none")


@dataclass(frozen=True)
class Describe:
    n: int
    mean: float
    sd: float
    ci_low: float
    ci_high: float
    method: str = "t"


def _seed(key: str, seed: int) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(key.encode())])


def describe(values, measure=None, key: str = "", seed: int = 0) -> Describe:
    """N, M, SD (n - 1) and the 95% CI of the mean, by the measure's kind (module text).
    `key` and `seed` make a bootstrap reproducible: the same group gets the same interval."""
    x = np.asarray(values, dtype=float)
    x = x[~np.isnan(x)]
    n = len(x)
    if n == 0:
        return Describe(0, math.nan, math.nan, math.nan, math.nan, "")
    m = float(x.mean())
    if n < 2:
        return Describe(1, m, math.nan, math.nan, math.nan, "")
    sd = float(x.std(ddof=1))
    kind = getattr(measure, "kind", "continuous")
    if kind == "binary":
        lo, hi = wilson(int(x.sum()), n)
        return Describe(n, m, sd, lo, hi, "Wilson")
    if sd == 0.0:
        return Describe(n, m, 0.0, m, m, "none (no variance)")
    if measure is not None and measure.bounded:
        rng = _seed(key or getattr(measure, "name", ""), seed)
        means = x[rng.integers(0, n, size=(BOOTSTRAP, n))].mean(axis=1)
        lo, hi = np.percentile(means, [2.5, 97.5])
        return Describe(n, m, sd, float(lo), float(hi), "bootstrap percentile")
    lo, hi = stats.t.interval(0.95, n - 1, loc=m, scale=sd / math.sqrt(n))
    return Describe(n, m, sd, float(lo), float(hi), "t")


def wilson(k: float, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval of k successes in n (k may be n times a published
    proportion)."""
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def published_ci(value: float, n: int | None, sd: float | None, ci=None, kind: str = "continuous",
                 bounds=(None, None)) -> tuple[float, float] | None:
    """The 95% CI of a published group mean: the source's own; else Wilson from the
    proportion and N (binary), or t from M, SD and N cut to the measure's `bounds`; else None."""
    if ci is not None:
        return float(ci[0]), float(ci[1])
    if n is None or n < 1:
        return None
    if kind == "binary" and 0.0 <= value <= 1.0:
        return wilson(value * n, n)               # centred on the published proportion
    if sd is None or n < 2 or not sd >= 0.0:
        return None
    if sd == 0.0:
        return float(value), float(value)         # as `describe` gives a group with no variance
    lo, hi = stats.t.interval(0.95, n - 1, loc=value, scale=sd / math.sqrt(n))
    low, high = bounds
    return float(lo if low is None else max(lo, low)), float(hi if high is None else min(hi, high))


@dataclass(frozen=True)
class TestResult:
    measure: str
    factor: str            # the factor, "A x B" for an interaction, or "A - B" for a contrast
    within: str            # the levels of the other factors, e.g. "condition = standard"
    test: str              # "t", "Welch t", "F", "Welch F", "chi2" or "none"
    df: tuple[float, ...]
    statistic: float
    p: float
    effect_name: str
    effect: float
    n: int
    note: str = ""
    effect_ci: tuple[float, float] = (math.nan, math.nan)
    p_adj: float = math.nan
    correction: str = ""
    diff: float = math.nan          # first minus second level (two-level tests)


def _clean(groups):
    return [np.asarray(g, dtype=float)[~np.isnan(np.asarray(g, dtype=float))] for g in groups]


def cohens_d(a, b) -> tuple[float, tuple[float, float]]:
    """Cohen's d (pooled SD) of a - b and its 95% CI (Hedges & Olkin's normal approximation)."""
    na, nb = len(a), len(b)
    sp = math.sqrt(((na - 1) * a.var(ddof=1) + (nb - 1) * b.var(ddof=1)) / (na + nb - 2))
    if sp <= 0:
        return math.nan, (math.nan, math.nan)
    d = (a.mean() - b.mean()) / sp
    se = math.sqrt((na + nb) / (na * nb) + d * d / (2 * (na + nb)))
    return float(d), (float(d - 1.96 * se), float(d + 1.96 * se))


def compare(measure: str, kind: str, factor: str, within: str, labels, groups,
            equal_var: bool = False) -> TestResult:
    """The test that fits `groups` (one array per level of `factor`, in the order of the
    sign convention: a two-level effect is groups[0] - groups[1])."""
    groups = _clean(groups)
    keep = [(lab, g) for lab, g in zip(labels, groups) if len(g) > 0]
    groups = [g for _, g in keep]
    n = int(sum(len(g) for g in groups))
    name = f"{keep[0][0]} - {keep[1][0]}" if len(keep) == 2 else factor

    def none(note):
        return TestResult(measure, name, within, "none", (), math.nan, math.nan, "", math.nan, n, note)
    if len(groups) < 2:
        return none("fewer than two groups with data")
    if kind == "binary":
        table = np.array([[np.sum(g == 0), np.sum(g == 1)] for g in groups], dtype=float)
        table = table[:, table.sum(axis=0) > 0]
        if table.shape[1] < 2:
            return none("no variance: every subject has the same outcome")
        chi2, p, dof, _ = stats.chi2_contingency(table)
        v = math.sqrt(chi2 / (n * (min(table.shape) - 1)))
        diff = float(groups[0].mean() - groups[1].mean()) if len(groups) == 2 else math.nan
        return TestResult(measure, name, within, "chi2", (float(dof),), float(chi2), float(p),
                          "V", v, n, diff=diff)
    small = [lab for lab, g in keep if len(g) < 2]
    if small:
        keep2 = [(lab, g) for lab, g in keep if len(g) >= 2]
        if len(keep2) < 2:
            return none("fewer than two groups with two or more subjects")
        r = compare(measure, kind, factor, within, [lab for lab, _ in keep2], [g for _, g in keep2],
                    equal_var)
        return replace(r, note=f"{', '.join(small)} left out (fewer than two subjects with data)")
    if all(np.ptp(g) == 0 for g in groups):
        return none("no variance within groups")
    if len(groups) == 2:
        return _two_groups(measure, name, within, groups, n, equal_var)
    return _several_groups(measure, factor, within, groups, n, equal_var)


def _two_groups(measure, name, within, groups, n, equal_var) -> TestResult:
    """Student's or Welch's t, with Cohen's d and its 95% CI."""
    a, b = groups
    res = stats.ttest_ind(a, b, equal_var=equal_var)
    d, ci = cohens_d(a, b)
    if equal_var:
        df = float(len(a) + len(b) - 2)
    else:
        va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
        df = float((va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1)))
    return TestResult(measure, name, within, "t" if equal_var else "Welch t", (df,),
                      float(res.statistic), float(res.pvalue), "d", d, n, effect_ci=ci,
                      diff=float(a.mean() - b.mean()))


def _several_groups(measure, factor, within, groups, n, equal_var) -> TestResult:
    """The one-way F (classic or Welch's), with eta squared."""
    allx = np.concatenate(groups)
    ss_total = float(((allx - allx.mean()) ** 2).sum())
    ss_between = float(sum(len(g) * (g.mean() - allx.mean()) ** 2 for g in groups))
    eta2 = ss_between / ss_total if ss_total > 0 else math.nan
    if equal_var:
        res = stats.f_oneway(*groups)
        return TestResult(measure, factor, within, "F", (float(len(groups) - 1), float(n - len(groups))),
                          float(res.statistic), float(res.pvalue), "eta2", eta2, n)
    if any(np.ptp(g) == 0 for g in groups):
        # Welch's F weights each group by n / variance: undefined for a constant group
        res = stats.f_oneway(*groups)
        return TestResult(measure, factor, within, "F", (float(len(groups) - 1), float(n - len(groups))),
                          float(res.statistic), float(res.pvalue), "eta2", eta2, n,
                          "classic F: Welch's is undefined with a group without variance")
    from statsmodels.stats.oneway import anova_oneway
    res = anova_oneway(groups, use_var="unequal")
    return TestResult(measure, factor, within, "Welch F", (float(res.df_num), float(res.df_denom)),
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
    d, v = dz_with_variance(x)
    e = 1.96 * math.sqrt(v)
    return TestResult(measure, "contrast vs 0", within, "t", (float(n - 1),), float(res.statistic),
                      float(res.pvalue), "d_z", d, n, effect_ci=(d - e, d + e), diff=float(x.mean()))


def partial_eta2_ci(f: float, df1: float, df2: float, level: float = 0.90) -> tuple[float, float]:
    """CI of partial eta squared by inverting the noncentral F (Steiger 2004):
    eta2 = lambda / (lambda + df1 + df2 + 1) at the noncentrality bounds."""
    lo_q, hi_q = (1 + level) / 2, (1 - level) / 2

    def g(lam, q):
        c = stats.ncf.cdf(f, df1, df2, lam)
        return (0.0 if not math.isfinite(c) else c) - q    # far out, scipy's cdf is NaN: 0

    def bound(q):
        if g(0.0, q) < 0:         # even lambda = 0 puts F above this quantile
            return 0.0
        hi = max(10.0, 2 * f * df1)
        while g(hi, q) > 0:
            hi *= 2
        return optimize.brentq(g, 0.0, hi, args=(q,))
    l1, l2 = bound(lo_q), bound(hi_q)
    conv = lambda lam: lam / (lam + df1 + df2 + 1)
    return conv(l1), conv(l2)


def factorial_anova(df: pd.DataFrame, measure: str, factors) -> list[TestResult]:
    """Two between-subjects factors: main effects and the interaction (module text)."""
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm
    d = df[[measure] + list(factors)].dropna()
    a, b = factors
    cells = d.groupby([a, b]).size()
    levels = [d[a].nunique(), d[b].nunique()]
    n = len(d)
    def none(note):
        return [TestResult(measure, f"{a} x {b}", "", "none", (), math.nan, math.nan, "", math.nan,
                           n, note)]
    if len(cells) < levels[0] * levels[1] or cells.min() < 2:
        return none("not every cell has two or more subjects")
    if np.ptp(d[measure].to_numpy(dtype=float)) == 0:
        return none("no variance")
    # degenerate cells (a factor left with one level once missing values are dropped, or
    # no variance within any cell): no F exists; a row says so instead of a crash or an
    # endless search for the CI of an infinite F
    one = [f for f, k in zip(factors, levels) if k < 2]
    if one:
        return none(f"not computable: {one[0]} has one level with data")
    if float(d.groupby([a, b])[measure].var(ddof=1).max()) == 0:
        return none("not computable: no variance within any cell")
    data = d.rename(columns={measure: "y", a: "A", b: "B"}).assign(
        A=lambda x: x["A"].astype(str), B=lambda x: x["B"].astype(str))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            fit = smf.ols("y ~ C(A, Sum) * C(B, Sum)", data=data).fit()
            table = anova_lm(fit, typ=3)
        except (ValueError, np.linalg.LinAlgError) as e:
            return none(f"not computable: {str(e).splitlines()[0] if str(e) else type(e).__name__}")
    ss_err, df_err = float(table.loc["Residual", "sum_sq"]), float(table.loc["Residual", "df"])
    out = []
    for term, name in (("C(A, Sum)", a), ("C(B, Sum)", b), ("C(A, Sum):C(B, Sum)", f"{a} x {b}")):
        ss, df1, f, p = (float(table.loc[term, k]) for k in ("sum_sq", "df", "F", "PR(>F)"))
        eta = ss / (ss + ss_err) if ss + ss_err > 0 else math.nan
        ci = partial_eta2_ci(f, df1, df_err) if math.isfinite(f) else (math.nan, math.nan)
        out.append(TestResult(measure, name, "type III, sum contrasts", "F", (df1, df_err), f, p,
                              "partial eta2", eta, n, effect_ci=ci))
    return out


# how APA text names each correction: "p = .079 (Holm-adjusted)"
CORRECTION_NAMES = {"holm": "Holm", "bonferroni": "Bonferroni", "fdr_bh": "Benjamini-Hochberg",
                    "sidak": "Sidak", "holm-sidak": "Holm-Sidak", "fdr_by": "Benjamini-Yekutieli"}


def adjust(ps, method: str = "holm") -> list[float]:
    """The adjusted p values of one family (a NaN p, a test not run, stays NaN). Holm's is
    statsmodels' `multipletests` arithmetic done here: its Holm branch calls gc.collect()."""
    if method not in CORRECTIONS:
        raise ValueError(f"unknown correction {method!r}; choose one of {', '.join(CORRECTIONS)}")
    ps = np.array([float(p) for p in ps], dtype=float)
    ok = np.isfinite(ps)
    p = ps[ok]
    if method == "holm" and len(p):        # step-down: max over k <= i of (m - k) p_(k), <= 1
        order = np.argsort(p)
        p[order] = np.minimum(np.maximum.accumulate(p[order] * np.arange(len(p), 0, -1)), 1.0)
    elif method != "none" and len(p):
        from statsmodels.stats.multitest import multipletests
        p = multipletests(p, method=method)[1]
    ps[ok], ps[~ok] = p, math.nan
    return ps.tolist()


def correct(tests: list[TestResult], method: str = "holm") -> list[TestResult]:
    """Adjust the p values of one family of tests (those that were run)."""
    adj = adjust([t.p if t.test != "none" else math.nan for t in tests], method)
    return [replace(t, p_adj=pa, correction=method) if math.isfinite(pa) else t
            for t, pa in zip(tests, adj)]


def level_order(df: pd.DataFrame, factor: str, order=None) -> list:
    """The levels of a factor in the sign convention's order: conditions as the run lists
    them (`order`), ages (and any numeric factor) from oldest to youngest."""
    levels = df[factor].dropna().unique().tolist()
    if order:
        rank = {v: i for i, v in enumerate(order)}
        return sorted(levels, key=lambda v: (rank.get(v, len(rank)), str(v)))
    try:
        return sorted(levels, key=float, reverse=True)
    except (TypeError, ValueError):
        return sorted(levels, key=str)


def design_tests(df: pd.DataFrame, measures, factors, orders=None, equal_var: bool = False,
                 correction: str = "holm") -> list[TestResult]:
    """Every test the between-subjects design supports, measure by measure: for a
    factorial design the full model first, then the simple effects of each factor within
    each level of the other; a within-subject contrast is also tested against 0 in every
    group. One family, corrected together."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # near-constant groups: scipy says so
        return correct(_design_tests(df, measures, factors, orders or {}, equal_var), correction)


def _design_tests(df, measures, factors, orders, equal_var) -> list[TestResult]:
    out = []
    factors = [f for f in factors if f in df.columns]
    varying = [f for f in factors if df[f].nunique() > 1]
    for m in measures:
        if m.name not in df.columns or df[m.name].isna().all():
            continue
        if m.kind == "contrast":
            for key, block in df.groupby(factors, sort=True):
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(factors, key))
                out.append(contrast_test(m.name, within, block[m.name]))
        if len(varying) == 2 and m.kind != "binary":
            out += factorial_anova(df, m.name, varying)
        for f in varying:
            levels = level_order(df, f, orders.get(f))
            others = [o for o in factors if o != f]
            blocks = [((), df)] if not others else list(df.groupby(others, sort=True))
            for key, block in blocks:
                key = key if isinstance(key, tuple) else (key,)
                within = ", ".join(f"{o} = {fmt_level(v)}" for o, v in zip(others, key))
                groups = [block.loc[block[f] == lev, m.name].to_numpy() for lev in levels]
                out.append(compare(m.name, m.kind, f, within, [fmt_level(l) for l in levels],
                                   groups, equal_var))
    return out


def fmt_level(v) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return str(v)


def dz_with_variance(x) -> tuple[float, float]:
    """d_z = mean / SD of a within-subject contrast and its sampling variance 1/n + d^2/(2n)."""
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    n = len(x)
    d = x.mean() / x.std(ddof=1)
    return float(d), float(1.0 / n + d * d / (2.0 * n))
