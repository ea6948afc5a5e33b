"""Simulated infants beside a researcher's own (`infantsim compare RESULTS --data FILE`).

The infants' file is a tidy CSV: one row per infant, or one row per trial (a `trial`
column), with `subject`, `condition`, the age (`age_months`, fractional, or `age_days`), and
measure columns named as the paradigm names them (or mapped with `--map COLUMN=NAME` or
`--map-file`). What becomes of every row, and how trials are aggregated and ages binned,
is `infantsim.analysis.intake`'s, and the ledger says it. Both data sets get the same descriptives and
the same tests (`infantsim.analysis.tables.paradigm_tables`), side by side, with the agreement: for
each effect whether direction and significance agree, the RMSE and correlation of the
cell means, and whether each observed mean lies inside the simulated 95% interval.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.errors import InfantsimError



def parse_map(items) -> dict[str, str]:
    out = {}
    for item in items or []:
        src, sep, dst = item.partition("=")
        if not sep or not src or not dst:
            raise InfantsimError(f"--map {item!r}: expected INFANT_COLUMN=MEASURE")
        if src in out:
            raise InfantsimError(f"--map {src}=...: given twice; map each column once")
        if dst in out.values():
            raise InfantsimError(f"--map ...={dst}: two columns are mapped to {dst!r}; map one")
        out[src] = dst
    return out


def read_infants(path: Path, manifest: dict, mapping: dict[str, str], run_ages=None,
                 age_bins=None, no_response=(), bins=None):
    """The infants' data, every row's fate decided and counted (`analysis.intake`), and
    each infant's measures checked against their range; one line on any fault. Returns
    the `Intake` (its `infants` table has one row per kept infant)."""
    from infantsim.protocol import Design
    ages = run_ages if run_ages is not None else manifest.get("ages") or []
    if not ages:
        raise InfantsimError("the run records no ages; rerun it with --age")
    from . import intake
    got = intake.read(Path(path), manifest, mapping, ages, age_bins=age_bins,
                      no_response=tuple(no_response), bins=bins)
    design = Design.from_dict(manifest["design"])
    df, trial_level = got.infants, "trials" in got.infants.columns
    lines = got.rows.line[got.rows.fate == "kept"].tolist()
    params = next(iter((manifest.get("params") or {}).values()), {})
    for m in design.measures:
        if m.name not in df.columns:
            continue
        lo, hi = m.bounds(params)
        out = df.index[((df[m.name] < lo) if lo is not None else False)
                       | ((df[m.name] > hi) if hi is not None else False)]
        if len(out):
            r = int(out[0])
            where = (f"subject {df.subject.iloc[r]!r} (its trials)" if trial_level
                     else f"line {lines[r]}")
            raise InfantsimError(f"{path}, {where}: {m.name} = {df[m.name].iloc[r]:g} is outside "
                                 f"its range ({lo if lo is not None else ''} to "
                                 f"{hi if hi is not None else ''})")
    if got.infants.empty:
        raise InfantsimError(f"{path}: no row is left to compare ({ledger_line(got)}); see the "
                             "reasons, fix the file or run the simulation at its conditions and ages")
    return got


def ledger_line(got) -> str:
    """The excluded rows in a few words: '3 rows: unknown condition 'x' (2), duplicate (1)'."""
    bad = got.rows[got.rows.fate == "excluded"]
    if bad.empty:
        return "none excluded"
    kinds = bad.reason.str.replace(r" of line \d+", "", regex=True).value_counts()
    return f"{len(bad)} of {len(got.rows)} rows excluded: " + ", ".join(
        f"{k} ({v})" for k, v in kinds.items())


def compare(sim_tables: dict, obs_tables: dict) -> dict:
    """Side by side: cell descriptives, each effect's agreement, RMSE and correlation of
    the cell means, and the simulated intervals' coverage of the observed means."""
    cells = []
    for ro in obs_tables["rows"]:
        rs = next((r for r in sim_tables["rows"] if r["condition"] == ro["condition"]
                   and r["age_months"] == ro["age_months"]), None)
        if rs is None:
            continue
        for m in obs_tables["design"].measures:
            o, s = ro.get(m.name), rs.get(m.name)
            if o is None or s is None:
                continue
            cells.append({"measure": m.name, "condition": ro["condition"], "age_months": ro["age_months"],
                          "sim_n": s.n, "sim_mean": s.mean, "sim_ci_low": s.ci_low, "sim_ci_high": s.ci_high,
                          "obs_n": o.n, "obs_mean": o.mean, "obs_ci_low": o.ci_low, "obs_ci_high": o.ci_high,
                          "covered": bool(s.ci_low <= o.mean <= s.ci_high) if s.n > 1 else None})
    cells = pd.DataFrame(cells)
    effects = []
    sim_tests = {(x.measure, x.factor, x.within): x for x in sim_tables["tests"] + sim_tables["contrasts"]}
    for x in obs_tables["tests"] + obs_tables["contrasts"]:
        s = sim_tests.get((x.measure, x.factor, x.within))
        if s is None or s.test == "none" or x.test == "none":
            continue
        two = " - " in x.factor
        effects.append({"measure": x.measure, "effect": x.factor, "within": x.within,
                        "sim_statistic": s.statistic, "sim_p": s.p, "obs_statistic": x.statistic,
                        "obs_p": x.p,
                        "direction_agrees": bool(np.sign(s.statistic) == np.sign(x.statistic)) if two else None,
                        "significance_agrees": bool((s.p < 0.05) == (x.p < 0.05))})
    fit = []
    for m, g in cells.groupby("measure", sort=False) if len(cells) else []:
        err = g.sim_mean - g.obs_mean
        r = float(np.corrcoef(g.sim_mean, g.obs_mean)[0, 1]) if len(g) > 2 and g.sim_mean.std() > 0 \
            and g.obs_mean.std() > 0 else math.nan
        fit.append({"measure": m, "cells": len(g), "rmse": float(np.sqrt((err ** 2).mean())),
                    "correlation": r, "coverage": float(g.covered.dropna().mean())
                    if g.covered.notna().any() else math.nan})
    return {"cells": cells, "effects": pd.DataFrame(effects), "fit": pd.DataFrame(fit)}


