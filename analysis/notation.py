"""How a number and a test are written: APA 7 style (Publication Manual, 7th ed., 6.36-6.46),
with statistical symbols marked as Markdown italics (*t*, *p*, *d*, *M*, *SD*, *N*) that
each format renders (`plain` strips them for the terminal and the CSVs)."""

from __future__ import annotations

import math

from .stats import CORRECTION_NAMES, TestResult

def fmt_num(x: float, digits: int = 2) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def apa_p(p: float, name: str = "p") -> str:
    if math.isnan(p):
        return f"{name} = n/a"
    if p < 0.001:
        return f"{name} < .001"
    return f"{name} = " + f"{p:.3f}".lstrip("0")

def _num(x: float, digits: int = 2) -> str:
    return f"{x:.{digits}f}"

def _no_zero(x: float, digits: int = 2) -> str:
    s = f"{x:.{digits}f}"
    return s.replace("0.", ".", 1) if abs(x) < 1 else s

def _df(x: float) -> str:
    return f"{x:g}" if float(x).is_integer() else f"{x:.1f}"

def statistic_text(t: TestResult) -> str:
    """The test statistic with its df, e.g. 'Welch t(57.3) = 3.21'."""
    if t.test == "none":
        return "not tested"
    if t.test == "chi2":
        return f"χ²({_df(t.df[0])}, N = {t.n}) = {_num(t.statistic)}"
    return f"{t.test}({', '.join(_df(x) for x in t.df)}) = {_num(t.statistic)}"

def effect_text(t: TestResult) -> str:
    """The effect size with its CI, e.g. 'd = 0.83 [0.30, 1.36]' (partial η²: 90% CI)."""
    if t.test == "none" or not math.isfinite(t.effect):
        return ""
    name = {"eta2": "η²", "partial eta2": "partial η²"}.get(t.effect_name, t.effect_name)
    small = t.effect_name in ("eta2", "partial eta2", "V")
    f = _no_zero if small else _num
    lo, hi = t.effect_ci
    ci = f" [{f(lo)}, {f(hi)}]" if math.isfinite(lo) and math.isfinite(hi) else ""
    return f"{name} = {f(t.effect)}{ci}"

def apa(t: TestResult) -> str:
    """APA-style report, e.g. 'Welch t(57.3) = 3.21, p = .002, d = 0.83, 95% CI [0.30, 1.36]'."""
    if t.test == "none":
        return f"not tested ({t.note})"
    text = _apa(t)
    if math.isfinite(t.p_adj) and t.correction not in ("", "none"):
        text += f", {apa_p(t.p_adj)} ({CORRECTION_NAMES.get(t.correction, t.correction)}-adjusted)"
    return f"{text} ({t.note})" if t.note else text

def _ci(t: TestResult, level: str = "95%") -> str:
    lo, hi = t.effect_ci
    return f", {level} CI [{_num(lo)}, {_num(hi)}]" if math.isfinite(lo) and math.isfinite(hi) else ""

def _apa(t: TestResult) -> str:
    if t.test in ("t", "Welch t"):
        return (f"{t.test}({_df(t.df[0])}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                f"{t.effect_name} = {_num(t.effect)}{_ci(t)}")
    if t.test in ("F", "Welch F"):
        if t.effect_name == "partial eta2":
            return (f"F({_df(t.df[0])}, {_df(t.df[1])}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                    f"partial η² = {_no_zero(t.effect)}, 90% CI [{_no_zero(t.effect_ci[0])}, "
                    f"{_no_zero(t.effect_ci[1])}]")
        return (f"{t.test}({_df(t.df[0])}, {_df(t.df[1])}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                f"η² = {_no_zero(t.effect)}")
    return (f"χ²({_df(t.df[0])}, N = {t.n}) = {_num(t.statistic)}, {apa_p(t.p)}, "
            f"V = {_no_zero(t.effect)}")


def p_text(x: float) -> str:
    """A p value as the tables print it: "< .001" or "= .042" without the p."""
    return apa_p(x).split(" ", 1)[1] if math.isfinite(x) else ""
