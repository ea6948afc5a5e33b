"""Psychology-style result tables for any paradigm folder, from its records alone.

`report(folder, fmt)` reads `subjects.csv` and `manifest.json` (which carries the
declared design), so a new paradigm gets its table without code here.
"""

from __future__ import annotations

import html
import io
import math
import re
import warnings
from dataclasses import replace
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError
from infantsim.learner import TERMS
from infantsim.protocol import Design
from infantsim.records import find_results, load_paradigm

from .accounts import account_table, tidy_rows

from .stats import (adjust, apa, describe, design_tests, effect_text, fmt_level,
                    oriented_expect, pattern_check, planned_contrasts, statistic_text, verdict)



def _f(x: float, digits: int = 2) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def curve_table(curve, subjects: pd.DataFrame, trials: pd.DataFrame, factors) -> tuple[list, list]:
    """Mean `curve.y` at each `curve.x`, one column per condition x age (side by side)."""
    if trials is None or curve.x not in trials or curve.y not in trials:
        return [], []
    t = trials[trials["phase"] == curve.phase] if "phase" in trials else trials
    t = t.merge(subjects[["subject"] + factors], on="subject")
    t = t.assign(**{curve.y: pd.to_numeric(t[curve.y].map(
        lambda v: {"True": 1.0, "False": 0.0}.get(v, v) if isinstance(v, str) else v), errors="coerce")})
    groups = sorted({tuple(r) for r in t[factors].itertuples(index=False)})
    head = [curve.x] + [" ".join(fmt_level(v) for v in g) for g in groups]
    means = t.groupby([curve.x] + factors)[curve.y].mean()
    body = []
    for x in sorted(t[curve.x].unique()):
        body.append([fmt_level(x)] + [_f(means.get((x,) + g, float("nan")), 3) for g in groups])
    return head, body


def trajectory_table(subjects: pd.DataFrame) -> tuple[list, list]:
    """The developmental trajectory, by age over all conditions: the mean stage reached,
    each term's mean evidence (effective observations per free parameter) and the share of
    infants for whom it is usable (`usable_age_*` not missing), then the mean age at which each
    term first counted as usable in the oldest group's lives. Empty without the columns."""
    if "evidence_forward" not in subjects or subjects["evidence_forward"].isna().all():
        return [], []
    head = (["age_months", "N", "stage M"] + [f"evidence {t}" for t in TERMS]
            + [f"usable {t} %" for t in TERMS])
    body = []
    for age, g in subjects.groupby("age_months", sort=True):
        body.append([fmt_level(age), str(len(g)), _f(g["stage"].astype(float).mean())]
                    + [_f(g[f"evidence_{t}"].mean()) for t in TERMS]
                    + [f"{100 * g[f'usable_age_{t}'].notna().mean():.0f}" for t in TERMS])
    # milestones from the oldest infants, whose lives span the others' (younger ones are
    # censored at their age); "never" if no infant of that age got there
    oldest = subjects[subjects["age_months"] == subjects["age_months"].max()]
    first = [f"first usable, mean age of the {fmt_level(oldest['age_months'].iloc[0])}-month-olds",
             "", ""] + [""] * len(TERMS) + [
        (_f(oldest[f"usable_age_{t}"].mean(), 1) if oldest[f"usable_age_{t}"].notna().any() else "never")
        for t in TERMS]
    return head, body + [first]


def _orders(manifest: dict) -> dict:
    return {"condition": list(manifest.get("conditions") or [])}


