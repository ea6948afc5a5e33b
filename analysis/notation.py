"""How a number and a test are written: APA 7 style (Publication Manual, 7th ed., 6.36-6.46),
with statistical symbols marked as Markdown italics (*t*, *p*, *d*, *M*, *SD*, *N*) that
each format renders (`plain` strips them for the terminal and the CSVs)."""

from __future__ import annotations

import math
import re

from .stats import CORRECTION_NAMES, TestResult

# a statistical symbol is marked by two private-use characters, which no user text holds:
# `as_md`, `as_html`, `latex.latex_text` and `plain` turn it into *x*, <i>x</i>, \textit{x}
# and x, and an asterisk in a condition's or a hypothesis's name stays an asterisk
_ON, _OFF = "\ue000", "\ue001"
_SYMBOL = re.compile(f"{_ON}(.*?){_OFF}", re.S)


def sym(name: str) -> str:
    """A statistical symbol in italics (APA 7, 6.42): *t*, *p*, *M*, partial *η*²."""
    return f"{_ON}{name}{_OFF}"


def plain(text: str) -> str:
    """Text without the italics (the terminal, a CSV cell)."""
    return _SYMBOL.sub(r"\1", text)


def as_md(text: str) -> str:
    """Text with its symbols as Markdown italics."""
    return _SYMBOL.sub(r"*\1*", text)


def as_html(escaped: str) -> str:
    """HTML-escaped text with its symbols in <i>."""
    return _SYMBOL.sub(r"<i>\1</i>", escaped)


def pieces(text: str) -> list[tuple[str, bool]]:
    """The text as (piece, is a symbol) in order (for LaTeX, which escapes each)."""
    out, pos = [], 0
    for m in _SYMBOL.finditer(text):
        out += [(text[pos:m.start()], False), (m.group(1), True)]
        pos = m.end()
    return [x for x in out + [(text[pos:], False)] if x[0]]


def fmt_num(x: float, digits: int = 2) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def apa_p(p: float, name: str = "p") -> str:
    name = sym(name)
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
        return f"{sym('χ')}²({_df(t.df[0])}, {sym('N')} = {t.n}) = {_num(t.statistic)}"
    return f"{_test_name(t.test)}({', '.join(_df(x) for x in t.df)}) = {_num(t.statistic)}"


def _test_name(test: str) -> str:
    """'Welch t' as 'Welch *t*', 'F' as '*F*'."""
    head, _, letter = test.rpartition(" ")
    return f"{head} {sym(letter)}".strip()


EFFECT_NAMES = {"eta2": f"{sym('η')}²", "partial eta2": f"partial {sym('η')}²", "d": sym("d"),
                "d_z": f"{sym('d')}_z", "V": sym("V")}


def effect_text(t: TestResult) -> str:
    """The effect size with its CI, e.g. 'd = 0.83 [0.30, 1.36]' (partial η²: 90% CI)."""
    if t.test == "none" or not math.isfinite(t.effect):
        return ""
    name = EFFECT_NAMES.get(t.effect_name, t.effect_name)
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
        return (f"{_test_name(t.test)}({_df(t.df[0])}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                f"{EFFECT_NAMES.get(t.effect_name, t.effect_name)} = {_num(t.effect)}{_ci(t)}")
    if t.test in ("F", "Welch F"):
        if t.effect_name == "partial eta2":
            return (f"{sym('F')}({_df(t.df[0])}, {_df(t.df[1])}) = {_num(t.statistic)}, {apa_p(t.p)}, "
                    f"{EFFECT_NAMES['partial eta2']} = {_no_zero(t.effect)}, 90% CI [{_no_zero(t.effect_ci[0])}, "
                    f"{_no_zero(t.effect_ci[1])}]")
        return (f"{_test_name(t.test)}({_df(t.df[0])}, {_df(t.df[1])}) = {_num(t.statistic)}, "
                f"{apa_p(t.p)}, {EFFECT_NAMES['eta2']} = {_no_zero(t.effect)}")
    return (f"{sym('χ')}²({_df(t.df[0])}, {sym('N')} = {t.n}) = {_num(t.statistic)}, {apa_p(t.p)}, "
            f"{sym('V')} = {_no_zero(t.effect)}")


def p_text(x: float) -> str:
    """A p value as the tables print it: "< .001" or "= .042" without the p."""
    return apa_p(x).split(" ", 1)[1] if math.isfinite(x) else ""
