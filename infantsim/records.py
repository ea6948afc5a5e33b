"""The one record format: tidy CSV tables plus a manifest, written atomically.

`DIR/<paradigm>/subjects.csv` (one row per subject), `trials.csv` (one row per trial) and
`manifest.json` (command, parameters, design, versions, seed, and the SHA-256 of each
table, so a loader can refuse files that do not match). A paradigm folder is written to
a temporary sibling and renamed into place: it is never half-written.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import tempfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pandas as pd

from .errors import InfantsimError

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
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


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


def write_paradigm(out: Path, name: str, subjects: pd.DataFrame, trials: pd.DataFrame,
                   manifest: dict) -> Path:
    """Write one paradigm's folder atomically; returns its path."""
    out = Path(out)
    final = out / name
    tmp = Path(tempfile.mkdtemp(dir=out, prefix=f".{name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())
        files = {}
        for fname, df in (("subjects.csv", subjects), ("trials.csv", trials)):
            data = table_bytes(df)
            (tmp / fname).write_bytes(data)
            files[fname] = hashlib.sha256(data).hexdigest()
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


def find_results(folder: Path) -> list[Path]:
    """Paradigm folders under `folder` (or `folder` itself if it is one)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise InfantsimError(f"no results folder {folder}; run `infantsim run --out {folder}` first")
    if (folder / "manifest.json").exists():
        return [folder]
    found = sorted(p for p in folder.iterdir() if p.is_dir() and (p / "manifest.json").exists())
    if not found:
        raise InfantsimError(f"no results in {folder}: expected {folder}/<paradigm>/manifest.json "
                             f"and subjects.csv; run `infantsim run --out {folder}` first")
    return found


def load_paradigm(folder: Path) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """Read a paradigm folder (CSV and JSON only), checking it against its manifest."""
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


def write_gif(path: Path, frames, duration_ms: int = 120) -> None:
    """RGB frames (numpy arrays or PIL images) as a looping GIF, written atomically."""
    from PIL import Image
    images = [f if isinstance(f, Image.Image) else Image.fromarray(f) for f in frames]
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
