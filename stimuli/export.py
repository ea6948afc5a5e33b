"""`infantsim stimuli export DIR --set ...`: a stimulus set as PNGs with a CSV of their
parameters, for use outside the toolkit.

Keys: `kind` (faces or scenes, default faces), `n` (default 50), `seed` (default 0); for
faces any of `pan`, `tilt`, `eyes_open`, `gesture`, `radius` fixes that parameter (the
others are drawn at random); for scenes `n_objects` (default 2) and `eyes_open`.
"""

from __future__ import annotations

import csv
import dataclasses
import glob
import io
import os
import re
import shutil
import tempfile
from pathlib import Path

import cv2
import numpy as np

from infantsim.errors import InfantsimError
from infantsim.records import current_umask, safe_cell
from infantsim.protocol import MAX_SEED, parse_bool, parse_choice, parse_float, parse_int

from .faces import (GESTURES, SCENE_FACE_XY, gaze_angles, render_face, render_scene, sample_face,
                    sample_objects)

KEYS = {
    "kind": parse_choice("faces", "scenes"), "n": parse_int(1, 100_000), "seed": parse_int(0, MAX_SEED),
    "pan": parse_float(), "tilt": parse_float(), "eyes_open": parse_bool,
    "gesture": parse_choice(*GESTURES), "radius": parse_int(), "n_objects": parse_int(2, 5),
}


def parse_sets(items: list[str]) -> dict:
    out = {"kind": "faces", "n": 50, "seed": 0}
    for item in items:
        if "=" not in item:
            raise InfantsimError(f"--set expects KEY=VALUE, got {item!r}")
        k, v = item.split("=", 1)
        if k not in KEYS:
            raise InfantsimError(f"unknown --set key {k!r} for stimuli; known keys: {', '.join(KEYS)}")
        out[k] = KEYS[k](k, v)
    return out


LOCK = ".infantsim.lock"        # infantsim.lab.lock.NAME: the folder's lock, taken by the CLI
IMAGE = re.compile(r"(face|scene)_\d{5}\.png")


def _earlier_set(folder: Path) -> bool:
    """Whether `folder` holds only an earlier export: its stimuli.csv and the images it lists."""
    try:
        with open(folder / "stimuli.csv", newline="") as f:
            listed = {row["file"] for row in csv.DictReader(f)} | {"stimuli.csv", LOCK}
    except (OSError, KeyError, csv.Error, UnicodeDecodeError):
        return False
    return {p.name for p in folder.iterdir()} <= listed


def remove_stale(folder: Path) -> int:
    """Remove the temporary folders (`.NAME.tmp-*` beside `folder`) that a stopped export
    into `folder` left, when they hold nothing but its images and stimuli.csv; returns how
    many. Call it holding the folder's lock (no other export into it is then under way)."""
    folder = Path(folder)
    n = 0
    for tmp in folder.parent.glob(f".{glob.escape(folder.name)}.tmp-*"):
        try:
            if tmp.is_symlink() or not tmp.is_dir():
                continue
            entries = list(tmp.iterdir())
            if all((IMAGE.fullmatch(e.name) or e.name == "stimuli.csv") and e.is_file()
                   and not e.is_symlink() for e in entries):
                shutil.rmtree(tmp)
                n += 1
        except OSError:
            continue
    return n


def check_target(folder: Path, overwrite: bool) -> None:
    """Refuse a folder that holds files, unless it holds only an earlier set and
    `overwrite` is given (the new set then replaces it)."""
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InfantsimError(f"{folder} is a file; give a folder for the stimulus set")
    if folder.is_dir() and any(p.name != LOCK for p in folder.iterdir()):
        if not overwrite:
            raise InfantsimError(f"{folder} already holds files; choose an empty folder, or add "
                                 "--overwrite to replace an earlier stimulus set there")
        if not _earlier_set(folder):
            raise InfantsimError(f"{folder} holds files that are not a stimulus set; "
                                 "--overwrite replaces only an earlier set; choose another folder")


def export(folder: Path, items: list[str], overwrite: bool = False) -> Path:
    """Write the set into a temporary sibling, then rename it into place (replacing an
    earlier set only with `overwrite`)."""
    check_target(folder, overwrite)
    s = parse_sets(items)
    fixed = {k: s[k] for k in ("pan", "tilt", "eyes_open", "gesture", "radius") if k in s}
    rng = np.random.default_rng(s["seed"])
    sample_face(np.random.default_rng(0), **fixed)          # check the fixed values first
    folder = Path(folder)
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}.tmp-"))
    try:
        rows = []
        for i in range(s["n"]):
            name = f"{s['kind'][:-1]}_{i:05d}.png"
            if s["kind"] == "faces":
                f = sample_face(rng, **fixed)
                img, row = render_face(f, rng), f.to_row()
            else:
                objs = sample_objects(rng, s.get("n_objects", 2))
                target = int(rng.integers(len(objs)))
                pan, tilt = gaze_angles(SCENE_FACE_XY, objs[target])
                f = sample_face(rng, pan=pan, tilt=tilt, gesture="neutral", radius=34,
                                eyes_open=s.get("eyes_open", True))
                f = dataclasses.replace(f, cx=SCENE_FACE_XY[0], cy=SCENE_FACE_XY[1])
                img = render_scene(f, objs, rng)
                row = {**f.to_row(), "target": target + 1,
                       "objects": ";".join(f"{o.x}/{o.y}/{o.size}/{o.colour}" for o in objs)}
            ok, png = cv2.imencode(".png", img)
            (tmp / name).write_bytes(png.tobytes())
            rows.append({"file": name, **row})
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows({k: safe_cell(v) if isinstance(v, str) else v for k, v in r.items()}
                    for r in rows)
        (tmp / "stimuli.csv").write_text(buf.getvalue())
        os.chmod(tmp, 0o777 & ~current_umask())
        old = None
        if folder.exists():                     # empty, or an earlier set (checked above)
            old = Path(tempfile.mkdtemp(dir=folder.parent, prefix=f".{folder.name}.old-"))
            os.replace(folder, old / folder.name)
        os.replace(tmp, folder)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return folder

