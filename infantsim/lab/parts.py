"""The part store of resumable runs: while a run works, one part file per finished
subject in `DIR/<paradigm>.parts/`; a rerun of the same command completes only the
missing ones, and the final tables are streamed from the parts."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import InfantsimError
from ..protocol import Subject
from ..records import atomic_write, load_json, record_tables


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



# ---- resumable runs: one part file per finished subject, merged at the end ----------
# What makes two runs the same run (and so resumable into one folder): everything that
# changes a subject's records. Workers, backend and progress do not.
RUN_KEY = ("paradigm", "infantsim", "seed", "subjects_per_group", "conditions", "ages",
           "timeline", "params", "caps", "inputs")
FLAGS = {"paradigm": "paradigm", "infantsim": "infantsim version", "seed": "--seed",
         "subjects_per_group": "--subjects", "conditions": "--condition", "ages": "--age",
         "caps": "--cap", "inputs": "input files",
         "timeline": "--timeline"}


def run_key(manifest: dict) -> dict:
    return {k: manifest.get(k) for k in RUN_KEY}


def key_hash(key: dict) -> str:
    """The SHA-256 of a run key (the same for keys equal as JSON), which every part
    records: a part of another design is never taken into this run."""
    text = json.dumps(key, default=_jsonable, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _show(v) -> str:
    if isinstance(v, list):
        return ",".join(_show(x) for x in v)
    return f"{v:g}" if isinstance(v, float) else str(v)


def key_difference(old: dict, new: dict) -> str | None:
    """What differs between two runs, in the user's terms (None if they are the same run)."""
    old, new = json.loads(json.dumps(old)), json.loads(json.dumps(new))   # same types
    # an edited file first: a sidecar's goal_prior also changes the params, but the file
    # is what the user changed; a file only one run reads, unless a setting names it
    # (another --set layout)
    other_files, one_run_reads = None, set()
    for k in sorted(RUN_KEY, key=lambda k: k != "inputs"):
        a, b = old.get(k), new.get(k)
        if a == b:
            continue
        if k == "inputs" and isinstance(a or {}, dict) and isinstance(b or {}, dict):
            a, b = a or {}, b or {}
            edited = [f for f in a if f in b and a[f] != b[f]]
            if edited:
                return (f"another content of {edited[0]} (the file changed since that run; "
                        "restore it)")
            one_run_reads = {f for f in {*a, *b} if (f in a) != (f in b)}
            f = next(f for f in dict.fromkeys([*a, *b]) if f in one_run_reads)
            other_files = (f"input file {f}, which this command does not read" if f in a
                           else f"no input file {f} (this command reads it)")
            continue
        if k != "params" or not isinstance(a, dict) or not isinstance(b, dict):
            return f"{FLAGS[k]} {_show(a)} (this command: {FLAGS[k]} {_show(b)})"
        for cond in list(dict.fromkeys([*a, *b])):
            pa, pb = a.get(cond, {}), b.get(cond, {})
            for key in list(dict.fromkeys([*pa, *pb])):
                if pa.get(key) != pb.get(key):
                    va, vb = _show(pa.get(key)), _show(pb.get(key))
                    if va == vb:        # alike when rounded (0.3333333 and 0.333333): in full
                        va, vb = json.dumps(pa.get(key)), json.dumps(pb.get(key))
                    if other_files and not any(isinstance(v, str) and v in one_run_reads
                                               for v in (pa.get(key), pb.get(key))):
                        return other_files
                    return (f"--set {key}={va} in condition {cond} "
                            f"(this command: {key}={vb})")
        return "its parameters"
    return other_files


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


PART_LIMIT = 64 * 2**20       # a part larger than this is not one of ours


def _regular_bytes(path: Path) -> bytes | None:
    """A regular file's bytes (not through a link, at most PART_LIMIT); None otherwise."""
    import stat
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > PART_LIMIT:
            return None
        with open(path, "rb") as f:
            return f.read(PART_LIMIT + 1)
    except OSError:
        return None


