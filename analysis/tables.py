"""Psychology-style result tables for any paradigm folder, from its records alone.

`report(folder, fmt)` reads `subjects.csv` and `manifest.json` (which carries the
declared design), so a new paradigm gets its table without code here.
"""

from __future__ import annotations

import html
import io
import csv
import math
from pathlib import Path

import pandas as pd

from infantsim.learner import TERMS
from infantsim.protocol import Design
from infantsim.records import find_results, load_paradigm

from .stats import apa, describe, design_tests, fmt_level, pattern_check, planned_contrasts

FORMATS = ("md", "csv", "latex", "html")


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


def paradigm_tables(manifest: dict, subjects: pd.DataFrame, trials: pd.DataFrame | None = None) -> dict:
    """The numbers of one paradigm's table: descriptives, tests, published values, curves."""
    design = Design.from_dict(manifest["design"])
    factors = list(design.between)
    rows = []
    for key, block in subjects.groupby(factors, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        row = {f: fmt_level(v) for f, v in zip(factors, key)}
        row["stage"] = ",".join(str(s) for s in sorted(block["stage"].unique()))
        for m in design.measures:
            # a measure this group does not record (all missing) gets no row
            has = m.name in block and block[m.name].notna().any()
            row[m.name] = describe(block[m.name]) if has else None
        rows.append(row)
    tests = design_tests(subjects, design.measures, factors)
    tests += planned_contrasts(subjects, design.contrasts, factors)
    curves = [(c, *curve_table(c, subjects, trials, factors)) for c in design.curves]
    trajectory = trajectory_table(subjects)
    patterns = []
    for pat in design.patterns:
        verdict, t = pattern_check(subjects, pat)
        expect = {"greater": f"{pat.levels[0]} > {pat.levels[1]}", "less": f"{pat.levels[0]} < {pat.levels[1]}",
                  "none": f"no reliable {pat.levels[0]} vs {pat.levels[1]} difference"}[pat.expect]
        where = ", ".join(f"{k} = {fmt_level(v)}" for k, v in pat.at.items())
        patterns.append([f"{pat.source} ({pat.status})", pat.measure, where or "all", expect, verdict,
                         apa(t) if t is not None else ""])
    meta = None
    if design.meta is not None:
        from .meta import by_age, summary
        meta = summary(design.meta, subjects, factors)
        meta["by_age"] = by_age(meta, subjects)
    return {"paradigm": manifest["paradigm"], "design": design, "factors": factors,
            "rows": rows, "tests": tests, "curves": [c for c in curves if c[1]],
            "trajectory": trajectory,
            "patterns": patterns, "meta": meta}


def _meta_rows(t: dict) -> list[list[str]]:
    m = t.get("meta")
    if not m:
        return []
    rows = []
    for key, label in (("pooled", f"published, DerSimonian-Laird random effects over "
                        f"{m['meta'].cluster} means" if m["meta"].cluster else None),
                       ("pooled_all", "published, DerSimonian-Laird random effects over all "
                        "effect sizes (ignores their dependence)")):
        if label is None:
            continue
        pl = m[key]
        rows.append([label, str(pl["k"]), f"{pl['d']:.2f}", f"[{pl['ci_low']:.2f}, {pl['ci_high']:.2f}]"])
    for s in m["simulated"]:
        e = 1.96 * s["d_var"] ** 0.5
        rows.append([f"{s['label']} ({m['meta'].measure}, d_z)", str(s["n"]), f"{s['d']:.2f}",
                     f"[{s['d'] - e:.2f}, {s['d'] + e:.2f}]"])
    return rows


def _published(t: dict) -> list[list[str]]:
    out = []
    for pub in t["design"].published:
        status = {"A": "approximate (A)", "S": "exact, secondary source (S)",
                  "E": "exact (E)"}.get(pub.status, pub.status)
        group = ", ".join(x for x in (
            f"condition = {pub.condition}" if pub.condition else "",
            f"age = {fmt_level(pub.age_months)}" if pub.age_months is not None else "",
            f"ages {fmt_level(pub.age_range[0])}-{fmt_level(pub.age_range[1])}" if pub.age_range else "")
            if x)
        sim = ""
        def age_ok(r):
            a = float(r.get("age_months"))
            if pub.age_months is not None and a != pub.age_months:
                return False
            return pub.age_range is None or pub.age_range[0] <= a <= pub.age_range[1]
        match = [r[pub.measure] for r in t["rows"] if r.get(pub.measure) is not None and
                 (pub.condition is None or r.get("condition") == pub.condition) and age_ok(r)]
        n = sum(d.n for d in match)
        if n and isinstance(pub.value, (int, float)):      # the mean over every matching subject
            sim = _f(sum(d.mean * d.n for d in match if d.n) / n)
        value = f"{pub.value:g}" if isinstance(pub.value, (int, float)) else str(pub.value)
        out.append([pub.measure, group or "all", value, status, pub.source, sim])
    return out


def _grid(t: dict) -> tuple[list[str], list[list[str]]]:
    """Long format: one row per measure x group."""
    head = ["measure"] + t["factors"] + ["stage", "N", "M", "SD", "95% CI"]
    body = []
    for m in t["design"].measures:
        for r in t["rows"]:
            d = r[m.name]
            if d is None:
                continue
            ci = f"[{_f(d.ci_low)}, {_f(d.ci_high)}]" if d.n > 1 else ""
            body.append([m.name] + [r[f] for f in t["factors"]]
                        + [r["stage"], str(d.n), _f(d.mean), _f(d.sd), ci])
    return head, body


def _md_table(head, body) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    return "\n".join(lines)


def _latex_escape(s: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("&", r"\&"), ("%", r"\%"), ("_", r"\_"),
                 ("#", r"\#"), ("η²", r"$\eta^2$"), ("χ²", r"$\chi^2$")):
        s = s.replace(a, b)
    return s


def _latex_table(head, body, caption) -> str:
    cols = "l" * len(head)
    lines = [r"\begin{table}[ht]", r"\centering", r"\small", f"\\caption{{{_latex_escape(caption)}}}",
             f"\\begin{{tabular}}{{{cols}}}", r"\hline",
             " & ".join(_latex_escape(h) for h in head) + r" \\", r"\hline"]
    lines += [" & ".join(_latex_escape(c) for c in row) + r" \\" for row in body]
    lines += [r"\hline", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines)


def _html_table(head, body, caption) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>" for row in body)
    return f"<table>\n<caption>{html.escape(caption)}</caption>\n<thead><tr>{h}</tr></thead>\n<tbody>{b}</tbody>\n</table>"


def _test_rows(t: dict) -> list[list[str]]:
    return [[x.measure, x.factor, x.within or "all", apa(x)] for x in t["tests"]]


def render(t: dict, fmt: str = "md") -> str:
    head, body = _grid(t)
    title = f"{t['paradigm']}: {t['design'].study}"
    tests = _test_rows(t)
    pubs = _published(t)
    thead = ["measure", "factor", "within", "test"]
    phead = ["measure", "group", "published", "status", "source", "simulated M"]
    curves = t.get("curves", [])
    pats = t.get("patterns", [])
    pathead = ["published pattern", "measure", "at", "expected", "result", "test"]
    metas = _meta_rows(t)
    metahead = ["effect sizes", "k or n", "d", "95% CI"]
    from .meta import by_age_rows
    agehead, ages = by_age_rows((t.get("meta") or {}).get("by_age", []))
    agetitle = ("Meta-analysis by age: each account beside the infants of that age "
                "(forest_by_age.png)")
    def ctitle(c):
        return f"Learning curve: mean {c.y} by {c.x} (columns: {' x '.join(t['factors'])})"
    trh, trb = t.get("trajectory", ([], []))
    trtitle = ("Developmental trajectory: stage reached, evidence per term (effective "
               "observations per free parameter) and % of infants for whom each term is usable "
               "(development.png in the results folder)")
    if fmt == "md":
        parts = [f"## {title}", "", _md_table(head, body)]
        if tests:
            parts += ["", "Tests", "", _md_table(thead, tests)]
        if pubs:
            parts += ["", "Published", "", _md_table(phead, pubs)]
        if pats:
            parts += ["", "Published patterns", "", _md_table(pathead, pats)]
        if metas:
            parts += ["", "Meta-analysis (forest plot: forest_plot.png in the results folder)", "",
                      _md_table(metahead, metas)]
        if ages:
            parts += ["", agetitle, "", _md_table(agehead, ages)]
        for c, ch, cb in curves:
            parts += ["", ctitle(c), "", _md_table(ch, cb)]
        if trh:
            parts += ["", trtitle, "", _md_table(trh, trb)]
        return "\n".join(parts) + "\n"
    if fmt == "latex":
        parts = [_latex_table(head, body, title)]
        if tests:
            parts.append(_latex_table(thead, tests, f"{t['paradigm']}: tests"))
        if pubs:
            parts.append(_latex_table(phead, pubs, f"{t['paradigm']}: published values"))
        if pats:
            parts.append(_latex_table(pathead, pats, f"{t['paradigm']}: published patterns"))
        if metas:
            parts.append(_latex_table(metahead, metas, f"{t['paradigm']}: meta-analysis"))
        if ages:
            parts.append(_latex_table(agehead, ages, f"{t['paradigm']}: meta-analysis by age"))
        parts += [_latex_table(ch, cb, ctitle(c)) for c, ch, cb in curves]
        if trh:
            parts.append(_latex_table(trh, trb, trtitle))
        return "\n\n".join(parts) + "\n"
    if fmt == "html":
        parts = [f"<h2>{html.escape(title)}</h2>", _html_table(head, body, title)]
        if tests:
            parts.append(_html_table(thead, tests, "tests"))
        if pubs:
            parts.append(_html_table(phead, pubs, "published values"))
        if pats:
            parts.append(_html_table(pathead, pats, "published patterns"))
        if metas:
            parts.append(_html_table(metahead, metas, "meta-analysis"))
        if ages:
            parts.append(_html_table(agehead, ages, "meta-analysis by age"))
        parts += [_html_table(ch, cb, ctitle(c)) for c, ch, cb in curves]
        if trh:
            parts.append(_html_table(trh, trb, trtitle))
        return "\n".join(parts) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["paradigm", "section"] + head)
        for row in body:
            w.writerow([t["paradigm"], "descriptives"] + row)
        for row in tests:
            w.writerow([t["paradigm"], "test"] + row)
        for row in pubs:
            w.writerow([t["paradigm"], "published"] + row)
        for row in pats:
            w.writerow([t["paradigm"], "pattern"] + row)
        for row in metas:
            w.writerow([t["paradigm"], "meta"] + row)
        if ages:
            w.writerow([t["paradigm"], "meta by age"] + agehead)
            for row in ages:
                w.writerow([t["paradigm"], "meta by age"] + row)
        if trh:
            w.writerow([t["paradigm"], "trajectory"] + trh)
            for row in trb:
                w.writerow([t["paradigm"], "trajectory"] + row)
        for c, ch, cb in curves:
            w.writerow([t["paradigm"], f"curve {c.y}"] + ch)
            for row in cb:
                w.writerow([t["paradigm"], f"curve {c.y}"] + row)
        return buf.getvalue()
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
            for m in t["design"].plot_by_age:
                plot_by_age(subjects, m, Path(folder) / f"{m}_by_age.png")
    except OSError:
        pass