def paradigm_tables(manifest: dict, subjects: pd.DataFrame, trials: pd.DataFrame | None = None,
                    equal_var: bool = False, correction: str = "holm") -> dict:
    """The numbers of one paradigm's report: descriptives, tests, planned contrasts,
    published values and patterns, the meta-analysis, curves and the trajectory."""
    design = Design.from_dict(manifest["design"])
    factors = list(design.between)
    orders = _orders(manifest)
    seed = int(manifest.get("seed") or 0)
    rows = []
    for key, block in subjects.groupby(factors, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        row = {f: fmt_level(v) for f, v in zip(factors, key)}
        row["stage"] = ",".join(str(s) for s in sorted(block["stage"].unique()))
        stage = pd.to_numeric(block["stage"], errors="coerce")
        row["stage_range"] = (stage.min(), stage.max())
        for m in design.measures:
            # a measure this group does not record (all missing) gets no row
            has = m.name in block and block[m.name].notna().any()
            row[m.name] = (describe(block[m.name], m, f"{m.name}|{'|'.join(map(str, key))}", seed)
                           if has else None)
        rows.append(row)
    tests = design_tests(subjects, design.measures, factors, orders, equal_var, correction)
    contrasts = planned_contrasts(subjects, design.contrasts, factors, orders, equal_var, correction)
    curves = [(c, *curve_table(c, subjects, trials, factors)) for c in design.curves]
    pattern_rows = pattern_verdicts(design.patterns, subjects, orders, equal_var, correction)
    meta = None
    if design.meta is not None and design.meta.measure in subjects:
        from .meta import by_age, summary
        meta = summary(design.meta, subjects, factors)
        meta["by_age"] = by_age(meta, subjects)
    return {"paradigm": manifest["paradigm"], "design": design, "factors": factors,
            "manifest": manifest, "rows": rows, "tests": tests, "contrasts": contrasts,
            "curves": [c for c in curves if c[1]], "trajectory": trajectory_table(subjects),
            "patterns": pattern_rows, "published": published_rows(design, manifest, rows, subjects),
            "meta": meta, "correction": correction, "equal_var": equal_var}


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


def published_rows(design, manifest: dict, rows: list[dict], subjects: pd.DataFrame) -> list[dict]:
    """Published values beside the simulated groups they apply to (same condition, age
    and the settings the number assumes), on the published number's own scale. A row
    whose measure was not produced, or that applies to no group of the run, is left out."""
    params = manifest.get("params") or {}
    out = []
    for pub in design.published:
        match = [r for r in rows if r.get(pub.measure) is not None and pub.applies(
            r.get("condition"), float(r.get("age_months", "nan")), params.get(r.get("condition"), {}))]
        if not match:
            continue
        status = {"A": "approximate (A)", "S": "exact, secondary source (S)",
                  "E": "exact (E)"}.get(pub.status, pub.status)
        where = ", ".join(x for x in (
            f"condition = {pub.condition}" if pub.condition else "",
            f"age = {fmt_level(pub.age_months)}" if pub.age_months is not None else "",
            f"ages {fmt_level(pub.age_range[0])}-{fmt_level(pub.age_range[1])}" if pub.age_range else "")
            if x) or "all"
        base = {"measure": pub.measure, "published group": where, "status": status,
                "source": pub.source}
        if not isinstance(pub.value, (int, float)):
            out.append({**base, "scale": "text", "published": str(pub.value), "simulated group": "",
                        "simulated": "", "n": sum(r[pub.measure].n for r in match),
                        "note": "a description: not compared"})
        elif pub.scale == "d":
            from .stats import dz_with_variance
            for r in match:
                g = subjects[(subjects["condition"] == r["condition"])
                             & (subjects["age_months"].map(fmt_level) == r["age_months"])][pub.measure]
                d, _ = dz_with_variance(g)
                out.append({**base, "scale": "d", "published": f"{pub.value:g}",
                            "simulated group": f"{r['condition']}, age {r['age_months']}",
                            "simulated": _f(d), "n": int(g.notna().sum()),
                            "note": "simulated d_z (within subjects)"})
        else:
            n = sum(r[pub.measure].n for r in match)
            m = sum(r[pub.measure].mean * r[pub.measure].n for r in match) / n
            groups = "; ".join(f"{r['condition']}, age {r['age_months']}" for r in match)
            out.append({**base, "scale": "M", "published": f"{pub.value:g}", "simulated group": groups,
                        "simulated": _f(m), "n": n, "note": "mean over the matching groups"})
    return out


def _meta_rows(t: dict) -> list[list[str]]:
    m = t.get("meta")
    if not m:
        return []
    rows = []
    for key, label in (("pooled", f"published, random effects over {m['meta'].cluster} means"
                        if m["meta"].cluster else None),
                       ("pooled_all", "published, random effects over all effect sizes "
                        "(ignores their dependence)")):
        if label is None:
            continue
        for method, pl in m[key].items():
            rows.append([f"{label}, {method}", str(pl["k"]), f"{pl['d']:.2f}",
                         f"[{pl['ci_low']:.2f}, {pl['ci_high']:.2f}]", f"{pl['tau2']:.3f}"])
    for s in m["simulated"]:
        e = 1.96 * s["d_var"] ** 0.5
        rows.append([f"{s['label']} ({m['meta'].measure}, d_z)", str(s["n"]), f"{s['d']:.2f}",
                     f"[{s['d'] - e:.2f}, {s['d'] + e:.2f}]", ""])
    return rows


def _grid(t: dict) -> tuple[list[str], list[list[str]]]:
    """Long format: one row per measure x group."""
    head = ["measure"] + t["factors"] + ["stage", "N", "M", "SD", "95% CI", "CI method"]
    body = []
    for m in t["design"].measures:
        for r in t["rows"]:
            d = r[m.name]
            if d is None:
                continue
            ci = f"[{_f(d.ci_low)}, {_f(d.ci_high)}]" if d.n > 1 else ""
            body.append([m.name] + [r[f] for f in t["factors"]]
                        + [r["stage"], str(d.n), _f(d.mean), _f(d.sd), ci, d.method])
    return head, body


# In Markdown (and the APA text, which uses its headings) HTML passes through raw: a "<"
# that could open a tag and a "&" that could start an entity are escaped, wherever the text
# came from (a manifest, a study's hypothesis, a layout's sidecar); "p < .001" and
# "Meltzoff & Rao" keep their bytes.
_HTML_START = re.compile(r"<(?=[A-Za-z/!?])|&(?=#?\w+;)")


def _md_escape(text: str) -> str:
    return _HTML_START.sub(lambda m: "&lt;" if m.group() == "<" else "&amp;", text)


def _md_table(head, body) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(lines)


_LATEX = (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"), ("#", r"\#"),
          ("$", r"\$"), ("{", r"\{"), ("}", r"\}"), ("~", r"\textasciitilde{}"),
          ("^", r"\textasciicircum{}"), ("<", r"$<$"), (">", r"$>$"), ("≤", r"$\leq$"),
          ("≥", r"$\geq$"), ("η²", r"$\eta^2$"), ("χ²", r"$\chi^2$"), ("η", r"$\eta$"),
          ("χ", r"$\chi$"), ("²", r"$^2$"), ("−", "-"), ("×", r"$\times$"), ("–", "--"),
          ("ρ", r"$\rho$"), ("Δ", r"$\Delta$"), ("σ", r"$\sigma$"), ("α", r"$\alpha$"), ("±", r"$\pm$"))


def _latex_escape(s: str) -> str:
    for a, b in _LATEX:
        s = s.replace(a, b)
    return s.encode("ascii", "replace").decode().replace("?", "?")


def _latex_table(head, body, caption) -> str:
    cols = "l" * len(head)
    lines = [r"\begin{table}[ht]", r"\centering", r"\scriptsize", f"\\caption{{{_latex_escape(caption)}}}",
             r"\resizebox{\textwidth}{!}{%", f"\\begin{{tabular}}{{{cols}}}", r"\hline",
             " & ".join(_latex_escape(h) for h in head) + r" \\", r"\hline"]
    lines += [" & ".join(_latex_escape(c) for c in row) + r" \\" for row in body]
    lines += [r"\hline", r"\end{tabular}}", r"\end{table}"]
    return "\n".join(lines)


LATEX_PREAMBLE = "\n".join([r"\documentclass{article}", r"\usepackage[T1]{fontenc}",
                            r"\usepackage[margin=2cm]{geometry}", r"\usepackage{graphicx}",
                            r"\begin{document}"])


def _html_table(head, body, caption) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in body)
    return f"<table>\n<caption>{html.escape(caption)}</caption>\n<thead><tr>{h}</tr></thead>\n<tbody>{b}</tbody>\n</table>"


