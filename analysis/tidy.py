"""The report as tidy long tables (`infantsim report --format csv`): one CSV per kind,
every column one kind of value."""

from __future__ import annotations

import math

import pandas as pd

from .account_tables import tidy_rows
from .stats import fmt_level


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
