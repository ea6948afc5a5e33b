"""Psychology-style result tables for any paradigm folder, from its records alone.

`paradigm_tables(manifest, subjects, trials)` builds the numbers of one paradigm's report
from `subjects.csv`, `trials.csv` and `manifest.json` (which carries the declared design),
so a new paradigm gets its tables without code here. The rest of the report lives beside:
`formats` (Markdown, LaTeX, HTML), `figures`, `tidy` (long CSVs), `apa` (prose) and `report`
(the whole folder).
"""

from __future__ import annotations

import pandas as pd

from infantsim.learner import TERMS
from infantsim.protocol import Design

from .notation import fmt_num
from .patterns import pattern_verdicts, planned_contrasts
from .stats import describe, design_tests, dz_with_variance, fmt_level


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
        body.append([fmt_level(x)] + [fmt_num(means.get((x,) + g, float("nan")), 3) for g in groups])
    return head, body


def trajectory_table(subjects: pd.DataFrame) -> tuple[list, list]:
    """The developmental trajectory, by age over all conditions: the mean stage reached,
    each term's mean evidence (effective observations per free parameter), its mean use
    (the chained use the gate measures, where recorded) and the share of infants for whom it
    is usable (`usable_age_*` not missing), then the mean age at which each term first
    counted as usable in the oldest group's lives. Empty without the columns."""
    if "evidence_forward" not in subjects or subjects["evidence_forward"].isna().all():
        return [], []
    uses = [t for t in TERMS if f"use_{t}" in subjects and subjects[f"use_{t}"].notna().any()]
    head = (["age_months", "N", "stage M"] + [f"evidence {t}" for t in TERMS]
            + [f"use {t} M" for t in uses] + [f"usable {t} %" for t in TERMS])
    body = []
    for age, g in subjects.groupby("age_months", sort=True):
        body.append([fmt_level(age), str(len(g)), fmt_num(g["stage"].astype(float).mean())]
                    + [fmt_num(g[f"evidence_{t}"].mean()) for t in TERMS]
                    + [fmt_num(g[f"use_{t}"].mean()) for t in uses]
                    + [f"{100 * g[f'usable_age_{t}'].notna().mean():.0f}" for t in TERMS])
    # milestones from the oldest infants, whose lives span the others' (younger ones are
    # censored at their age); "never" if no infant of that age got there
    oldest = subjects[subjects["age_months"] == subjects["age_months"].max()]
    first = [f"first usable, mean age of the {fmt_level(oldest['age_months'].iloc[0])}-month-olds",
             "", ""] + [""] * (len(TERMS) + len(uses)) + [
        (fmt_num(oldest[f"usable_age_{t}"].mean(), 1) if oldest[f"usable_age_{t}"].notna().any() else "never")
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
    aliases = aliases_held(design, subjects)
    tested = [m for m in design.measures if m.name not in aliases]
    tests = design_tests(subjects, tested, factors, orders, equal_var, correction)
    contrasts = planned_contrasts(subjects, [c for c in design.contrasts if c.measure not in aliases],
                                  factors, orders, equal_var, correction)
    curves = [(c, *curve_table(c, subjects, trials, factors)) for c in design.curves]
    pattern_rows = pattern_verdicts(design.patterns, subjects, orders, equal_var, correction)
    meta = None
    if design.meta is not None and design.meta.measure in subjects:
        from .meta import by_age, summary
        meta = summary(design.meta, subjects, factors)
        meta["by_age"] = by_age(meta, subjects)
    return {"paradigm": manifest["paradigm"], "design": design, "factors": factors,
            "manifest": manifest, "rows": rows, "tests": tests, "contrasts": contrasts,
            "curves": [c for c in curves if c[2]], "trajectory": trajectory_table(subjects),
            "patterns": pattern_rows, "published": published_rows(design, manifest, rows, subjects),
            "meta": meta, "correction": correction, "equal_var": equal_var, "aliases": aliases}


def aliases_held(design, subjects: pd.DataFrame) -> dict[str, str]:
    """The declared aliases (`Measure.alias_of`) that hold in this run: measure -> the
    measure whose values (every subject's, missing ones alike) it repeats."""
    out = {}
    for m in design.measures:
        a = m.alias_of
        if a and m.name in subjects and a in subjects and \
                subjects[m.name].astype(float).equals(subjects[a].astype(float)):
            out[m.name] = a
    return out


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
            for r in match:
                g = subjects[(subjects["condition"] == r["condition"])
                             & (subjects["age_months"].map(fmt_level) == r["age_months"])][pub.measure]
                d, _ = dz_with_variance(g)
                out.append({**base, "scale": "d", "published": f"{pub.value:g}",
                            "simulated group": f"{r['condition']}, age {r['age_months']}",
                            "simulated": fmt_num(d), "n": int(g.notna().sum()),
                            "note": "simulated d_z (within subjects)"})
        else:
            n = sum(r[pub.measure].n for r in match)
            m = sum(r[pub.measure].mean * r[pub.measure].n for r in match) / n
            groups = "; ".join(f"{r['condition']}, age {r['age_months']}" for r in match)
            out.append({**base, "scale": "M", "published": f"{pub.value:g}", "simulated group": groups,
                        "simulated": fmt_num(m), "n": n, "note": "mean over the matching groups"})
    return out