def _p(x: float) -> str:
    """A p value as the tables print it: "< .001" or "= .042" without the p."""
    from .stats import apa_p
    return apa_p(x).split(" ", 1)[1] if math.isfinite(x) else ""


TEST_HEAD = ["measure", "effect", "within", "test", "p", "p adjusted", "effect size [CI]", "note"]


def _test_rows(tests) -> list[list[str]]:
    return [[x.measure, x.factor, x.within or "all", statistic_text(x), _p(x.p), _p(x.p_adj),
             effect_text(x), x.note] for x in tests]


PATTERN_HEAD = ["published pattern", "measure", "at", "expected", "result", "test", "p",
                "p adjusted", "effect size [CI]", "TOST p", "TOST p adjusted"]


def _pattern_rows(t: dict) -> list[list[str]]:
    out = []
    for r in t["patterns"]:
        pat, test = r["pattern"], r["test"]
        where = ", ".join(f"{k} = {fmt_level(v)}" for k, v in pat.at.items())
        out.append([f"{pat.source} ({pat.status})", pat.measure, where or "all", r["expected"],
                    r["verdict"], statistic_text(test), _p(test.p), _p(r["p_adj"]),
                    effect_text(test), _p(r["p_tost"]), _p(r["p_tost_adj"])])
    return out


PUB_HEAD = ["measure", "published group", "published", "scale", "status", "source",
            "simulated group", "simulated", "n", "note"]


def _pub_rows(t: dict) -> list[list[str]]:
    return [[str(r[k]) for k in PUB_HEAD] for r in t["published"]]


def sections(t: dict) -> list[tuple[str, str, list, list]]:
    """Every table of the report: (kind, title, head, body), in order."""
    head, body = _grid(t)
    c = t["correction"]
    out = [("descriptives", f"{t['paradigm']}: {t['design'].study}", head, body)]
    if t["tests"]:
        out.append(("tests", f"Tests ({'Student' if t['equal_var'] else 'Welch'}; factorial: "
                    f"OLS, type III; p adjusted: {c} over this table; a two-level effect is the "
                    "first level minus the second; partial η² with its 90% CI, d with its 95% CI)",
                    TEST_HEAD, _test_rows(t["tests"])))
    if t["contrasts"]:
        out.append(("contrasts", f"Planned comparisons (p adjusted: {c} over this table)",
                    TEST_HEAD, _test_rows(t["contrasts"])))
    if t["published"]:
        out.append(("published", "Published values (each on its own scale)", PUB_HEAD, _pub_rows(t)))
    if t["patterns"]:
        out.append(("patterns", f"Published patterns (a null needs equivalence, TOST; the "
                    f"results use the p values adjusted by {c} over this table)", PATTERN_HEAD,
                    _pattern_rows(t)))
    if t.get("accounts") is not None:
        out += _account_sections(t["accounts"])
    metas = _meta_rows(t)
    if metas:
        out.append(("meta", "Meta-analysis (statsmodels combine_effects; forest_plot.png)",
                    ["effect sizes", "k or n", "d", "95% CI", "tau2"], metas))
    from .meta import by_age_rows
    agehead, ages = by_age_rows((t.get("meta") or {}).get("by_age", []))
    if ages:
        out.append(("meta_by_age", "Meta-analysis by age: each account beside the infants of "
                    "that age (forest_by_age.png)", agehead, ages))
    for cv, ch, cb in t.get("curves", []):
        out.append((f"curve_{cv.y}", f"Learning curve: mean {cv.y} by {cv.x} (columns: "
                    f"{' x '.join(t['factors'])})", ch, cb))
    trh, trb = t.get("trajectory", ([], []))
    if trh:
        out.append(("trajectory", "Developmental trajectory: stage reached, evidence per term "
                    "(effective observations per free parameter) and % of infants for whom each "
                    "term is usable (development.png)", trh, trb))
    return out


