"""Simulated infants beside a researcher's own (`infantsim compare RESULTS --data FILE`).

The infants' file is a tidy CSV: one row per infant with `subject`, `condition`, the age
(`age_months`, or `age_days`), and measure columns named as the paradigm names them (or
mapped with `--map infant_column=measure`). Both data sets get the same descriptives and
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

from infantsim.development import DAYS_PER_MONTH
from infantsim.errors import InfantsimError


MAX_DATA_BYTES = 16 * 2**20     # an infants' CSV: 16 MiB
MAX_DATA_ROWS = 10_000          # and 10,000 infants (a cell's bootstrap holds 2,000 x n draws)
MISSING = ("", "NA")            # the cells that mean "no value"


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


def read_csv_strictly(path: Path, what: str = "data file") -> pd.DataFrame:
    """A user's CSV, read strictly: a regular UTF-8 file of at most MAX_DATA_BYTES and
    MAX_DATA_ROWS rows, every row as long as the header (a ragged row is refused naming
    its line), no column named twice. Lines starting with # are comments; the cells of
    MISSING are missing values, every other cell stays text (numbers are checked by
    column, so that `nan` or `inf` is refused rather than taken)."""
    import csv
    from infantsim.records import read_input
    path = Path(path)
    text = read_input(path, what, MAX_DATA_BYTES)
    header, rows, lines = None, [], []
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        for row in reader:
            line = reader.line_num
            if not row or row[0].lstrip().startswith("#"):
                continue                        # a blank or a comment line
            if header is None:
                header = [c.strip() for c in row]
                continue
            if len(row) != len(header):
                raise InfantsimError(f"{path}, line {line}: {len(row)} cells, but the header has "
                                     f"{len(header)}; give every row one cell per column")
            rows.append(row)
            lines.append(line)
            if len(rows) > MAX_DATA_ROWS:
                raise InfantsimError(f"{path} has more than {MAX_DATA_ROWS:,} rows; give one row "
                                     "per infant (at most that many)")
    except csv.Error as e:
        raise InfantsimError(f"{path} is not a readable CSV (line {reader.line_num}: {e})") from None
    if header is None:
        raise InfantsimError(f"{path} has no header and no rows; give one row per infant")
    seen = set()
    for c in header:
        if c in seen:
            raise InfantsimError(f"{path}: the column {c!r} appears twice in the header; name "
                                 "each column once")
        seen.add(c)
    df = pd.DataFrame(rows, columns=header, dtype=object)
    df = df.where(~df.isin(MISSING), None)
    df.index = pd.RangeIndex(len(df))
    df.attrs["lines"] = lines
    return df


def read_infants(path: Path, manifest: dict, mapping: dict[str, str]) -> pd.DataFrame:
    """The infants' data, checked against the run's design; one line on any fault."""
    from infantsim.protocol import Design
    path = Path(path)
    if not (path.exists() or path.is_symlink()):
        raise InfantsimError(f"no data file {path}; give a CSV with one row per infant")
    df = read_csv_strictly(path)
    if df.empty:
        raise InfantsimError(f"{path} has no rows; give one row per infant")
    for src, dst in mapping.items():
        if src not in df.columns:
            raise InfantsimError(f"--map {src}=...: {path} has no column {src!r}")
        if dst in df.columns and dst not in mapping:
            raise InfantsimError(f"--map {src}={dst}: {path} already has a column {dst!r}; "
                                 f"rename or drop one of the two")
    df = df.rename(columns=mapping)
    design = Design.from_dict(manifest["design"])
    measures = [m.name for m in design.measures]
    for col in ("subject", "condition"):
        if col not in df.columns:
            raise InfantsimError(f"{path} has no {col!r} column; columns needed: subject, "
                                 "condition, age_months (or age_days) and measures")
    if "age_months" not in df.columns:
        if "age_days" not in df.columns:
            raise InfantsimError(f"{path} has no age column; add age_months or age_days")
        df["age_months"] = pd.to_numeric(df["age_days"], errors="coerce") / DAYS_PER_MONTH
    present = [m for m in measures if m in df.columns]
    if not present:
        raise InfantsimError(f"{path} has none of the measures of {manifest['paradigm']} "
                             f"({', '.join(measures)}); name or --map a column to one")
    lines = df.attrs["lines"]
    if df["subject"].duplicated().any():
        row = int(df.index[df["subject"].duplicated()][0])
        raise InfantsimError(f"{path}, line {lines[row]}: subject {df['subject'].iloc[row]!r} "
                             "appears twice; one row per infant")
    known = set(manifest.get("conditions") or [])
    bad = df.index[~df["condition"].astype(str).isin(known)]
    if len(bad):
        r = int(bad[0])
        raise InfantsimError(f"{path}, line {lines[r]}: unknown condition {df['condition'].iloc[r]!r}; "
                             f"the run has {', '.join(sorted(known))}")
    _check_values(df, path, manifest, design, present)
    df["stage"] = np.nan
    return df[["subject", "condition", "age_months", "stage"] + present]


def _check_values(df: pd.DataFrame, path: Path, manifest: dict, design, present: list) -> None:
    """Numbers where numbers belong, ages in the paradigm's range, measures in theirs;
    converts the columns to numbers in place."""
    lines = df.attrs.get("lines") or [i + 2 for i in range(len(df))]
    for col in ["age_months"] + present:
        num = pd.to_numeric(df[col], errors="coerce")     # int64 or float64, as read_csv
        bad = df.index[(num.isna() & df[col].notna()) | np.isinf(num.astype(float))]
        if len(bad):
            r = int(bad[0])
            raise InfantsimError(f"{path}, line {lines[r]}: {col} = {df[col].iloc[r]!r} is not a "
                                 "finite number; leave the cell empty (or NA) for a missing value")
        df[col] = num
    lo, hi = manifest.get("age_range") or (-6.0, 36.0)
    bad = df.index[(df["age_months"] < lo) | (df["age_months"] > hi) | df["age_months"].isna()]
    if len(bad):
        r = int(bad[0])
        raise InfantsimError(f"{path}, line {lines[r]}: age {df['age_months'].iloc[r]:g} months is "
                             f"outside {lo:g} to {hi:g} months")
    bounds = {m.name: m for m in design.measures}
    for col in present:
        lo_m, hi_m = bounds[col].bounds(next(iter((manifest.get("params") or {}).values()), {}))
        out = df.index[((df[col] < lo_m) if lo_m is not None else False)
                       | ((df[col] > hi_m) if hi_m is not None else False)]
        if len(out):
            r = int(out[0])
            raise InfantsimError(f"{path}, line {lines[r]}: {col} = {df[col].iloc[r]:g} is outside "
                                 f"its range ({lo_m if lo_m is not None else ''} to "
                                 f"{hi_m if hi_m is not None else ''})")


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


def plot(cells: pd.DataFrame, path: Path, title: str) -> None:
    from infantsim.analysis import style
    ms = list(dict.fromkeys(cells.measure))
    fig, axes = style.figure(1, len(ms), figsize=(4.2 * len(ms), 4), squeeze=False)
    for ax, m in zip(axes[0], ms):
        g = cells[cells.measure == m]
        ax.errorbar(g.obs_mean, g.sim_mean,
                    xerr=[g.obs_mean - g.obs_ci_low, g.obs_ci_high - g.obs_mean],
                    yerr=[g.sim_mean - g.sim_ci_low, g.sim_ci_high - g.sim_mean],
                    fmt="o", ms=4, capsize=2, color=style.COLOURS[0])
        for r in g.itertuples():
            ax.annotate(f"{r.condition}, {r.age_months}", (r.obs_mean, r.sim_mean), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
        lo = float(np.nanmin([g.obs_ci_low.min(), g.sim_ci_low.min()]))
        hi = float(np.nanmax([g.obs_ci_high.max(), g.sim_ci_high.max()]))
        ax.plot([lo, hi], [lo, hi], color="0.6", lw=0.8, ls="--", label="equal")
        ax.set_xlabel(f"observed {style.words(m)} (95% CI)")
        ax.set_ylabel(f"simulated {style.words(m)} (95% CI)")
        ax.legend(frameon=False)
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
