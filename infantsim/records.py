"""The one record format: tidy CSV tables plus a manifest, written atomically.

`DIR/<paradigm>/subjects.csv` (one row per subject), `trials.csv` (one row per trial) and
`manifest.json` (command, parameters, design, versions, seed, and the SHA-256 of each
table, so a loader can refuse files that do not match). A paradigm folder is written to
a temporary sibling and renamed into place: it is never half-written.

While a run works, `PartStore` keeps one part file per finished subject in
`DIR/<paradigm>.parts/`; a rerun of the same command completes only the missing ones, and
the final tables are streamed from the parts.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Sequence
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


def sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def table_bytes(df: pd.DataFrame) -> bytes:
    """CSV bytes with a fixed float format, so the same run gives the same bytes."""
    return df.to_csv(index=False, lineterminator="\n", float_format="%.10g").encode()


def _umask() -> int:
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
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600 files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def check_writable(out: Path) -> None:
    """Fail early, before any work, if `out` cannot hold results."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InfantsimError(f"output folder {out} is a file; choose a folder with --out")
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=out, prefix=".write-test.")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise InfantsimError(f"cannot write to output folder {out}: {e.strerror or e}; "
                             "choose another with --out") from None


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
    return str(v)


def _write_table(path: Path, header: list[str], rows: Iterable[Iterable]) -> str:
    """Stream rows into a CSV file; returns the SHA-256 of its bytes."""
    h = hashlib.sha256()
    with open(path, "wb") as f:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        def flush():
            data = buf.getvalue().encode()
            h.update(data)
            f.write(data)
            buf.seek(0)
            buf.truncate()
        w.writerow(header)
        for i, row in enumerate(rows):
            w.writerow([cell(v) for v in row])
            if i % 2048 == 2047:
                flush()
        flush()
    return h.hexdigest()


def write_paradigm(out: Path, name: str, tables: dict[str, tuple[list[str], Iterable]],
                   manifest: dict) -> Path:
    """Write one paradigm's folder atomically; returns its path.

    `tables` maps a file name to (header, rows); rows are streamed, never held at once.
    The folder is written beside the old one and renamed into place."""
    out = Path(out)
    final = out / name
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        files = {fname: _write_table(tmp / fname, header, rows)
                 for fname, (header, rows) in tables.items()}
        manifest = dict(manifest, files=files)
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
        old = None
        if final.exists():
            old = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}.old-"))
            os.replace(final, old / name)
        os.replace(tmp, final)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def frame_tables(subjects: pd.DataFrame, trials: pd.DataFrame) -> dict:
    """In-memory tables in the form `write_paradigm` takes."""
    return {fname: (list(df.columns), df.itertuples(index=False, name=None))
            for fname, df in (("subjects.csv", subjects), ("trials.csv", trials))}


# ---- resumable runs: one part file per finished subject, merged at the end ----------
# What makes two runs the same run (and so resumable into one folder): everything that
# changes a subject's records. Workers, backend and progress do not.
RUN_KEY = ("paradigm", "infantsim", "seed", "subjects_per_group", "conditions", "ages",
           "timeline", "params", "caps")
FLAGS = {"paradigm": "paradigm", "infantsim": "infantsim version", "seed": "--seed",
         "subjects_per_group": "--subjects", "conditions": "--condition", "ages": "--age",
         "caps": "--cap",
         "timeline": "--timeline"}


def run_key(manifest: dict) -> dict:
    return {k: manifest.get(k) for k in RUN_KEY}


def _show(v) -> str:
    if isinstance(v, list):
        return ",".join(_show(x) for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


def key_difference(old: dict, new: dict) -> str | None:
    """What differs between two runs, in the user's terms (None if they are the same run)."""
    old, new = json.loads(json.dumps(old)), json.loads(json.dumps(new))   # same types
    for k in RUN_KEY:
        a, b = old.get(k), new.get(k)
        if a == b:
            continue
        if k != "params" or not isinstance(a, dict) or not isinstance(b, dict):
            return f"{FLAGS[k]} {_show(a)} (this command: {FLAGS[k]} {_show(b)})"
        for cond in list(dict.fromkeys([*a, *b])):
            pa, pb = a.get(cond, {}), b.get(cond, {})
            for key in list(dict.fromkeys([*pa, *pb])):
                if pa.get(key) != pb.get(key):
                    return (f"--set {key}={_show(pa.get(key))} in condition {cond} "
                            f"(this command: {key}={_show(pb.get(key))})")
        return "its parameters"
    return None


def _jsonable(v):
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating):
        return float(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, (tuple, set)):
        return list(v)
    raise TypeError(f"cannot record a {type(v).__name__} in a part file")