def _account_sections(res: dict) -> list[tuple[str, str, list, list]]:
    """The accounts table (`infantsim.analysis.accounts`) and its cells; a paradigm with
    no published group mean gets a one-row table that says so."""
    from . import accounts
    head, body = accounts.table_rows(res)
    note = "; ".join(accounts.notes(res))
    if not head:
        return [("accounts", "Accounts against the infant data (experience graded, experience "
                 "threshold, maturation)", ["note"], [[note or "not compared"]])]
    out = [("accounts", accounts.title(res) + (f". {note[0].upper() + note[1:]}" if note else ""),
            head, body)]
    ch, cb = accounts.cell_rows(res)
    if ch:
        out.append(("accounts_cells", "Accounts by published cell: each account's simulated "
                    "mean beside the published one", ch, cb))
    return out


def render(t: dict, fmt: str = "md") -> str:
    """One paradigm's tables as Markdown, LaTeX (tables only; `report` wraps them in a
    document) or an HTML fragment (`report` makes the page)."""
    secs = sections(t)
    if fmt == "md":
        parts = [f"## {secs[0][1]}", "", _md_table(secs[0][2], secs[0][3])]
        for _, title, h, b in secs[1:]:
            parts += ["", title, "", _md_table(h, b)]
        return _md_escape("\n".join(parts) + "\n")
    if fmt == "latex":
        return "\n\n".join([f"\\section*{{{_latex_escape(secs[0][1])}}}"]
                           + [_latex_table(h, b, title) for _, title, h, b in secs]) + "\n"
    if fmt == "html":
        parts = [f"<h2>{html.escape(secs[0][1])}</h2>"]
        parts += [_html_table(h, b, title) for _, title, h, b in secs]
        return "\n".join(parts) + "\n"
    raise ValueError(fmt)


def write_figures(t: dict, subjects: pd.DataFrame, folder: Path) -> None:
    """The figures a design declares, beside the paradigm's records (skipped if read-only)."""
    try:
        if t["meta"] is not None:
            from .meta import forest_by_age, forest_plot
            forest_plot(t["meta"], Path(folder) / "forest_plot.png")
            if t["meta"].get("by_age"):
                forest_by_age(t["meta"]["by_age"], Path(folder) / "forest_by_age.png")
        if t.get("trajectory", ([], []))[0] and subjects["age_months"].nunique() > 1:
            plot_development(subjects, Path(folder) / "development.png")
        if subjects["age_months"].nunique() > 1:
            measures = {m.name: m for m in t["design"].measures}
            for m in t["design"].plot_by_age:
                if m in subjects:
                    plot_by_age(subjects, measures.get(m, m), Path(folder) / f"{m}_by_age.png",
                                int(t["manifest"].get("seed") or 0))
    except OSError:
        pass


def plot_by_age(subjects: pd.DataFrame, measure, path: Path, seed: int = 0) -> None:
    """Mean and 95% CI (the measure's own interval) against age, one line per condition,
    the error bars offset so that they do not overlap; N per point in the legend."""
    from . import style
    name = getattr(measure, "name", measure)
    conds = sorted(subjects["condition"].unique())
    ages = sorted(subjects["age_months"].unique())
    gap = min(b - a for a, b in zip(ages, ages[1:])) if len(ages) > 1 else 1.0
    width = min(0.4 * gap, 0.08 * (ages[-1] - ages[0])) if len(ages) > 1 else 0.0
    fig, ax = style.figure(figsize=(9, 4))
    for k, (cond, dx) in enumerate(zip(conds, style.offsets(len(conds), width))):
        g = subjects[subjects["condition"] == cond]
        here = [a for a in ages if (g["age_months"] == a).any()]
        d = [describe(g.loc[g["age_months"] == a, name], measure if not isinstance(measure, str) else None,
                      f"{name}|{cond}|{a}", seed) for a in here]
        ns = sorted({x.n for x in d})
        n_text = f"n = {ns[0]}" if len(ns) == 1 else f"n = {ns[0]}-{ns[-1]}"
        ax.errorbar([a + dx for a in here], [x.mean for x in d],
                    yerr=[[x.mean - x.ci_low if x.n > 1 else 0 for x in d],
                          [x.ci_high - x.mean if x.n > 1 else 0 for x in d]],
                    fmt="o-", ms=4, capsize=3, color=style.COLOURS[k % len(style.COLOURS)],
                    label=f"{style.words(cond)} ({n_text} per age)")
    ax.set_xlabel(style.words("age_months")); ax.set_ylabel(style.words(name))
    ax.set_xticks(ages, [fmt_level(a) for a in ages])
    ax.set_title(f"{style.words(name)} by age: mean and 95% CI")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    style.save(fig, path)