MARKERS = "osD^v<>"


def plot(cells: pd.DataFrame, path: Path, title: str) -> None:
    """Simulated against observed cell means with both CIs; each cell its own colour and
    marker, named in the legend (labels on the points would overlap)."""
    from infantsim.analysis import style
    ms = list(dict.fromkeys(cells.measure))
    fig, axes = style.figure(1, len(ms), figsize=(5.6 * len(ms), 4), squeeze=False)
    for ax, m in zip(axes[0], ms):
        g = cells[cells.measure == m]
        for i, r in enumerate(g.itertuples()):
            ax.errorbar([r.obs_mean], [r.sim_mean],
                        xerr=[[r.obs_mean - r.obs_ci_low], [r.obs_ci_high - r.obs_mean]],
                        yerr=[[r.sim_mean - r.sim_ci_low], [r.sim_ci_high - r.sim_mean]],
                        fmt=MARKERS[(i // len(style.COLOURS)) % len(MARKERS)], ms=5, capsize=2,
                        color=style.COLOURS[i % len(style.COLOURS)],
                        label=f"{style.words(r.condition)}, {r.age_months} months")
        lo = float(np.nanmin([g.obs_ci_low.min(), g.sim_ci_low.min()]))
        hi = float(np.nanmax([g.obs_ci_high.max(), g.sim_ci_high.max()]))
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=0.8, ls="--", label="equal")
        ax.set_xlabel(f"observed {style.words(m)} (95% CI)")
        ax.set_ylabel(f"simulated {style.words(m)} (95% CI)")
        ax.legend(frameon=False, fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title)
    style.save(fig, path)


def tables_text(result: dict) -> str:
    buf = io.StringIO()
    for name in ("cells", "effects", "fit"):
        df = result[name]
        buf.write(f"\n{name}\n")
        buf.write(df.to_string(index=False, float_format=lambda x: f"{x:.3f}") if len(df) else "(none)")
        buf.write("\n")
    return buf.getvalue()
