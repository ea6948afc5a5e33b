"""A run writes only what it owns (issue 25, data loss 1 and 2): a folder of the user's
that has a paradigm's name, a report of the user's, nested output folders, `stimuli
export` into a folder a run writes, and a study file's `out`."""

import os
import signal
import subprocess
import time
from pathlib import Path

from infantsim.lab.lock import FolderLock
from helpers import BIN, refused

SMALL = ["--subjects", "1", "--age", "18", "--workers", "1", "--no-progress"]


def run(out, *extra):
    return ["run", "maze_world", *SMALL, "--out", str(out), *map(str, extra)]


def ok(cli, *argv):
    status, _, err = cli(*[str(a) for a in argv])
    assert status == 0 and "Traceback" not in err, err
    return err


# ---- a folder of the user's inside --out ---------------------------------------------
def test_a_users_folder_named_like_the_paradigm_survives(cli, tmp_path):
    proj = tmp_path / "proj"
    (proj / "maze_world").mkdir(parents=True)
    (proj / "maze_world" / "notes.txt").write_text("notes\n")
    err = refused(cli, *run(proj))
    assert f"{proj / 'maze_world'} holds files that infantsim did not write" in err
    assert "notes.txt" in err and "--overwrite" in err
    assert (proj / "maze_world" / "notes.txt").read_text() == "notes\n"
    assert not (proj / "report.md").exists() and not (proj / "maze_world.parts").exists()
    # --overwrite writes the results beside the user's file, which stays
    ok(cli, *run(proj, "--overwrite"))
    assert (proj / "maze_world" / "notes.txt").read_text() == "notes\n"
    alone = tmp_path / "alone"
    ok(cli, *run(alone))
    for f in ("subjects.csv", "trials.csv"):
        assert (proj / "maze_world" / f).read_bytes() == (alone / "maze_world" / f).read_bytes()
    ok(cli, "report", proj)                 # the manifest matches what was written


def test_overwrite_removes_only_what_infantsim_wrote(cli, tmp_path):
    out = tmp_path / "o"
    ok(cli, *run(out))
    folder = out / "maze_world"
    (folder / "notes.txt").write_text("mine")
    (folder / "forest_plot.png").write_bytes(b"an old figure")       # a figure infantsim draws
    (folder / "compare").mkdir()
    (folder / "compare" / "cells.csv").write_text("old compare table")
    (folder / "compare" / "mine.csv").write_text("mine")
    ok(cli, *run(out, "--seed", "3", "--overwrite"))
    assert (folder / "notes.txt").read_text() == "mine"
    assert (folder / "compare" / "mine.csv").read_text() == "mine"
    assert not (folder / "compare" / "cells.csv").exists()
    assert not (folder / "forest_plot.png").exists()
    alone = tmp_path / "alone"
    ok(cli, *run(alone, "--seed", "3"))
    assert (folder / "subjects.csv").read_bytes() == (alone / "maze_world" / "subjects.csv").read_bytes()
    assert not [p for p in out.iterdir() if p.name.startswith(".maze_world.")]


def test_a_users_file_under_a_record_name_is_refused_even_with_overwrite(cli, tmp_path):
    folder = tmp_path / "proj" / "maze_world"
    folder.mkdir(parents=True)
    (folder / "subjects.csv").write_text("my infants\n")
    err = refused(cli, *run(tmp_path / "proj", "--overwrite"))
    assert f"{folder / 'subjects.csv'} was not written by infantsim" in err
    assert (folder / "subjects.csv").read_text() == "my infants\n"
    assert [p.name for p in folder.iterdir()] == ["subjects.csv"]


def test_a_file_with_the_paradigms_name_is_refused(cli, tmp_path):
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "maze_world").write_text("a file of the user's")
    for extra in ((), ("--overwrite",)):
        assert "is not a results folder of infantsim" in refused(cli, *run(proj, *extra))
    assert (proj / "maze_world").read_text() == "a file of the user's"


def test_a_users_folder_named_like_the_part_store_is_refused(cli, tmp_path):
    proj = tmp_path / "proj"
    (proj / "maze_world.parts").mkdir(parents=True)
    (proj / "maze_world.parts" / "draft.txt").write_text("draft")
    for extra in ((), ("--overwrite",)):
        assert "not infantsim's parts (draft.txt)" in refused(cli, *run(proj, *extra))
    assert [p.name for p in (proj / "maze_world.parts").iterdir()] == ["draft.txt"]