def plot_development(subjects: pd.DataFrame, path: Path) -> None:
    """Left: each term's evidence against age (symmetric log scale: linear below 1, so
    that no evidence is drawn at 0, not at an invented floor), with the usable criterion
    when the manifest's value is 1. Right: the mean stage reached, with the range over
    infants."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    ages = sorted(subjects["age_months"].unique())
    g = subjects.groupby("age_months")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for t, mark in zip(TERMS, "osD^"):
        m = g[f"evidence_{t}"].mean().reindex(ages)
        a1.plot(ages, m, marker=mark, label=f"P term: {t}")
    a1.axhline(1.0, color="grey", ls="--", lw=1, label="usable (default criterion)")
    a1.set_yscale("symlog", linthresh=1.0); a1.set_ylim(bottom=0.0); a1.set_xlabel("age (months)")
    a1.set_ylabel("evidence (effective observations per free parameter)"); a1.legend(fontsize=7)
    st = g["stage"].agg(["mean", "min", "max"]).reindex(ages).astype(float)
    a2.fill_between(ages, st["min"], st["max"], alpha=0.2, label="range over infants")
    a2.plot(ages, st["mean"], "o-", label="mean stage reached")
    a2.set_ylim(-0.2, 4.2); a2.set_xlabel("age (months)"); a2.set_ylabel("stage reached (0-4)")
    a2.legend(fontsize=7)
    save_figure(fig, path)


# ---- tidy tables, APA text, the run summary -----------------------------------------
def _test_record(paradigm: str, family: str, x) -> dict:
    df = list(x.df) + [math.nan, math.nan]
    return {"paradigm": paradigm, "family": family, "measure": x.measure, "effect": x.factor,
            "within": x.within, "test": x.test, "df1": df[0], "df2": df[1],
            "statistic": x.statistic, "p": x.p, "p_adjusted": x.p_adj, "correction": x.correction,
            "effect_size": x.effect_name, "effect_size_value": x.effect,
            "effect_size_ci_low": x.effect_ci[0], "effect_size_ci_high": x.effect_ci[1],
            "difference": x.diff, "n": x.n, "note": x.note}


def tidy(t: dict) -> dict[str, pd.DataFrame]:
    """The report as tidy long tables, one per kind: every column holds one kind of value."""
    par, out = t["paradigm"], {}
    kinds = {m.name: m.kind for m in t["design"].measures}
    out["descriptives"] = pd.DataFrame([
        {"paradigm": par, "measure": m.name, "kind": kinds[m.name],
         **{f: r[f] for f in t["factors"]}, "stage_min": r["stage_range"][0],
         "stage_max": r["stage_range"][1], "n": r[m.name].n,
         "mean": r[m.name].mean, "sd": r[m.name].sd, "ci_low": r[m.name].ci_low,
         "ci_high": r[m.name].ci_high, "ci_method": r[m.name].method}
        for m in t["design"].measures for r in t["rows"] if r[m.name] is not None])
    out["tests"] = pd.DataFrame([_test_record(par, "tests", x) for x in t["tests"]]
                                + [_test_record(par, "planned", x) for x in t["contrasts"]])
    out["published"] = pd.DataFrame([
        {"paradigm": par, **{k.replace(" ", "_"): v for k, v in r.items() if k not in ("published", "simulated")},
         "published_value": pd.to_numeric(r["published"], errors="coerce"),
         "published_text": r["published"] if r["scale"] == "text" else "",
         "simulated_value": pd.to_numeric(r["simulated"], errors="coerce") if r["simulated"] else math.nan}
        for r in t["published"]])
    out["patterns"] = pd.DataFrame([
        {"paradigm": par, "source": r["pattern"].source, "status": r["pattern"].status,
         "measure": r["pattern"].measure,
         "at": ", ".join(f"{k} = {fmt_level(v)}" for k, v in r["pattern"].at.items()),
         "expected": r["expected"], "sesoi_d": r["pattern"].sesoi, "verdict": r["verdict"],
         "p_tost": r["p_tost"], "p_adjusted": r["p_adj"], "p_tost_adjusted": r["p_tost_adj"],
         **{k: v for k, v in _test_record(par, "patterns", r["test"]).items()
            if k in ("test", "df1", "df2", "statistic", "p", "effect_size_value", "difference", "n")}}
        for r in t["patterns"]])
    m = t.get("meta")
    if m:
        rows = []
        for key, what in (("pooled", "published, cluster means"), ("pooled_all", "published, all")):
            if key == "pooled" and not m["meta"].cluster:
                continue
            for method, pl in m[key].items():
                rows.append({"paradigm": par, "source": what, "method": method, "k_or_n": pl["k"],
                             "d": pl["d"], "ci_low": pl["ci_low"], "ci_high": pl["ci_high"],
                             "tau2": pl["tau2"]})
        for sm in m["simulated"]:
            e = 1.96 * sm["d_var"] ** 0.5
            rows.append({"paradigm": par, "source": sm["label"], "method": "d_z", "k_or_n": sm["n"],
                         "d": sm["d"], "ci_low": sm["d"] - e, "ci_high": sm["d"] + e, "tau2": math.nan})
        out["meta"] = pd.DataFrame(rows)
    trh, trb = t.get("trajectory", ([], []))
    if trh:
        body = [r for r in trb if not r[0].startswith("first usable")]
        cols = [h.replace(" %", "_pct").replace(" ", "_") for h in trh]
        tr = pd.DataFrame(body, columns=cols).apply(pd.to_numeric, errors="coerce")
        out["trajectory"] = tr.assign(paradigm=par)[["paradigm"] + cols]
    curves = []
    for cv, ch, cb in t.get("curves", []):
        for r in cb:
            for g, v in zip(ch[1:], r[1:]):
                curves.append({"paradigm": par, "curve": cv.y, "x_name": cv.x, "x": float(r[0]),
                               "group": g, "mean": pd.to_numeric(v, errors="coerce")})
    if curves:
        out["curves"] = pd.DataFrame(curves)
    if t.get("accounts") is not None:
        out["accounts"] = tidy_rows(t["accounts"], par)
    return {k: v for k, v in out.items() if len(v)}


def _design_name(subjects: pd.DataFrame, conds: str, ages: str, design) -> str:
    """'a 5 (condition) between-subjects design', '2 (condition) x 3 (age)', the factors
    with one level left out, and the within-subjects contrasts where the measures are."""
    k_c, k_a = subjects["condition"].nunique(), subjects["age_months"].nunique()
    parts = ([f"{k_c} (condition: {conds})"] if k_c > 1 else []) + \
        ([f"{k_a} (age: {ages} months)"] if k_a > 1 else [])
    between = (f"a {' x '.join(parts)} between-subjects design" if parts else
               f"a single group (condition {conds}, age {ages} months)")
    within = [x.name for x in design.measures if x.kind == "contrast" and x.name in subjects]
    if within:
        between += " with the stimuli within subjects (each one's contrasts: " + ", ".join(within) + ")"
    return between


def method_paragraph(t: dict, subjects: pd.DataFrame) -> str:
    """The Method: simulated participants by cell, ages, design, measures, the model and
    its settings, with the version and the seed."""
    m = t["manifest"]
    cells = subjects.groupby(["condition", "age_months"]).size()
    ns = sorted(set(cells.tolist()))
    per = f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}-{ns[-1]}"
    ages = ", ".join(fmt_level(a) for a in sorted(subjects["age_months"].unique()))
    conds = ", ".join(m.get("conditions") or sorted(subjects["condition"].unique()))
    first = next(iter((m.get("params") or {}).values()), {})
    defaults = m.get("defaults") or {}
    changed = [f"{k} = {v}" for k, v in first.items() if k in defaults and defaults[k] is not None
               and v != defaults[k]]
    measures = ", ".join(x.name for x in t["design"].measures if x.name in subjects
                         and subjects[x.name].notna().any())
    # the schedule's account only where the paradigm lives the schedule (not the robot's
    # demonstrations, not the arm's babbling)
    dev = first.get("development") if any(k.startswith("experience.") for k in first) else None
    who = t["design"].participant
    account = (f"each {who} lived its age of the experience schedule before the test "
               "(development from experience)" if dev == "experience" else
               f"the paper's age timeline set each {who}'s stage (maturation)" if dev else
               f"each {who} went through the paradigm's own protocol before the test")
    order = {"none": " The order of trials was the same for every infant.",
             "latin_square": " The order of trials was counterbalanced within each cell by a "
                             "cyclic Latin square over the infants.",
             "full": " The order of trials was counterbalanced within each cell over all "
                     "possible orders in turn."}.get(first.get("counterbalance"), "")
    return (f"Method. Participants were {len(subjects)} simulated {who}s ({per} per cell) in "
            f"{_design_name(subjects, conds, ages, t['design'])} "
            f"({t['design'].study}).{order} {account[0].upper() + account[1:]}. Measures: {measures}. "
            f"The model is infantsim {m.get('infantsim', '?')} (Shon, Storz, Meltzoff & Rao "
            f"2007), with its default settings"
            + (f" except {'; '.join(changed)}" if changed else "")
            + f"; run seed {m.get('seed')}; the records are the same bytes for any number "
            "of workers.")


def _manifest_hypotheses(text, t: dict, subjects: pd.DataFrame) -> list[dict]:
    """The [[hypothesis]] tables of the study file a run came from (its manifest's copy,
    checked when the run was made; checked again here, as a manifest may be edited)."""
    import tomllib

    from infantsim.records import check_nesting
    what = f"{t['manifest'].get('paradigm')}'s manifest.json (its study)"
    try:
        check_nesting(str(text), what, toml=True)
        hyps = tomllib.loads(str(text)).get("hypothesis", [])
    except (tomllib.TOMLDecodeError, RecursionError):
        raise InfantsimError(f"{what} is not valid TOML; rerun `infantsim run`") from None
    ok = isinstance(hyps, list) and all(
        isinstance(h, dict) and h.get("measure") in subjects.columns
        and h.get("factor") in ("condition", "age_months") and h.get("direction") in
        ("greater", "less", "none") and isinstance(h.get("levels"), list)
        and len(h["levels"]) == 2 and isinstance(h.get("at") or {}, dict)
        and all(k in ("condition", "age_months") for k in (h.get("at") or {}))
        and all(isinstance(v, (str, int, float)) and not isinstance(v, bool)
                for v in [*h["levels"], *(h.get("at") or {}).values()])
        for h in hyps)
    if not ok:
        raise InfantsimError(f"{what} has a malformed [[hypothesis]]; rerun `infantsim run`")
    return hyps


def hypothesis_paragraphs(t: dict, subjects: pd.DataFrame, power_dir: Path | None = None) -> list[str]:
    """A Results paragraph per hypothesis of the study file the run came from, and the
    power statement when a power run exists."""
    text = t["manifest"].get("study")
    if not text:
        return []
    from .stats import compare, tost
    hyps = _manifest_hypotheses(text, t, subjects)
    out = []
    powers = None if power_dir is None else read_power_summary(Path(power_dir))
    for h in hyps:
        block = subjects
        for k, v in (h.get("at") or {}).items():
            block = block[block[k] == v]
        col = block[h["factor"]]
        a, b = (block.loc[(col == float(lev)) if h["factor"] == "age_months" else (col == lev),
                          h["measure"]].dropna().to_numpy(dtype=float) for lev in h["levels"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)      # a group without variance
            x = compare(h["measure"], "continuous", h["factor"], "", [str(v) for v in h["levels"]],
                        [a, b])
        name = h.get("name", "hypothesis")
        if x.test == "none":
            out.append(f"{name}: not tested ({x.note}).")
            continue
        alpha = float(h.get("alpha", 0.05))
        if h["direction"] == "none":
            p_eq = tost(a, b, float(h.get("sesoi", 0.5)))
            held = "supported" if p_eq < alpha else "not supported"
            res = f"{apa(x)}; equivalence test against |d| < {h.get('sesoi', 0.5)}: {_p(p_eq).replace('= ', 'p = ').replace('< ', 'p < ')}"
        else:
            right = x.statistic > 0 if h["direction"] == "greater" else x.statistic < 0
            held = "supported" if right and x.p < alpha else "not supported"
            res = apa(x)
        line = (f"{name} ({held}). {h['measure']} for {h['levels'][0]} (M = {a.mean():.2f}, "
                f"SD = {a.std(ddof=1):.2f}, n = {len(a)}) against {h['levels'][1]} (M = "
                f"{b.mean():.2f}, SD = {b.std(ddof=1):.2f}, n = {len(b)}): {res}.")
        if powers is not None:
            row = powers[(powers.hypothesis == name)]
            if len(row):
                r = row.iloc[0]
                line += (f" By simulation ({r['method']}), 80% power needs "
                         f"{r['N for 80%']} infants per cell, 90% {r['N for 90%']}, 95% "
                         f"{r['N for 95%']}.")
        out.append(line)
    return out


POWER_COLUMNS = ("hypothesis", "method", "N for 80%", "N for 90%", "N for 95%")


def read_power_summary(folder: Path) -> pd.DataFrame:
    """`power_summary.csv` of a power run's folder (`infantsim power --out DIR`), checked."""
    from infantsim.records import read_input
    path = folder / "power_summary.csv"
    if not (path.exists() or path.is_symlink()):
        raise InfantsimError(f"no power results in {folder}: expected {path}; run `infantsim "
                             f"power STUDY.toml --out {folder}` first")
    try:
        df = pd.read_csv(io.StringIO(read_input(path, "power summary")))
    except (ValueError, pd.errors.ParserError) as e:
        raise InfantsimError(f"{path} is not a readable CSV: {str(e).splitlines()[0]}") from None
    missing = [c for c in POWER_COLUMNS if c not in df.columns]
    if missing:
        raise InfantsimError(f"{path} lacks {', '.join(missing)}; rerun `infantsim power`")
    return df