def _remove(path: Path) -> None:
    """Remove a file, a link or a folder."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        path.unlink(missing_ok=True)
    else:
        shutil.rmtree(path, ignore_errors=True)


class PartStore:
    """`DIR/<paradigm>.parts/`: `run.json` says which run it belongs to, and each finished
    subject has one part file (its records as JSON, then the SHA-256 of that line),
    written atomically. A part that is truncated, corrupt or from another plan does not
    count as finished, so that subject runs again."""

    def __init__(self, out: Path, name: str):
        self.folder = Path(out) / f"{name}.parts"
        self.key_hash: str | None = None     # this run's key, set by `prepare`

    def path(self, subject: int) -> Path:
        return self.folder / f"subject-{subject:07d}.part"

    def key(self) -> dict | None:
        if self.folder.is_symlink() or (self.folder.exists() and not self.folder.is_dir()):
            raise InfantsimError(f"{self.folder} is not a parts folder; remove it, or add "
                                 "--overwrite to replace it")
        data = _regular_bytes(self.folder / "run.json")
        if data is None:
            return None if not (self.folder / "run.json").exists() else {}
        try:
            key = load_json(data.decode("utf-8"), "run.json")       # depth-limited
        except (InfantsimError, UnicodeDecodeError):
            return {}            # unreadable: treated as a different run
        return key if isinstance(key, dict) else {}

    def prepare(self, key: dict) -> None:
        self.key_hash = key_hash(key)
        self.folder.mkdir(parents=True, exist_ok=True)
        for tmp in self.folder.glob(".*.tmp"):      # left by a killed run
            tmp.unlink(missing_ok=True)
        if self.key() != key:
            atomic_write(self.folder / "run.json", (json.dumps(key, indent=2) + "\n").encode())

    def write(self, subject: Subject, measures: dict, trials: list[dict]) -> None:
        payload = json.dumps({"subject": subject.subject, "seed": subject.seed,
                              "key": self.key_hash, "measures": measures, "trials": trials},
                             default=_jsonable, separators=(",", ":")).encode()
        digest = hashlib.sha256(payload).hexdigest().encode()
        atomic_write(self.path(subject.subject), payload + b"\n" + digest + b"\n")

    def read(self, subject: Subject) -> dict | None:
        """The subject's records, or None if its part is missing, damaged or not its own."""
        return self._examine(subject)[0]

    def _examine(self, subject: Subject) -> tuple[dict | None, str]:
        """(records, "") for a sound part of this run; otherwise (None, why): "damaged", or
        "foreign" for a sound part of another design (run key, subject or seed)."""
        data = _regular_bytes(self.path(subject.subject))
        if data is None:
            return None, "damaged"
        parts = data.split(b"\n")
        if len(parts) != 3 or parts[2] != b"":
            return None, "damaged"
        if hashlib.sha256(parts[0]).hexdigest().encode() != parts[1]:
            return None, "damaged"
        try:
            rec = json.loads(parts[0])
        except (ValueError, RecursionError):     # a crafted part nesting too deeply
            return None, "damaged"
        if not isinstance(rec, dict):
            return None, "damaged"
        if (rec.get("subject") != subject.subject or rec.get("seed") != subject.seed
                or self.key_hash is None or rec.get("key") != self.key_hash):
            return None, "foreign"
        return rec, ""

    def finished(self, subjects: Sequence[Subject]) -> tuple[set[int], int, int]:
        """Subjects whose parts are sound, how many parts were damaged, and how many were
        of another design (both removed, so those subjects run again)."""
        if not self.folder.is_dir():
            return set(), 0, 0
        done, damaged, foreign = set(), 0, 0
        for s in subjects:
            p = self.path(s.subject)
            if not p.exists():
                continue
            rec, why = self._examine(s)
            if rec is None:
                damaged += why == "damaged"
                foreign += why == "foreign"
                _remove(p)
            else:
                done.add(s.subject)
        return done, damaged, foreign

    def count(self) -> int:
        return sum(1 for _ in self.folder.glob("subject-*.part")) if self.folder.is_dir() else 0

    def remove(self) -> None:
        _remove(self.folder)

    def tables(self, subjects: Sequence[Subject], measures: Sequence[str]) -> dict:
        """subjects.csv and trials.csv streamed from the parts (`records.record_tables`)."""
        return record_tables(subjects, self._need, measures)

    def _need(self, s: Subject) -> dict:
        rec = self.read(s)
        if rec is None:
            raise InfantsimError(f"part file for subject {s.subject} in {self.folder} changed "
                                 "during the merge; run the same command again")
        return rec


