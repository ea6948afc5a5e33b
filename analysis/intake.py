"""Infants' data in, every row accounted for (`compare --data`, `fit --data`; issue 27).

A file holds one row per infant, or one row per trial (it has a `trial` column):
`subject`, `condition`, the age (`age_months`, fractional, or `age_days`), and measure
columns named as the paradigm names them (or renamed with `--map COLUMN=NAME` or a
mapping file). A `lab` column is a grouping factor (labs or sites; `agreement.labs`);
other columns (a coder) are ignored.

What happens to each row is decided here, and written down:
* a row whose condition the run does not have, whose age is missing, outside the
  model's age range or in no age bin of the run, or that repeats an infant (one row per
  infant) or an infant's trial (one row per trial), is **excluded**, with its reason;
* every other row is **kept**. In a trial row an empty cell, `NA` or a declared
  `--no-response` value in a measure column is a trial with no response: it counts as
  `NO_RESPONSE` of the measure's kind (below), or, for a latency or other continuous
  value, leaves that mean. In an infant's row such a cell is a missing value, left out of
  that measure. Either way it is counted in the ledger.
* Trial rows are aggregated per infant: a proportion or binary measure is the mean over
  the infant's trials, a count or score their sum, a latency or continuous value the
  mean over the trials that have one.
* Age bins: each infant is set at the run's age nearest to its own, if it is within
  `AGE_TOLERANCE` (1 month) and within half the gap to the neighbouring run age; an infant
  further from every run age is excluded ("in no age bin"). `--age-bins E0,E1,...` gives
  the edges instead, and each bin must hold exactly one of the run's ages. The infant's
  own age is kept (`age_observed`).

`Intake.ledger` has, per age bin: rows read, infants, trials, kept rows and infants, trials
with no response, and the rows excluded for each reason. Its rows add up: kept plus
excluded is every row read. `Intake.rows` says what became of each row, by its line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.development import DAYS_PER_MONTH
from infantsim.errors import InfantsimError

from .reading import read_csv_strictly

# What a trial with no response counts as, by the measure's kind. Provenance: ours, set
# before any result; a proportion of correct first looks counts a trial with no look as
# not correct, and a look score counts it 0, as Brooks & Meltzoff (2005) scored no-look
# trials; a count of acts counts an infant who did nothing as 0 acts (Meltzoff 1995)
NO_RESPONSE = {"binary": 0.0, "proportion": 0.0, "count": 0.0, "score": 0.0,
               "latency": None, "continuous": None, "contrast": None}
MEAN_KINDS = ("binary", "proportion", "latency", "continuous", "contrast")
REASONS = ("unknown condition", "no age", "outside the model's ages", "in no age bin",
           "duplicate")
# An infant is set at a run age within this many months of its own (or within half the
# gap to the next run age, if that is less). Provenance: ours, set before any result: an
# infant study's "12-month-olds" are usually within a few weeks of 12 months
AGE_TOLERANCE = 1.0
MAX_INFANTS = 10_000            # after aggregation (a cell's bootstrap holds 2,000 x n draws)


@dataclass
class Intake:
    infants: pd.DataFrame       # one row per kept infant: subject, condition, age_months, ...
    rows: pd.DataFrame          # one row per row read: line, subject, condition, age, fate
    ledger: pd.DataFrame        # per age bin, and all
    notes: list[str] = field(default_factory=list)

    def text(self) -> str:
        led = self.ledger.to_string(index=False)
        return "ledger (every row read, per age bin)\n" + led + "\n" + "\n".join(self.notes) + "\n"


def parse_map_file(path: Path) -> list[str]:
    """A mapping file: one `COLUMN=NAME` per line; blank lines and # comments allowed."""
    from infantsim.records import read_input
    out = []
    for i, line in enumerate(read_input(Path(path), "mapping file", 2**20).splitlines(), 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        src, sep, dst = (x.strip() for x in text.partition("="))
        if not sep or not src or not dst:
            raise InfantsimError(f"{path}, line {i}, column 1: expected COLUMN=NAME, got {line.strip()!r}")
        out.append(f"{src}={dst}")
    return out


def parse_bins(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        edges = [float(x) for x in text.split(",")]
    except ValueError:
        edges = []
    if len(edges) < 2 or not all(math.isfinite(e) for e in edges) or \
            any(b <= a for a, b in zip(edges, edges[1:])):
        raise InfantsimError(f"--age-bins {text!r}: give two or more increasing edges in months, "
                             "e.g. --age-bins 7.5,8.5,9.5")
    return edges


def bins_for(run_ages, edges: list[float] | None) -> list[tuple[float, float, float]]:
    """(low, high, the run age it stands for) per bin: [low, high)."""
    ages = sorted(float(a) for a in run_ages)
    if edges is None:
        gaps = np.diff(ages) / 2 if len(ages) > 1 else np.array([AGE_TOLERANCE])
        below = np.minimum(np.r_[AGE_TOLERANCE, gaps], AGE_TOLERANCE)
        above = np.minimum(np.r_[gaps, AGE_TOLERANCE], AGE_TOLERANCE)
        return [(a - lo, a + hi, a) for a, lo, hi in zip(ages, below, above)]
    out = []
    for lo, hi in zip(edges, edges[1:]):
        inside = [a for a in ages if lo <= a < hi]
        if len(inside) != 1:
            raise InfantsimError(f"--age-bins: the bin {lo:g} to {hi:g} months holds "
                                 f"{len(inside)} of the run's ages ({', '.join(f'{a:g}' for a in ages)}); "
                                 "give edges so that each bin holds exactly one")
        out.append((lo, hi, inside[0]))
    return out


def sample_bins(ages, edges: list[float] | None) -> list[tuple[float, float, float]]:
    """Bins for a run of twins (`run --sample`), whose ages are the infants' own: the
    `--age-bins` edges, each bin labelled by its midpoint, or by default whole months,
    [k - 0.5, k + 0.5) labelled k, over the ages there are."""
    if edges is None:
        lo, hi = math.floor(min(ages) + 0.5), math.floor(max(ages) + 0.5)
        return [(k - 0.5, k + 0.5, float(k)) for k in range(int(lo), int(hi) + 1)]
    return [(a, b, (a + b) / 2) for a, b in zip(edges, edges[1:])]


def assign(ages, bins) -> np.ndarray:
    """Each age's bin label (NaN in none)."""
    out = np.full(len(ages), np.nan)
    for lo, hi, label in bins:
        a = np.asarray(ages, float)
        out[(a >= lo) & (a < hi)] = label
    return out


def _numbers(df: pd.DataFrame, col: str, path: Path, lines, missing: set) -> pd.Series:
    """A column as numbers: missing cells are NaN, anything else must be a finite number."""
    raw = df[col]
    empty = raw.isna() | raw.astype(str).str.strip().isin(missing)
    num = pd.to_numeric(raw.where(~empty, None), errors="coerce").astype(float)
    bad = df.index[(num.isna() & ~empty) | np.isinf(num)]
    if len(bad):
        r = int(bad[0])
        column = list(df.columns).index(col) + 1
        raise InfantsimError(f"{path}, line {lines[r]}, column {column}: {col} = {raw.iloc[r]!r} is "
                             "not a finite number; leave the cell empty (or NA) for a missing value")
    return num.where(~empty, np.nan)


def _open(path: Path, what: str, mapping: dict[str, str]) -> tuple[pd.DataFrame, list[int]]:
    """A user's file read strictly, its columns renamed, subject and condition present."""
    path = Path(path)
    if not (path.exists() or path.is_symlink()):
        raise InfantsimError(f"no {what} {path}; give a CSV with one row per infant or per trial")
    df = read_csv_strictly(path, what)
    if df.empty:
        raise InfantsimError(f"{path} has no rows; give one row per infant or per trial")
    for src, dst in mapping.items():
        if src not in df.columns:
            raise InfantsimError(f"--map {src}=...: {path} has no column {src!r}")
        if dst in df.columns and dst not in mapping:
            raise InfantsimError(f"--map {src}={dst}: {path} already has a column {dst!r}; "
                                 f"rename or drop one of the two")
    lines = df.attrs["lines"]
    df = df.rename(columns=mapping)
    for col in ("subject", "condition"):
        if col not in df.columns:
            raise InfantsimError(f"{path} has no {col!r} column; columns needed: subject, "
                                 "condition, age_months (or age_days) and measures")
    return df, lines


def _age(df: pd.DataFrame, path: Path, lines, notes: list) -> pd.Series:
    """Each row's age in months: age_months (fractional), else age_days / 30.44."""
    if "age_months" in df.columns:
        if "age_days" in df.columns:
            notes.append("age: age_months used; age_days ignored")
        return _numbers(df, "age_months", path, lines, set())
    if "age_days" in df.columns:
        notes.append(f"age: age_days / {DAYS_PER_MONTH} days per month")
        return _numbers(df, "age_days", path, lines, set()) / DAYS_PER_MONTH
    raise InfantsimError(f"{path} has no age column; add age_months or age_days")


def _fates(df: pd.DataFrame, age: pd.Series, bins, lines, manifest: dict,
           trial_level: bool) -> pd.DataFrame:
    """Each row: its line, age bin, and kept or excluded with the reason."""
    lo_age, hi_age = manifest.get("age_range") or (-6.0, 36.0)
    known = set(manifest.get("conditions") or [])
    fates, reasons, bin_age, seen = [], [], [], {}
    for i in range(len(df)):
        a = float(age.iloc[i])
        b = next((b for b in bins if b[0] <= a < b[1]), None) if math.isfinite(a) else None
        bin_age.append(b[2] if b else math.nan)
        cond, subj = df["condition"].iloc[i], df["subject"].iloc[i]
        key = (subj, df["trial"].iloc[i]) if trial_level else subj
        why = (f"unknown condition {cond!r}" if cond not in known else
               "no age" if not math.isfinite(a) else
               f"outside the model's ages ({lo_age:g} to {hi_age:g} months)"
               if not lo_age <= a <= hi_age else
               "in no age bin" if b is None else
               f"duplicate of line {lines[seen[key]]}" if key in seen else "")
        if not why:
            seen[key] = i
        reasons.append(why)
        fates.append("excluded" if why else "kept")
    return pd.DataFrame({"line": lines, "subject": df["subject"], "condition": df["condition"],
                         "age_observed": age, "age_bin": bin_age, "fate": fates, "reason": reasons})


def _consistent(rows: pd.DataFrame, path: Path) -> None:
    """One infant's trial rows agree on its condition and age."""
    kept = rows.fate == "kept"
    for col in ("condition", "age_observed"):
        g = rows[kept].groupby("subject")[col].nunique(dropna=False)
        if (g > 1).any():
            s = g.index[g > 1][0]
            first = rows[kept & (rows.subject == s)].line.tolist()[:2]
            raise InfantsimError(f"{path}, lines {first[0]} and {first[1]}: subject {s!r} has two "
                                 f"different {col.replace('_observed', '')} values; one infant "
                                 "has one condition and one age")


def _aggregate(df, rows, values, kinds, present, trial_level: bool, notes: list) -> pd.DataFrame:
    """The kept rows as one row per infant (trial rows aggregated by the measure's kind)."""
    data = pd.DataFrame({"subject": df["subject"], "condition": df["condition"],
                         "age_months": rows.age_bin, "age_observed": rows.age_observed})
    has_lab = "lab" in df.columns      # a grouping factor: labs or sites (`agreement.labs`)
    if has_lab:
        data["lab"] = df["lab"].fillna("").astype(str)
    for m in present:       # a trial with no response counts by its kind; an infant's
        fill = NO_RESPONSE[kinds[m]] if trial_level else None    # missing value is missing
        data[m] = values[m] if fill is None else values[m].fillna(fill)
        notes.append(f"{'no response' if trial_level else 'a missing value'} in {m}: "
                     + (f"counted as {fill:g}" if fill is not None
                        else "left out of its mean, counted in the ledger"))
    data = data[(rows.fate == "kept").to_numpy()]
    if not trial_level:
        notes.insert(0, "one row per infant")
        return data.reset_index(drop=True)
    how = {m: "mean" if kinds[m] in MEAN_KINDS else "sum" for m in present}
    agg = {"condition": "first", "age_months": "first", "age_observed": "first",
           **({"lab": "first"} if has_lab else {}), **how}
    infants = data.groupby("subject", sort=False).agg(agg).reset_index()
    infants["trials"] = data.groupby("subject", sort=False).size().to_numpy()
    notes.insert(0, "one row per trial, aggregated per infant: "
                 + ", ".join(f"{m} = {h} over trials" for m, h in how.items()))
    return infants


def read(path: Path, manifest: dict, mapping: dict[str, str], run_ages, *,
         age_bins: list[float] | None = None, no_response: tuple[str, ...] = (),
         bins: list | None = None) -> Intake:
    """The infants' data, checked, every row's fate decided and counted (see the module)."""
    from infantsim.protocol import Design
    path = Path(path)
    df, lines = _open(path, "data file", mapping)
    kinds = {m.name: m.kind for m in Design.from_dict(manifest["design"]).measures}
    notes = []
    age = _age(df, path, lines, notes)
    present = [m for m in kinds if m in df.columns]
    if not present:
        raise InfantsimError(f"{path} has none of the measures of {manifest['paradigm']} "
                             f"({', '.join(kinds)}); name or --map a column to one")
    values = {m: _numbers(df, m, path, lines, set(no_response)) for m in present}
    trial_level = "trial" in df.columns
    given = bins is not None
    bins = bins if given else bins_for(run_ages, age_bins)
    rows = _fates(df, age, bins, lines, manifest, trial_level)
    for m in present:
        rows[f"{m}_no_response"] = values[m].isna() & (rows.fate == "kept")
    if trial_level:
        _consistent(rows, path)
    how = []
    infants = _aggregate(df, rows, values, kinds, present, trial_level, how)
    if len(infants) > MAX_INFANTS:
        raise InfantsimError(f"{path} has more than {MAX_INFANTS:,} infants; give at most that many")
    notes += how
    notes.append("age bins (months): " + "; ".join(f"[{lo:g}, {hi:g}) -> {a:g}" for lo, hi, a in bins)
                 + (" (--age-bins)" if age_bins else " (whole months: a run of twins)" if given
                    else " (the run's ages, nearest)"))
    unknown = sorted({str(c) for c in rows.condition[rows.reason.str.startswith("unknown condition")]})
    if unknown:
        known = sorted(manifest.get("conditions") or [])
        notes.append(f"unknown conditions (not in the run: {', '.join(known)}): "
                     + ", ".join(repr(c) for c in unknown))
    infants["stage"] = np.nan
    cols = ["subject", "condition", "age_months", "age_observed", "stage"] + \
        [c for c in ("lab", "trials") if c in infants.columns] + present
    return Intake(infants[cols], rows, ledger(rows, present, trial_level), notes)


def ledger(rows: pd.DataFrame, present: list[str], trial_level: bool) -> pd.DataFrame:
    """Per age bin (and all): rows, infants, trials, kept, no response, excluded by reason."""
    def count(g):
        kept = g.fate == "kept"
        out = {"rows": len(g), "infants": g.subject.nunique(),
               "trials": len(g) if trial_level else 0,
               "kept rows": int(kept.sum()), "kept infants": g.subject[kept].nunique(),
               ("no response" if trial_level else "missing value"):
                   int(g[[f"{m}_no_response" for m in present]].any(axis=1).sum())}
        for r in REASONS:
            out[f"excluded: {r}"] = int(g.reason.str.startswith(r).sum())
        return out
    table = []
    for a, g in rows.groupby(rows.age_bin.fillna(-1e9), sort=True):
        table.append({"age bin": "none" if a == -1e9 else f"{a:g}", **count(g)})
    table.append({"age bin": "all", **count(rows)})
    out = pd.DataFrame(table)
    if not trial_level:
        out = out.drop(columns="trials")
    return out


@dataclass
class Twin:
    infant: str             # the real infant's subject id
    condition: str
    age_months: float
    line: int               # its (first) line in the file


def read_sample(path: Path, paradigm, mapping: dict[str, str] | None = None) -> tuple[list[Twin], list[str]]:
    """The infants to simulate one twin each of (`run --sample FILE`): per-infant or
    trial-level rows (a `trial` column; one twin per subject) with subject, condition and
    age_months or age_days. An infant in a condition the paradigm does not have, with no
    age, or outside its ages, gets no twin, and the returned notes say so, naming lines."""
    path = Path(path)
    df, lines = _open(path, "sample file", mapping or {})
    age = _age(df, path, lines, [])
    lo, hi = paradigm.age_range or (-6.0, 36.0)
    twins, skipped, first = [], {}, {}
    for i in range(len(df)):
        s, c, a = str(df["subject"].iloc[i]), df["condition"].iloc[i], float(age.iloc[i])
        if s in first:
            t = first[s]
            if t is not None and (c != t.condition or a != t.age_months):
                raise InfantsimError(f"{path}, lines {t.line} and {lines[i]}: subject {s!r} has two "
                                     "conditions or ages; one infant has one condition and one age")
            continue
        why = (f"unknown condition {c!r}" if c not in paradigm.conditions else
               "no age" if not math.isfinite(a) else
               f"outside {paradigm.name}'s ages ({lo:g} to {hi:g} months)" if not lo <= a <= hi else "")
        if why:
            skipped.setdefault(why, []).append(lines[i])
            first[s] = None
            continue
        first[s] = Twin(s, c, a, lines[i])
        twins.append(first[s])
    notes = [f"{len(twins)} twins of {len(first)} infants in {path.name}"]
    for why, at in skipped.items():
        notes.append(f"no twin: {why}, {len(at)} infant(s), line(s) "
                     + ", ".join(map(str, at[:10])) + (" ..." if len(at) > 10 else ""))
    if not twins:
        raise InfantsimError(f"{path}: no infant can have a twin ({'; '.join(notes[1:])}); fix the "
                             "conditions or ages")
    return twins, notes