def plot_by_age(subjects: pd.DataFrame, measure: str, path: Path) -> None:
    """Mean and 95% CI of a measure against age, one line per condition."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for cond, g in subjects.groupby("condition", sort=True):
        ages = sorted(g["age_months"].unique())
        d = [describe(g.loc[g["age_months"] == a, measure]) for a in ages]
        ax.errorbar(ages, [x.mean for x in d], yerr=[[x.mean - x.ci_low if x.n > 1 else 0 for x in d],
                                                     [x.ci_high - x.mean if x.n > 1 else 0 for x in d]],
                    fmt="o-", capsize=3, label=str(cond))
    ax.set_xlabel("age (months)"); ax.set_ylabel(measure); ax.legend(fontsize=7)
    save_figure(fig, path)


def plot_development(subjects: pd.DataFrame, path: Path) -> None:
    """Left: each term's evidence against age (log scale), with the usable criterion when
    the manifest's value is 1. Right: the mean stage reached, with the range over infants."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    ages = sorted(subjects["age_months"].unique())
    g = subjects.groupby("age_months")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for t, mark in zip(TERMS, "osD^"):
        m = g[f"evidence_{t}"].mean().reindex(ages)
        a1.plot(ages, m.clip(lower=1e-3), marker=mark, label=f"P term: {t}")
    a1.axhline(1.0, color="grey", ls="--", lw=1, label="usable (default criterion)")
    a1.set_yscale("log"); a1.set_xlabel("age (months)")
    a1.set_ylabel("evidence (effective observations per free parameter)"); a1.legend(fontsize=7)
    st = g["stage"].agg(["mean", "min", "max"]).reindex(ages).astype(float)
    a2.fill_between(ages, st["min"], st["max"], alpha=0.2, label="range over infants")
    a2.plot(ages, st["mean"], "o-", label="mean stage reached")
    a2.set_ylim(-0.2, 4.2); a2.set_xlabel("age (months)"); a2.set_ylabel("stage reached (0-4)")
    a2.legend(fontsize=7)
    save_figure(fig, path)


def report(folder: Path, fmt: str = "md") -> str:
    """The tables of every paradigm under `folder`, in one document."""
    out = []
    for p in find_results(Path(folder)):
        manifest, subjects, trials = load_paradigm(p)
        t = paradigm_tables(manifest, subjects, trials)
        write_figures(t, subjects, p)
        out.append(render(t, fmt))
    return "\n".join(out)