def test_a_users_report_is_not_overwritten(cli, tmp_path):
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "report.md").write_text("my report")
    err = refused(cli, *run(proj))
    assert f"{proj / 'report.md'} exists, but {proj} holds no infantsim results" in err
    assert (proj / "report.md").read_text() == "my report" and not (proj / "maze_world").exists()
    (proj / "tables").mkdir()
    assert "tables exists" in refused(cli, *run(proj, "--format", "csv", "--overwrite"))
    # in a folder that holds an infantsim run, the report is infantsim's own
    out = tmp_path / "o"
    ok(cli, *run(out))
    ok(cli, *run(out, "--seed", "2", "--overwrite"))


# ---- nested output folders -----------------------------------------------------------
def test_a_results_folder_is_no_output_folder(cli, tmp_path):
    g = tmp_path / "G"
    ok(cli, *run(g))
    before = sorted(p.name for p in (g / "maze_world").iterdir())
    assert "is one paradigm's results folder" in refused(cli, *run(g / "maze_world"))
    assert sorted(p.name for p in (g / "maze_world").iterdir()) == before
    # and the other way round: G/maze_world written first is no paradigm folder of G's
    h = tmp_path / "H"
    ok(cli, *run(h / "maze_world"))
    assert "holds files that infantsim did not write" in refused(cli, *run(h))
    assert (h / "maze_world" / "maze_world" / "subjects.csv").exists()


def test_locks_cover_nested_folders(cli, tmp_path):
    g = tmp_path / "G"
    (g / "maze_world").mkdir(parents=True)
    with FolderLock(g, "infantsim run (this test)"):
        err = refused(cli, *run(g / "maze_world"))
        assert f"is inside {g}, which another run is writing" in err and f"PID {os.getpid()}" in err
        assert not (g / "maze_world" / "maze_world.parts").exists()
    with FolderLock(g / "maze_world", "infantsim run (this test)"):
        err = refused(cli, *run(g))
        assert f"holds {g / 'maze_world'}, which another run is writing" in err
        assert not (g / "maze_world.parts").exists()
    ok(cli, *run(g / "maze_world"))        # neither lock is left held