def apa_paragraphs(t: dict, subjects: pd.DataFrame) -> list[str]:
    """One APA 7 paragraph per planned comparison (and published pattern), with the
    descriptives and the test the tables give."""
    out = []
    items = [(x, x.note or "") for x in t["contrasts"]] + [
        (r["test"], f"{r['pattern'].source}: {r['verdict']}") for r in t["patterns"] if r["test"] is not None]
    for x, label in items:
        if x.test == "none" or " - " not in x.factor:
            continue
        a, b = x.factor.split(" - ", 1)
        desc = []
        factor = next((f for f in t["factors"] if f not in x.within), t["factors"][0])
        block = subjects
        for part in filter(None, x.within.split(", ")):
            k, v = part.split(" = ")
            block = block[block[k].map(fmt_level) == v]
        for lev in (a, b):
            g = block.loc[block[factor].map(fmt_level) == lev, x.measure].dropna()
            desc.append(f"{lev} (M = {g.mean():.2f}, SD = {g.std(ddof=1):.2f}, n = {len(g)})")
        where = f" ({x.within})" if x.within else ""
        # a direction only for a difference that is significant (corrected where it is)
        p = x.p_adj if math.isfinite(x.p_adj) else x.p
        if p < 0.05:
            said = (f"was {'higher' if x.statistic > 0 else 'lower'} for {desc[0]} than for "
                    f"{desc[1]}")
        else:
            said = f"did not differ significantly between {desc[0]} and {desc[1]}"
        out.append(f"{label + '. ' if label else ''}{x.measure}{where} {said}, "
                   f"{apa(replace(x, note=''))}.")
    return out