class PartStore:
    """`DIR/<paradigm>.parts/`: `run.json` says which run it belongs to, and each finished
    subject has one part file (its records as JSON, then the SHA-256 of that line),
    written atomically. A part that is truncated, corrupt or from another plan does not
    count as finished, so that subject runs again."""

    def __init__(self, out: Path, name: str):
        self.folder = Path(out) / f"{name}.parts"

    def path(self, subject: int) -> Path:
        return self.folder / f"subject-{subject:07d}.part"

    def key(self) -> dict | None:
        try:
            return json.loads((self.folder / "run.json").read_text())
        except FileNotFoundError:
            return None
        except (OSError, ValueError):
            return {}            # unreadable: treated as a different run

    def prepare(self, key: dict) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        for tmp in self.folder.glob(".*.tmp"):      # left by a killed run
            tmp.unlink(missing_ok=True)
        if self.key() != key:
            atomic_write(self.folder / "run.json", (json.dumps(key, indent=2) + "\n").encode())

    def write(self, subject: Subject, measures: dict, trials: list[dict]) -> None:
        payload = json.dumps({"subject": subject.subject, "seed": subject.seed,
                              "measures": measures, "trials": trials},
                             default=_jsonable, separators=(",", ":")).encode()
        digest = hashlib.sha256(payload).hexdigest().encode()
        atomic_write(self.path(subject.subject), payload + b"\n" + digest + b"\n")

    def read(self, subject: Subject) -> dict | None:
        """The subject's records, or None if its part is missing, damaged or not its own."""
        try:
            data = self.path(subject.subject).read_bytes()
        except OSError:
            return None
        parts = data.split(b"\n")
        if len(parts) != 3 or parts[2] != b"":
            return None
        if hashlib.sha256(parts[0]).hexdigest().encode() != parts[1]:
            return None
        try:
            rec = json.loads(parts[0])
        except ValueError:
            return None
        if rec.get("subject") != subject.subject or rec.get("seed") != subject.seed:
            return None
        return rec

    def finished(self, subjects: Sequence[Subject]) -> tuple[set[int], int]:
        """Subjects whose parts are sound, and how many parts were damaged (and removed)."""
        if not self.folder.is_dir():
            return set(), 0
        done, damaged = set(), 0
        for s in subjects:
            p = self.path(s.subject)
            if not p.exists():
                continue
            if self.read(s) is None:
                damaged += 1
                p.unlink(missing_ok=True)
            else:
                done.add(s.subject)
        return done, damaged

    def count(self) -> int:
        return sum(1 for _ in self.folder.glob("subject-*.part")) if self.folder.is_dir() else 0

    def remove(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    def tables(self, subjects: Sequence[Subject], measures: Sequence[str]) -> dict:
        """subjects.csv and trials.csv as streams over the parts, in subject order. Trial
        columns are their union in first-seen order (one extra pass to find them)."""
        extra = development_columns(subjects)
        subj_header = SUBJECT_COLUMNS + list(measures) + extra

        def subject_rows():
            for s in subjects:
                m = self._need(s)["measures"]
                yield [s.subject, s.paradigm, s.condition, s.age_months, m.get("stage", s.stage),
                       s.seed, *(m.get(k) for k in measures), *(m.get(k) for k in extra)]

        columns = {"subject": None}
        for s in subjects:
            for t in self._need(s)["trials"]:
                columns.update(dict.fromkeys(t))
        trial_header = list(columns)

        def trial_rows():
            for s in subjects:
                for t in self._need(s)["trials"]:
                    t = {**t, "subject": s.subject}
                    yield [t.get(c) for c in trial_header]

        return {"subjects.csv": (subj_header, subject_rows()),
                "trials.csv": (trial_header, trial_rows())}

    def _need(self, s: Subject) -> dict:
        rec = self.read(s)
        if rec is None:
            raise InfantsimError(f"part file for subject {s.subject} in {self.folder} changed "
                                 "during the merge; run the same command again")
        return rec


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
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
        files = manifest["files"]
        manifest["design"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise InfantsimError(f"corrupt results in {folder}: manifest.json unreadable ({e}); "
                             "rerun `infantsim run`") from None
    tables = {}
    for fname in ("subjects.csv", "trials.csv"):
        path = folder / fname
        if not path.exists():
            raise InfantsimError(f"corrupt results in {folder}: {fname} is missing; rerun "
                                 "`infantsim run`")
        if files.get(fname) != sha256(path):
            raise InfantsimError(f"corrupt results in {folder}: {fname} does not match "
                                 "manifest.json; rerun `infantsim run`")
        if fname == "trials.csv" and not (trials or (trials is None and
                                                     manifest["design"].get("curves"))):
            tables[fname] = None
            continue
        try:
            tables[fname] = pd.read_csv(path)
        except (ValueError, pd.errors.ParserError) as e:
            raise InfantsimError(f"corrupt results in {folder}: cannot parse {fname} ({e})") from None
    missing = [c for c in SUBJECT_COLUMNS if c not in tables["subjects.csv"].columns]
    if missing:
        raise InfantsimError(f"corrupt results in {folder}: subjects.csv lacks {', '.join(missing)}")
    return manifest, tables["subjects.csv"], tables["trials.csv"]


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
              legend: str = "") -> None:
    """RGB frames (numpy arrays or PIL images) as a looping GIF, written atomically. Frames
    are scaled up to at least GIF_MIN_WIDTH px; `caption` (the paradigm, condition and age,
    and what is happening) goes above every frame and `legend` (every marker) below."""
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
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                   duration=duration_ms, loop=0)
    atomic_write(Path(path), buf.getvalue())


def write_csv(path: Path, header: list[str], rows) -> None:
    """A small CSV table (e.g. a figure's numbers), written atomically."""
    import csv
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    atomic_write(Path(path), buf.getvalue().encode())
