"""The one record format: tidy CSV tables plus a manifest, written atomically.

`DIR/<paradigm>/subjects.csv` (one row per subject), `trials.csv` (one row per trial) and
`manifest.json` (command, parameters, design, versions, seed, and the SHA-256 of each
table, so a loader can refuse files that do not match). A paradigm folder is written to
a temporary sibling and renamed into place: it is never half-written.

The lab's part store (`infantsim.lab.parts`) writes its tables through `record_tables`.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import io
import json
import os
import re
import shutil
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InfantsimError
from .development import RECORD_COLUMNS
from .protocol import Subject

SUBJECT_COLUMNS = ["subject", "paradigm", "condition", "age_months", "stage", "seed"]
PACKAGES = ("infantsim", "numpy", "scipy", "pandas", "pettingzoo", "gymnasium", "matplotlib",
            "hmmlearn", "pymunk", "opencv-python-headless")


def package_versions() -> dict[str, str]:
    out = {}
    for p in PACKAGES:
        try:
            out[p] = version(p)
        except PackageNotFoundError:
            out[p] = "not installed"
    return out


MAX_INPUT_BYTES = 20 * 2**20     # an input file (layout, sidecar, study, data) may hold 20 MiB
MAX_MANIFEST_BYTES = 16 * 2**20  # a manifest.json (or run.json) of ours is a few kB
MAX_NESTING = 64                 # brackets a JSON or TOML input may nest (ours: 5 or fewer)


def regular_file(path, what: str, limit: int):
    """Open `path` for reading, only if it is a regular file (not a folder, a device or a
    pipe, also behind a link) of at most `limit` bytes; returns the open binary file.
    It is opened without blocking and checked through its descriptor, so a FIFO put in
    its place never hangs the reader."""
    import stat
    p = Path(path)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise InfantsimError(f"cannot read {what} {p}: there is no such file; check the path") from None
    except IsADirectoryError:
        raise InfantsimError(f"{what} {p} is not a regular file; give a text file") from None
    except OSError as e:
        raise InfantsimError(f"cannot read {what} {p}: {e.strerror or e}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InfantsimError(f"{what} {p} is not a regular file; give a text file")
        if st.st_size > limit:
            raise InfantsimError(f"{what} {p} has {st.st_size:,} bytes, more than the "
                                 f"{limit:,} it may have")
        if hasattr(os, "O_NONBLOCK"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_input(path, what: str, limit: int = MAX_INPUT_BYTES) -> str:
    """The text of an input file, which must be a regular file (not a folder, a device or
    a pipe, also behind a link) of at most `limit` bytes, in UTF-8."""
    p = Path(path)
    try:
        with regular_file(p, what, limit) as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise InfantsimError(f"cannot read {what} {p}: {e.strerror or e}") from None
    if len(data) > limit:                     # it grew since it was checked
        raise InfantsimError(f"{what} {p} has more than the {limit:,} bytes it may have")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InfantsimError(f"{what} {p} is not UTF-8 text") from None


# strings (and TOML's comments), whose brackets do not nest
_JSON_STRINGS = re.compile(r'"(?:[^"\\]|\\.)*"')
_TOML_STRINGS = re.compile(r'"""[\s\S]*?"""|\'\'\'[\s\S]*?\'\'\'|"(?:[^"\\\n]|\\.)*"|\'[^\'\n]*\'|#[^\n]*')


def nesting(text: str, toml: bool = False) -> int:
    """How deep the brackets ([ and {) of a JSON (or TOML) text nest, strings (and TOML
    comments) left out: checked before parsing, whose recursion a deep file exhausts."""
    bare = (_TOML_STRINGS if toml else _JSON_STRINGS).sub("", text)
    b = np.frombuffer(bare.encode("utf-8", "replace"), dtype=np.uint8)
    step = np.isin(b, (91, 123)).astype(np.int64) - np.isin(b, (93, 125))
    return int(np.cumsum(step).max(initial=0))


def check_nesting(text: str, what: str, toml: bool = False) -> None:
    depth = nesting(text, toml)
    if depth > MAX_NESTING:
        raise InfantsimError(f"{what} nests {depth} levels deep, more than the {MAX_NESTING} "
                             "an input may; it is not a file infantsim wrote or reads")


def load_json(text: str, what: str):
    """JSON read from a user's folder, at most MAX_NESTING deep; InfantsimError (one
    line) when it is not valid JSON."""
    check_nesting(text, what)
    try:
        return json.loads(text)
    except RecursionError:                    # a safety net: the scan above bounds it
        raise InfantsimError(f"{what} nests too deeply") from None
    except ValueError as e:
        raise InfantsimError(f"{what} is not valid JSON: {str(e).splitlines()[0]}") from None


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def safe_cell(text: str) -> str:
    """A CSV cell a spreadsheet will not run as a formula (the OWASP CSV injection rule):
    text that starts with =, +, -, @, tab or CR and is not a number gets a leading '.
    Every CSV the toolkit writes passes its text cells and headers through here."""
    if text[:1] in ("=", "+", "-", "@", "\t", "\r"):
        try:
            if text == text.strip():
                float(text)             # -1.5, -inf: a number stays as it is
                return text
        except ValueError:
            pass
        return "'" + text
    return text


def safe_frame(df: pd.DataFrame) -> pd.DataFrame:
    """`df` with `safe_cell` applied to its column names and text values (numbers and
    their formatting untouched)."""
    def fix(v):
        return safe_cell(v) if isinstance(v, str) else v
    out = df.rename(columns=fix) if any(isinstance(c, str) and fix(c) != c for c in df.columns) else df
    for i, (name, col) in enumerate(out.items()):
        if pd.api.types.is_numeric_dtype(col.dtype) or pd.api.types.is_bool_dtype(col.dtype):
            continue
        fixed = col.map(fix)
        if not fixed.equals(col):
            out = out.copy() if out is df else out
            out.isetitem(i, fixed)
    return out


def table_bytes(df: pd.DataFrame) -> bytes:
    """CSV bytes with a fixed float format, so the same run gives the same bytes."""
    return safe_frame(df).to_csv(index=False, lineterminator="\n", float_format="%.10g").encode()


def current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: Path, data: bytes) -> None:
    """Write to a temporary file beside `path`, then rename it into place."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~current_umask())     # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def cell(v) -> str:
    """One CSV cell, formatted from the value alone (not from its column), so the bytes do
    not depend on which subjects were merged together. Floats use 10 significant digits."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return "True" if v else "False"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "" if v != v else f"{float(v):.10g}"
    return safe_cell(str(v))


def _write_rows(f, header: list[str], rows: Iterable[Iterable]) -> str:
    """Stream rows as CSV into a binary file; returns the SHA-256 of the bytes."""
    h = hashlib.sha256()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    def flush():
        data = buf.getvalue().encode()
        h.update(data)
        f.write(data)
        buf.seek(0)
        buf.truncate()
    w.writerow([safe_cell(str(h)) for h in header])
    for i, row in enumerate(rows):
        w.writerow([cell(v) for v in row])
        if i % 2048 == 2047:
            flush()
    flush()
    return h.hexdigest()


def _write_table(path: Path, header: list[str], rows: Iterable[Iterable]) -> str:
    with open(path, "wb") as f:
        return _write_rows(f, header, rows)


def write_paradigm(out: Path, name: str, tables: dict[str, tuple[list[str], Iterable]],
                   manifest: dict) -> Path:
    """Write one paradigm's folder atomically; returns its path.

    `tables` maps a file name to (header, rows); rows are streamed, never held at once.
    The folder is written beside the old one and renamed into place. An old folder that
    holds anything infantsim did not write (`foreign_entries`) is not moved: the new files
    are renamed into it one by one, the manifest last, and only infantsim's old files go."""
    out = Path(out)
    final = out / name
    if final.is_symlink() or (final.exists() and not final.is_dir()):
        raise InfantsimError(f"{final} is not a results folder of infantsim (a file or a link); "
                             "move it, or choose another --out")
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~current_umask())
        files = {fname: _write_table(tmp / fname, header, rows)
                 for fname, (header, rows) in tables.items()}
        manifest = dict(manifest, files=files)
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        old = None
        if final.exists():
            owned = owned_names(final, manifest.get("design"))
            if foreign_entries(final, owned):
                _write_beside(tmp, final, owned)
                return final
            old = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}.old-"))
            os.replace(final, old / name)
        os.replace(tmp, final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return final


# What infantsim writes into a paradigm folder besides the files its manifest lists: the
# figures of analysis/figures.py:write_figures and the default folder of `compare`.
FIGURES = ("forest_plot.png", "forest_by_age.png", "development.png")
COMPARE = "compare"
COMPARE_FILES = frozenset({"cells.csv", "effects.csv", "fit.csv",
                           "simulated_against_observed.png", ".infantsim.lock"})
RECORD_FILES = ("subjects.csv", "trials.csv", "codebook.csv", "manifest.json")


def figure_names(design) -> set[str]:
    """The figures write_figures may draw for a design (a Design's dict)."""
    names = set(FIGURES)
    for m in (design.get("plot_by_age") if isinstance(design, dict) else None) or ():
        if isinstance(m, str):
            names.add(f"{m}_by_age.png")
    for c in (design.get("curves") if isinstance(design, dict) else None) or ():
        if isinstance(c, dict) and isinstance(c.get("y"), str):
            names.add(f"curve_{c['y']}.png")
    return names


def owned_names(folder: Path, design=None) -> set[str] | None:
    """The names in a paradigm folder that infantsim wrote: its records, the files its
    manifest lists, its figures and compare/. None if the folder has no manifest.json
    (then nothing in it is infantsim's). A manifest that cannot be read still marks the
    folder as infantsim's, with the record format's own names."""
    folder = Path(folder)
    path = folder / "manifest.json"
    if path.is_symlink() or not path.is_file():
        return None
    names = {*RECORD_FILES, COMPARE, ".infantsim.lock"}      # lab/lock.py's NAME: `report` holds it
    try:
        m = json.loads(read_input(path, "manifest"))
    except (InfantsimError, ValueError, RecursionError):
        m = None
    if isinstance(m, dict):
        if isinstance(m.get("files"), dict):
            names |= {f for f in m["files"] if isinstance(f, str) and f == Path(f).name
                      and f not in (".", "..")}
        design = m.get("design", design)
    return names | figure_names(design)


def _ours(name: str, owned) -> bool:
    """`name` is one of `owned`, or an atomic_write temp file of one (left by a kill)."""
    return name in owned or (name.startswith(".") and name.endswith(".tmp")
                             and any(name.startswith(f".{o}.") for o in owned))


def foreign_entries(folder: Path, owned: set[str] | None) -> list[str]:
    """The entries of a paradigm folder that infantsim did not write (in compare/ too);
    a folder or link under one of infantsim's file names is not infantsim's either."""
    folder, owned = Path(folder), owned or set()
    out = []
    for e in sorted(os.listdir(folder)):
        p = folder / e
        if e == COMPARE and e in owned and p.is_dir() and not p.is_symlink():
            out += [f"{e}/{x}" for x in sorted(os.listdir(p))
                    if not (_ours(x, COMPARE_FILES) and (p / x).is_file())]
        elif not (_ours(e, owned) and e != COMPARE and p.is_file() and not p.is_symlink()):
            out.append(e)
    return out


def _write_beside(tmp: Path, final: Path, owned: set[str] | None) -> None:
    """Rename the new records into a folder that also holds others' files, and remove
    only infantsim's old files (listed in `owned`); the manifest goes in last."""
    owned = owned or set()
    new = sorted(os.listdir(tmp), key=lambda n: n == "manifest.json")
    clash = [n for n in new if os.path.lexists(final / n) and not _ours(n, owned)]
    if clash:
        raise InfantsimError(f"{final / clash[0]} was not written by infantsim; move it, or "
                             "choose another --out")
    for n in new[:-1]:
        os.replace(tmp / n, final / n)
    for e in os.listdir(final):
        p = final / e
        if e in new or p.is_symlink():
            continue
        if e == COMPARE and e in owned and p.is_dir():
            for x in os.listdir(p):
                if _ours(x, COMPARE_FILES) and (p / x).is_file():
                    (p / x).unlink()
            with contextlib.suppress(OSError):
                p.rmdir()                   # only if nothing else is in it
        elif _ours(e, owned) and p.is_file():
            p.unlink()
    os.replace(tmp / new[-1], final / new[-1])


def holds_run(out: Path) -> bool:
    """Whether `out` holds an infantsim run: a paradigm folder with its manifest, or a
    part store (so OUT/report.* and OUT/tables/ there are infantsim's)."""
    out = Path(out)
    try:
        entries = list(out.iterdir())
    except OSError:
        return False
    return any(p.is_dir() and not p.is_symlink() and (
        (p / "manifest.json").is_file() if not p.name.endswith(".parts")
        else (p / "run.json").is_file()) for p in entries)


def record_tables(subjects: Sequence[Subject], record, measures: Sequence[str]) -> dict:
    """subjects.csv and trials.csv as (header, row stream) pairs, in subject order, from
    `record(subject)` = {"measures": {...}, "trials": [{...}, ...]}. Trial columns are their
    union in first-seen order (one extra pass to find them). The CLI's part store and the
    in-memory batch both write through here, so they give the same tables."""
    extra = development_columns(subjects)
    subj_header = SUBJECT_COLUMNS + list(measures) + extra

    def subject_rows():
        for s in subjects:
            m = record(s)["measures"]
            yield [s.subject, s.paradigm, s.condition, s.age_months, m.get("stage", s.stage),
                   s.seed, *(m.get(k) for k in measures), *(m.get(k) for k in extra)]

    columns = {"subject": None}
    for s in subjects:
        for t in record(s)["trials"]:
            columns.update(dict.fromkeys(t))
    trial_header = list(columns)

    def trial_rows():
        for s in subjects:
            for t in record(s)["trials"]:
                t = {**t, "subject": s.subject}
                yield [t.get(c) for c in trial_header]

    return {"subjects.csv": (subj_header, subject_rows()),
            "trials.csv": (trial_header, trial_rows())}


def read_tables(tables: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The tables `record_tables` gives, as the data frames a reader of the written files
    gets (the same bytes, parsed by pandas)."""
    out = []
    for fname in ("subjects.csv", "trials.csv"):
        buf = io.BytesIO()
        _write_rows(buf, *tables[fname])
        buf.seek(0)
        out.append(pd.read_csv(buf))
    return out[0], out[1]


def development_columns(subjects: Sequence[Subject]) -> list[str]:
    """The evidence and milestone columns, for paradigms built on the experience schedule."""
    return list(RECORD_COLUMNS) if subjects and "development" in subjects[0].params else []


def find_results(folder: Path) -> list[Path]:
    """Paradigm folders under `folder` (or `folder` itself if it is one)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InfantsimError(f"no results folder {folder}; run `infantsim run --out {folder}` first")
    if (folder / "manifest.json").exists():
        return [folder]
    found = sorted(p for p in folder.iterdir() if p.is_dir() and (p / "manifest.json").exists())
    if not found:
        unfinished = sorted(folder.glob("*.parts"))
        if unfinished:
            raise InfantsimError(f"{unfinished[0]} holds an unfinished run; run the same "
                                 "`infantsim run` command again to finish it")
        raise InfantsimError(f"no results in {folder}: expected {folder}/<paradigm>/manifest.json "
                             f"and subjects.csv; run `infantsim run --out {folder}` first")
    return found


def load_paradigm(folder: Path, trials: bool | None = None) -> tuple[dict, pd.DataFrame, pd.DataFrame | None]:
    """Read a paradigm folder (CSV and JSON only), checking it against its manifest.

    trials.csv is read only if `trials`, or (None) if the design plots curves from it:
    it is the table that grows with the number of subjects times trials."""
    folder = Path(folder)
    if not (folder / "manifest.json").exists():
        raise InfantsimError(f"no results in {folder}: it has no manifest.json; give a folder "
                             "that `infantsim run` wrote")
    manifest = _manifest(folder)
    files = manifest["files"]
    tables = {}
    for fname in ("subjects.csv", "trials.csv"):
        path = folder / fname
        if not (path.exists() or path.is_symlink()):
            raise InfantsimError(f"corrupt results in {folder}: {fname} is missing; rerun "
                                 "`infantsim run`")
        # one open regular file, hashed then parsed: no FIFO or device, no swap in between
        with regular_file(path, "results table", MAX_TABLE_BYTES) as f:
            h = hashlib.sha256()
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
            if files.get(fname) != h.hexdigest():
                raise InfantsimError(f"corrupt results in {folder}: {fname} does not match "
                                     "manifest.json; rerun `infantsim run`")
            if fname == "trials.csv" and not (trials or (trials is None and
                                                         manifest["design"].get("curves"))):
                tables[fname] = None
                continue
            f.seek(0)
            try:
                tables[fname] = pd.read_csv(f)
            except (ValueError, pd.errors.ParserError) as e:
                raise InfantsimError(f"corrupt results in {folder}: cannot parse {fname} "
                                     f"({str(e).splitlines()[0] if str(e) else 'empty'})") from None
    _check_subjects(folder, manifest, tables["subjects.csv"])
    return manifest, tables["subjects.csv"], tables["trials.csv"]


MAX_TABLE_BYTES = 8 * 2**30      # a results table larger than this is not one a run wrote


def _check_subjects(folder: Path, manifest: dict, subjects: pd.DataFrame) -> None:
    """The columns and types of subjects.csv, against its manifest (a table edited with
    its hash recomputed passes the hash check, not this one)."""
    def bad(row: int, text: str):
        raise InfantsimError(f"corrupt results in {folder}: subjects.csv, row {row + 2}: {text}; "
                             "rerun `infantsim run`")
    measures = [m["name"] for m in manifest["design"]["measures"]]
    missing = [c for c in SUBJECT_COLUMNS + measures if c not in subjects.columns]
    if missing:
        raise InfantsimError(f"corrupt results in {folder}: subjects.csv lacks {', '.join(missing)}")
    if subjects.empty:
        raise InfantsimError(f"corrupt results in {folder}: subjects.csv has no rows; rerun "
                             "`infantsim run`")
    if not pd.api.types.is_integer_dtype(subjects["subject"]):
        num = pd.to_numeric(subjects["subject"], errors="coerce").to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            row = (~(np.isfinite(num) & (num == np.floor(num)))).nonzero()[0]
        bad(int(row[0]) if len(row) else 0, "subject is not a whole number")
    if subjects["subject"].duplicated().any():
        bad(int(subjects["subject"].duplicated().to_numpy().nonzero()[0][0]),
            f"subject {subjects['subject'][subjects['subject'].duplicated()].iloc[0]} appears twice")
    for name in ["age_months"] + measures:             # numbers where numbers belong
        col = subjects[name]
        if not pd.api.types.is_numeric_dtype(col):
            num = pd.to_numeric(col, errors="coerce")
            wrong = (num.isna() & col.notna()).to_numpy().nonzero()[0]
            if len(wrong):
                bad(int(wrong[0]), f"{name} = {col.iloc[int(wrong[0])]!r} is not a number")
            subjects[name] = num
    ages = subjects["age_months"].to_numpy(dtype=float)
    known = np.sort(np.asarray(manifest.get("ages") or ages, dtype=float))
    # the nearest age of the run, to the 10 digits a table holds
    near = known[np.clip(np.searchsorted(known, ages), 1, len(known)) - 1]
    near2 = known[np.clip(np.searchsorted(known, ages), 0, len(known) - 1)]
    with np.errstate(invalid="ignore"):
        off = (~(np.isclose(ages, near, rtol=1e-9, atol=1e-12)
                 | np.isclose(ages, near2, rtol=1e-9, atol=1e-12))).nonzero()[0]
    if len(off):
        bad(int(off[0]), f"age_months {ages[off[0]]:g} is not one of the run's ages")
    conds = manifest.get("conditions")
    if conds:
        off = (~subjects["condition"].astype(str).isin(conds)).to_numpy().nonzero()[0]
        if len(off):
            bad(int(off[0]), f"condition {str(subjects['condition'].iloc[off[0]])!r} is not one "
                "of the run's conditions")


def manifest_fault(manifest) -> str | None:
    """What is wrong with the fields of a manifest that the toolkit reads (None when
    nothing is): a manifest edited by hand is checked before any of it is used."""
    import math

    def whole(v):
        return isinstance(v, int) and not isinstance(v, bool)

    def texts(v):
        return isinstance(v, list) and all(isinstance(x, str) for x in v)
    if not isinstance(manifest, dict):
        kind = {list: "a list", str: "a text", bool: "true or false", type(None): "null"}.get(
            type(manifest), "a number")
        return f"it holds {kind}, not a JSON object"
    checks = (
        ("paradigm", True, lambda v: isinstance(v, str), "a paradigm's name"),
        ("seed", False, whole, "a whole number"),
        ("subjects_per_group", False, lambda v: v is None or (whole(v) and v >= 1),
         "a whole number >= 1"),
        ("conditions", False, lambda v: texts(v) and v, "a non-empty list of condition names"),
        ("ages", False, lambda v: isinstance(v, list) and v and all(
            isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a)
            for a in v), "a non-empty list of ages in months"),
        ("params", False, lambda v: isinstance(v, dict) and all(
            isinstance(x, dict) for x in v.values()), "an object of settings per condition"),
        ("command", False, texts, "a list of words"),
        ("study", False, lambda v: isinstance(v, str), "a study file's text"),
        ("timeline", False, lambda v: isinstance(v, str), "a timeline's text"),
    )
    for key, required, ok, expected in checks:
        if key not in manifest:
            if required:
                return f"it has no {key!r}"
            continue
        if not ok(manifest[key]):
            return f"its {key!r} is not {expected}"
    return None


def read_manifest(path: Path, what: str = "manifest"):
    """A manifest.json (or run.json) from a user's folder: a regular file of at most
    MAX_MANIFEST_BYTES, at most MAX_NESTING deep; its fields unchecked."""
    return load_json(read_input(path, what, MAX_MANIFEST_BYTES), f"{what} {path}")


def _manifest(folder: Path) -> dict:
    """manifest.json, with the fields the analysis reads checked."""
    try:
        manifest = read_manifest(folder / "manifest.json")
    except InfantsimError as e:
        raise InfantsimError(f"corrupt results in {folder}: manifest.json unreadable "
                             f"({str(e).splitlines()[0]}); rerun `infantsim run`") from None
    fault = manifest_fault(manifest)
    if fault is not None:
        raise InfantsimError(f"corrupt results in {folder}: manifest.json: {fault}; rerun "
                             "`infantsim run`")
    design = manifest.get("design")
    ok = (isinstance(manifest.get("files"), dict)
          and isinstance(design, dict) and isinstance(design.get("measures"), list)
          and isinstance(design.get("between"), list) and design["measures"]
          and all(isinstance(m, dict) and isinstance(m.get("name"), str) for m in design["measures"]))
    if ok:
        from .protocol import Design
        try:
            Design.from_dict(design)
        except (TypeError, KeyError, ValueError, AttributeError):
            ok = False
    if not ok:
        raise InfantsimError(f"corrupt results in {folder}: manifest.json lacks its files or "
                             "its design; rerun `infantsim run`")
    return manifest


def save_figure(fig, path: Path, dpi: int = 110) -> None:
    """A matplotlib figure as PNG, written atomically; the figure is closed."""
    import matplotlib.pyplot as plt
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    atomic_write(path, buf.getvalue())


GIF_MIN_WIDTH = 480


def _text_band(lines: list[str], width: int) -> np.ndarray:
    """White rows holding `lines` (wrapped to the width) in black."""
    import textwrap

    import cv2
    per = max(20, int(width / 7.2))          # characters per line at this font size
    wrapped = [w for line in lines for w in (textwrap.wrap(line, per) or [""])]
    band = np.full((8 + 17 * len(wrapped), width, 3), 255, dtype=np.uint8)
    for i, text in enumerate(wrapped):
        cv2.putText(band, text, (6, 18 + 17 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1,
                    cv2.LINE_AA)
    return band


def write_gif(path: Path, frames, duration_ms: int = 120, caption: str = "",
              legend: str = "") -> list:
    """RGB frames (numpy arrays or PIL images) as a looping GIF, written atomically. Frames
    are scaled up to at least GIF_MIN_WIDTH px; `caption` (the paradigm, condition and age,
    and what is happening) goes above every frame and `legend` (every marker) below.
    Returns the frames as written (PIL images, one per frame given)."""
    from PIL import Image
    images = [f if isinstance(f, Image.Image) else Image.fromarray(f) for f in frames]
    if images and (caption or legend or images[0].width < GIF_MIN_WIDTH):
        w0 = images[0].width
        scale = max(1, -(-GIF_MIN_WIDTH // w0))
        top = _text_band([caption], w0 * scale) if caption else None
        bottom = _text_band([legend], w0 * scale) if legend else None
        out = []
        for im in images:
            im = im.convert("RGB")
            if scale > 1:
                im = im.resize((im.width * scale, im.height * scale), Image.NEAREST)
            parts = [x for x in (top, np.asarray(im), bottom) if x is not None]
            out.append(Image.fromarray(np.concatenate(parts, axis=0)))
        images = out
    buf = io.BytesIO()
    paletted = _on_one_palette(images)
    paletted[0].save(buf, format="GIF", save_all=True, append_images=paletted[1:],
                     duration=duration_ms, loop=0)
    atomic_write(Path(path), buf.getvalue())
    return images


def _on_one_palette(images: list, colours: int = 256) -> list:
    """RGB frames as paletted ("P") images that share one palette: every colour the
    frames use when there are at most `colours` (lossless), otherwise Pillow's median cut
    of up to 8 frames spread over the clip and one pixel of every colour used (so that a
    colour seen only briefly has its own region of the cut), each colour mapped to its
    nearest entry. Left RGB, Pillow's GIF writer quantizes each frame on its own (about
    20 ms a frame of 480 x 470 px, most of a long demo's time)."""
    from PIL import Image
    from scipy.spatial import cKDTree
    seen = np.zeros(1 << 24, dtype=bool)
    for im in images:                       # (each frame's codes made again below: a
        seen[_colour_codes(im)] = True      # long clip's would not fit in memory at once)
    used = np.flatnonzero(seen).astype(np.int32)
    rgb = np.stack([used & 255, (used >> 8) & 255, used >> 16], axis=1).astype(np.uint8)
    if len(used) <= colours:
        palette, index = rgb, np.arange(len(used))
    else:
        pixels = [np.asarray(im.convert("RGB")).reshape(-1, 3)
                  for im in images[::-(-len(images) // 8)]] + [rgb]
        cut = Image.fromarray(np.concatenate(pixels)[None]).quantize(
            colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        palette = np.array(cut.getpalette()[:3 * colours], dtype=np.uint8).reshape(-1, 3)
        palette = palette[np.unique(np.asarray(cut))]          # the entries the cut made
        index = cKDTree(palette.astype(float)).query(rgb.astype(float))[1]
    lut = np.zeros(1 << 24, dtype=np.uint8)
    lut[used] = index
    flat = palette.ravel().tolist()
    out = []
    for im in images:
        p = Image.frombytes("P", im.size, lut[_colour_codes(im)].tobytes())
        p.putpalette(flat)
        out.append(p)
    return out


def _colour_codes(im) -> np.ndarray:
    """Each pixel's colour as one integer, R | G << 8 | B << 16."""
    return np.asarray(im.convert("RGBX")).view("<u4")[..., 0] & 0xFFFFFF


@dataclass(frozen=True)
class DemoTrial:
    """What a paradigm's demo drew: the frames it gave the GIF writer (captioned, one per
    frame given: Pillow may merge held frames in the file) and, beside each, the learner's
    belief at that frame (`belief[k]`: one probability per label, None where it holds none
    yet), which `infantsim teach` charts beside the frame."""
    frames: list
    title: str = ""
    labels: tuple = ()
    belief: tuple = ()


def write_csv(path: Path, header: list[str], rows) -> None:
    """A small CSV table (e.g. a figure's numbers), written atomically."""
    import csv
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([safe_cell(str(h)) for h in header])
    w.writerows([safe_cell(v) if isinstance(v, str) else v for v in row] for row in rows)
    atomic_write(Path(path), buf.getvalue().encode())