def summary(t: dict, report_path: Path | None = None) -> str:
    """A short summary for the terminal: N, the verdicts, the planned comparisons, the
    published values and each factorial interaction of a measure that has them."""
    n = sum(r[t["design"].measures[0].name].n for r in t["rows"]
            if r.get(t["design"].measures[0].name) is not None)
    lines = [f"{t['paradigm']}: {t['design'].study} ({len(t['rows'])} groups, N = {n})"]
    key = ({r["pattern"].measure for r in t["patterns"]} | {r["measure"] for r in t["published"]}
           | ({t["meta"]["meta"].measure} if t.get("meta") else set()))
    key = key or {t["design"].measures[0].name}
    for m in sorted(key):
        mine = [x for x in t["tests"] if x.measure == m and x.test != "none"]
        inter = [x for x in mine if " x " in x.factor]
        for x in (inter or mine[:4]):
            where = f" ({x.within})" if x.within and not inter else ""
            lines.append(f"  {x.measure}, {x.factor}{where}: {apa(x)}")
    for r in t["patterns"]:
        lines.append(f"  {r['verdict']}: {r['pattern'].source} "
                     f"[{apa(r['test'])}; TOST p {_p(r['p_tost'])}]")
    for x in t["contrasts"]:
        what = (x.note or x.factor).split("; ")[0]
        result = apa(replace(x, note="")) if x.test != "none" else apa(x)
        lines.append(f"  {what}, {x.factor}{' (' + x.within + ')' if x.within else ''}: {result}")
    for r in t["published"]:
        if r["scale"] != "text":
            lines.append(f"  published {r['measure']} {r['published group']}: {r['published']} "
                         f"({r['scale']}), simulated {r['simulated']} [{r['simulated group']}]")
    if t.get("accounts") is not None and t["accounts"]["rows"]:
        from .accounts import apa_sentence
        lines.append("  accounts: " + apa_sentence(t["accounts"], t["paradigm"]))
    if report_path is not None:
        lines.append(f"  full tables: {report_path}")
    return "\n".join(lines)


