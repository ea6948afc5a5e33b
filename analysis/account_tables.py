"""The accounts comparison (`infantsim.analysis.accounts`) as tables, tidy rows and an APA
sentence."""

from __future__ import annotations

import math
from collections.abc import Mapping

import pandas as pd

from .accounts import ACCOUNTS


HEAD = ["account", "settings", "N", "cells used", "RMSE [95% CI]", "ΔRMSE vs default [95% CI]",
        "log-likelihood [95% CI]", "ΔAIC", "log10 BF vs default", "note"]


def _num(x, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return ""
    if isinstance(x, float) and math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}f}"


def _with_ci(x, ci, digits: int = 2) -> str:
    if x is None or math.isnan(x):
        return ""
    return f"{_num(x, digits)} [{_num(ci[0], digits)}, {_num(ci[1], digits)}]"


def table_rows(res: Mapping) -> tuple[list, list]:
    """(head, body) of the accounts table (empty when there are no rows)."""
    if not res or not res["rows"]:
        return [], []
    settings = {a.name: ", ".join(f"{k} = {v}" for k, v in a.settings.items()) for a in ACCOUNTS}
    cells = "; ".join(c["cell"] for c in res["cells"])
    body = []
    for r in res["rows"]:
        default = r["account"] == res["default"]
        lik = res["likelihood"]
        body.append([r["account"] + (" (default)" if default else ""),
                     settings.get(r["account"], ""), str(r["n"]), f"{r['cells']}: {cells}",
                     _with_ci(r["rmse"], r["rmse_ci"]),
                     "reference" if default else _with_ci(r["d_rmse"], r["d_rmse_ci"]),
                     _with_ci(r.get("loglik"), r.get("loglik_ci", (math.nan, math.nan))) if lik else "",
                     ("0" if default else _num(r.get("d_aic"))) if lik else "",
                     ("0" if default else _num(r.get("log10_bf"))) if lik else "",
                     (r.get("undefined") or "") if lik else "RMSE only (no N published)"])
    return HEAD, body


def cell_rows(res: Mapping) -> tuple[list, list]:
    """(head, body): each published cell with each account's simulated mean, and the
    published values not compared, with why."""
    if not res or (not res["cells"] and not res["unused"]):
        return [], []
    names = [r["account"] for r in res["rows"]]
    head = ["published cell", "value", "N", "status", "source", "simulated groups"] + names
    body = [[c["cell"], f"{c['published']:g}", str(c["n"] or ""), c["status"], c["source"],
             c["groups"]] + [_num(c.get(n)) for n in names] for c in res["cells"]]
    body += [[u, "", "", "", "", f"not compared: {why}"] + [""] * len(names)
             for u, why in res["unused"]]
    return head, body


def title(res: Mapping) -> str:
    lik = ("; log-likelihood of the published cell means (normal, SD²/N + s²/n; no fitted "
           "parameter, so ΔAIC = -2 ΔlogL and BF = exp(ΔlogL))" if res.get("likelihood") else "")
    return ("Accounts against the infant data: RMSE of the simulated cell means, 95% "
            "bootstrap CI over the simulated infants (paired: the same infants under every "
            f"account){lik}")


def notes(res: Mapping) -> list[str]:
    out = [res["note"]] if res.get("note") else []
    if res.get("rows"):         # with nothing compared, the note says it all
        out += [f"{n}: not compared ({w})" for n, w in res.get("skipped", [])]
    return out


def apa_sentence(res: Mapping, paradigm: str) -> str:
    """One APA-style sentence for the accounts table."""
    if not res or not res["rows"]:
        why = (res or {}).get("note") or "no published group mean"
        return f"Accounts ({paradigm}): not compared against infant data ({why})."
    rows = sorted(res["rows"], key=lambda r: r["rmse"])
    k = len(res["cells"])
    parts = [f"{r['account']}, RMSE = {r['rmse']:.2f}, 95% CI [{_num(r['rmse_ci'][0])}, "
             f"{_num(r['rmse_ci'][1])}]" for r in rows]
    text = (f"Against the {k} published cell mean{'s' if k != 1 else ''} of {paradigm}, "
            f"the accounts ranked {'; '.join(parts)}")
    if res["likelihood"]:
        others = [r for r in res["rows"] if r["account"] != res["default"]
                  and not math.isnan(r.get("d_aic", math.nan))]
        if others:
            text += "; against " + res["default"] + ", " + "; ".join(
                f"{r['account']} ΔAIC = {_num(r['d_aic'])} (log10 BF = {_num(r['log10_bf'])})"
                for r in others)
    else:
        text += " (RMSE only: the source gives no N, so no likelihood)"
    return text + "."


def tidy_rows(res: Mapping, paradigm: str) -> pd.DataFrame:
    rows = []
    for r in (res or {}).get("rows", []):
        rows.append({"paradigm": paradigm, "account": r["account"], "default": r["account"] == res["default"],
                     "n": r["n"], "cells": r["cells"], "rmse": r["rmse"], "rmse_ci_low": r["rmse_ci"][0],
                     "rmse_ci_high": r["rmse_ci"][1], "d_rmse": r["d_rmse"],
                     "d_rmse_ci_low": r["d_rmse_ci"][0], "d_rmse_ci_high": r["d_rmse_ci"][1],
                     "loglik": r.get("loglik", math.nan),
                     "loglik_ci_low": r.get("loglik_ci", (math.nan, math.nan))[0],
                     "loglik_ci_high": r.get("loglik_ci", (math.nan, math.nan))[1],
                     "d_aic": r.get("d_aic", math.nan), "log10_bf": r.get("log10_bf", math.nan)})
    return pd.DataFrame(rows)