def test_two_runs_into_g_and_g_maze_world(cli, tmp_path):
    g = tmp_path / "G"
    proc = subprocess.Popen([str(BIN), "run", "maze_world", "--subjects", "40", "--age", "18",
                             "--workers", "1", "--no-progress", "--out", str(g)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        t0 = time.time()
        while not list((g / "maze_world.parts").glob("subject-*.part")) and time.time() - t0 < 60:
            time.sleep(0.05)
        assert "which another run is writing" in refused(cli, *run(g / "maze_world"))
        assert proc.poll() is None
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.communicate(timeout=60)
    assert list((g / "maze_world.parts").glob("subject-*.part"))     # its parts are kept


# ---- stimuli export ------------------------------------------------------------------
def _export(out, n=3000, shell=""):
    return subprocess.Popen(["sh", "-c", f"{shell}exec {BIN} stimuli export {out} --set n={n}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for_tmp(parent, name):
    t0 = time.time()
    while not list(parent.glob(f".{name}.tmp-*")) and time.time() - t0 < 60:
        time.sleep(0.05)
    time.sleep(0.2)


def test_a_run_into_a_folder_being_exported_is_refused(cli, tmp_path):
    x = tmp_path / "X"
    proc = _export(x)
    try:
        _wait_for_tmp(tmp_path, "X")
        assert "is in use by another run (infantsim stimuli export" in refused(cli, *run(x))
        assert not (x / "maze_world.parts").exists()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)


def test_stimuli_export_into_a_folder_a_run_writes_is_refused(cli, tmp_path):
    x = tmp_path / "X"
    x.mkdir()
    with FolderLock(x, "infantsim run (this test)"):
        for extra in ((), ("--overwrite",)):
            err = refused(cli, "stimuli", "export", x, "--set", "n=1", *extra)
            assert "is in use by another run (infantsim run (this test)" in err
    assert [p.name for p in x.iterdir()] == [".infantsim.lock"]
    ok(cli, "stimuli", "export", x, "--set", "n=1")       # a free folder is exported into


def test_stimuli_export_removes_only_its_own_stale_temp_folders(cli, tmp_path):
    ok(cli, "stimuli", "export", tmp_path / "faces", "--set", "n=1")
    stale = tmp_path / ".faces.tmp-k9x2abcd"                 # left by a kill -9
    stale.mkdir()
    (stale / "face_00000.png").write_bytes((tmp_path / "faces" / "face_00000.png").read_bytes())
    (stale / "stimuli.csv").write_text("file\nface_00000.png\n")
    other = tmp_path / ".faces.tmp-mine"
    other.mkdir()
    (other / "thesis.tex").write_text("mine")
    err = ok(cli, "stimuli", "export", tmp_path / "faces", "--set", "n=2", "--overwrite")
    assert "removed 1 unfinished stimulus folder" in err
    assert not stale.exists() and (other / "thesis.tex").read_text() == "mine"
    assert sorted(p.name for p in (tmp_path / "faces").iterdir()) == \
        ["face_00000.png", "face_00001.png", "stimuli.csv"]


def test_stimuli_export_stops_on_sighup_and_leaves_nothing(tmp_path):
    out = tmp_path / "faces"
    proc = _export(out)
    _wait_for_tmp(tmp_path, "faces")
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, (proc.returncode, err[-500:])
    assert [x for x in err.splitlines() if x] == ["infantsim: stopped; nothing was written"]
    assert not list(tmp_path.glob(".faces.*")) and not out.exists()
    # under nohup (SIGHUP ignored) a hangup does not stop it
    out = tmp_path / "nohup"
    proc = _export(out, n=200, shell="trap '' HUP; ")
    _wait_for_tmp(tmp_path, "nohup")
    proc.send_signal(signal.SIGHUP)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err[-500:]
    assert len(list(out.glob("face_*.png"))) == 200


# ---- a study file's out --------------------------------------------------------------
def _study(folder: Path, out: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "study.toml"
    path.write_text(f'[study]\nparadigm = "maze_world"\nout = "{out}"\n\n'
                    "[design]\nages_months = [18.0]\nn_per_cell = 1\n")
    return path


def test_a_studys_out_is_relative_to_the_study_file(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    study = _study(tmp_path / "sub", "results")
    ok(cli, "run", study.relative_to(tmp_path), "--workers", "1", "--no-progress")
    assert (tmp_path / "sub" / "results" / "maze_world" / "subjects.csv").exists()
    assert not (tmp_path / "results").exists()


def test_a_studys_out_may_not_leave_its_folder(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for bad in ("../../x", "../x", str(tmp_path / "elsewhere"), "results/../../x"):
        study = _study(tmp_path / "a" / "b", bad)
        err = refused(cli, "run", study, "--workers", "1", "--no-progress")
        assert "is outside the study file's folder" in err and "--out" in err
    assert "out is empty" in refused(cli, "run", _study(tmp_path / "a" / "b", " "))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a"]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["b"]
    # --out on the command line chooses the folder (and wins over the study's out)
    ok(cli, "run", study, "--workers", "1", "--no-progress", "--out", tmp_path / "chosen")
    assert (tmp_path / "chosen" / "maze_world" / "subjects.csv").exists()


# ---- every writer ---------------------------------------------------------------------
def test_every_writer_takes_the_folders_lock(cli, tmp_path):
    out = tmp_path / "o"
    ok(cli, *run(out))
    data = tmp_path / "infants.csv"
    data.write_text("subject,condition,age_months,imitation_success\n1,standard,18,1\n"
                    "2,standard,18,0\n")
    study = _study(tmp_path / "s", "results")
    writers = (["report", out], ["report", out, "--format", "csv"],
               ["compare", out / "maze_world", "--data", data],
               ["replicate", "maze_world", "--quick", "--out", out / "figures"],
               ["power", study, "--n", "2:2:1", "--replications", "1", "--population", "20",
                "--out", out / "power"])
    with FolderLock(out, "infantsim run (this test)"):
        for argv in writers:
            assert "another run" in refused(cli, *argv), argv
    assert not (out / "tables").exists() and not (out / "maze_world" / "compare" / "cells.csv").exists()
    assert not list((out / "figures").glob("*.png")) and not (out / "power" / "power.csv").exists()
    ok(cli, "report", out)                  # its lock is released when it ends
    ok(cli, "report", out)