def _embed(folder: Path, first: int = 1) -> tuple[str, int]:
    """The folder's figures as numbered HTML figures, from `first`; (html, next number)."""
    import base64
    out = []
    pngs = sorted(Path(folder).glob("*.png"))
    for k, png in enumerate(pngs, first):
        data = base64.b64encode(png.read_bytes()).decode()
        what = png.stem.replace("_", " ")
        out.append(f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(what)}">'
                   f"<figcaption><b>Figure {k}.</b> {html.escape(Path(folder).name)}: "
                   f"{html.escape(what)} (<code>{html.escape(png.name)}</code>)</figcaption></figure>")
    return "\n".join(out), first + len(pngs)


HTML_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; }}
table {{ border-collapse: collapse; margin: 1em 0; font-size: 0.85em; }}
caption {{ text-align: left; font-weight: bold; padding: 0.3em 0; }}
th, td {{ border: 1px solid #bbb; padding: 0.2em 0.5em; }}
img {{ max-width: 100%; }}
</style>
</head>
<body>
<h1>{title}</h1>
{body}
</body>
</html>
"""


def report(folder: Path, fmt: str = "md", out: Path | None = None, equal_var: bool = False,
           correction: str = "holm", power_dir: Path | None = None) -> str:
    """The report of every paradigm under `folder`: Markdown, a LaTeX document, a
    standalone HTML page (figures embedded), APA text, or (csv) tidy tables written to
    `out` (default `folder/tables`), one CSV per table kind; returns the text to print."""
    if power_dir is not None:               # checked before any work
        if fmt != "apa":
            raise InfantsimError("--power is read only with --format apa; add --format apa")
        read_power_summary(Path(power_dir))
    items = []
    for p in find_results(Path(folder)):
        manifest, subjects, trials = load_paradigm(p)
        t = paradigm_tables(manifest, subjects, trials, equal_var, correction)
        t["accounts"] = account_table(p, manifest, subjects)
        write_figures(t, subjects, p)
        items.append((t, subjects, p))
    return render_report(items, fmt, Path(out) if out is not None else Path(folder) / "tables",
                         power_dir)


def render_report(items, fmt: str, csv_dir: Path, power_dir: Path | None = None) -> str:
    """`report` from tables already computed: [(tables, subjects, paradigm folder)]."""
    from infantsim.records import atomic_write, table_bytes
    parts, frames, figure = [], {}, 1
    for t, subjects, folder in items:
        if fmt == "csv":
            for k, v in tidy(t).items():
                frames.setdefault(k, []).append(v)
        elif fmt == "apa":
            paras = ([method_paragraph(t, subjects)] + hypothesis_paragraphs(t, subjects, power_dir)
                     + apa_paragraphs(t, subjects))
            if t.get("accounts") is not None:
                from .accounts import apa_sentence
                paras.append(apa_sentence(t["accounts"], t["paradigm"]))
            parts.append(_md_escape(f"## {t['paradigm']}: {t['design'].study}\n\n" + "\n\n".join(paras)))
        elif fmt == "html":
            figures, figure = _embed(folder, figure)      # numbered through the report
            parts.append(render(t, "html") + figures)
        else:
            parts.append(render(t, fmt))
    if fmt == "csv":
        csv_dir.mkdir(parents=True, exist_ok=True)
        written = []
        for k, v in frames.items():
            atomic_write(csv_dir / f"{k}.csv", table_bytes(pd.concat(v, ignore_index=True)))
            written.append(str(csv_dir / f"{k}.csv"))
        return "\n".join(written) + "\n"
    if fmt == "html":
        return HTML_PAGE.format(title="infantsim report", body="\n".join(parts))
    if fmt == "latex":
        return LATEX_PREAMBLE + "\n" + "\n".join(parts) + "\\end{document}\n"
    return "\n".join(parts) + ("\n" if fmt == "apa" else "")
