"""A hostile user: every bad input is one line and exit 2, no traceback, and nothing is
left behind where no work started; interrupted, concurrent and edited runs stay sound."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from infantsim.lab.cli import main
from helpers import BIN, one_line, refused

SMALL = ["--subjects", "2", "--age", "18", "--workers", "1", "--no-progress"]


def run(out, *extra):
    return ["run", "maze_world", *SMALL, "--out", str(out), *map(str, extra)]


def no_parts(out: Path):
    return not (out / "maze_world.parts").exists() and not (out / "maze_world").exists()


# ---- names, sizes and counts ---------------------------------------------------------
def test_names_too_long_for_the_file_system(cli, tmp_path):
    long = "x" * 300
    assert "too long" in refused(cli, *run(tmp_path / "o", "--set", f"layout={long}.txt"))
    assert "too long" in refused(cli, *run(tmp_path / long))
    assert "too long" in refused(cli, "stimuli", "export", tmp_path / long, "--set", "n=1")
    assert no_parts(tmp_path / "o")


@pytest.mark.parametrize("key,value", [
    ("goal_observations", 10**12), ("intent_trials", 10**12), ("babbling_steps", 10**12),
    ("imitation_trials", 10**12), ("demos", f"{10**12},1,1"), ("max_steps", 10**12),
])
def test_maze_counts_are_bounded(cli, tmp_path, key, value):
    extra = ["--set", "protocol=paper"] if key in ("goal_observations", "babbling_steps",
                                                          "demos") else []
    err = refused(cli, *run(tmp_path / "o", "--set", f"{key}={value}", *extra))
    assert "between" in err
    assert no_parts(tmp_path / "o")


@pytest.mark.parametrize("paradigm,key", [
    ("body_babbling", "babbling_steps"), ("body_babbling", "held_out"),
    ("body_babbling", "reference_steps"), ("body_babbling", "checkpoint"),
    ("facial_imitation", "model_steps"), ("facial_imitation", "response_steps"),
    ("object_lift", "demos"), ("object_lift", "iterations"), ("object_lift", "push_train"),
    ("object_lift", "push_demos"), ("failed_intent", "familiar_acts"),
])
def test_every_count_setting_has_a_maximum(cli, tmp_path, paradigm, key):
    err = refused(cli, "run", paradigm, "--subjects", "1", "--set", f"{key}={10**12}",
                  "--out", tmp_path / "o")
    assert "between" in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_every_whole_number_setting_shows_its_maximum():
    from infantsim.lab import registry
    from infantsim.protocol import accepts
    for p in registry.paradigms().values():
        for k, st in p.settings.items():
            text = accepts(st.parse)
            if "whole number" in text:
                assert " to " in text, (p.name, k, text)


def test_subjects_and_workers_have_limits(cli, tmp_path, capsys):
    assert "100,000" in refused(cli, "run", "maze_world", "--subjects", 10**12, "--out", tmp_path / "o")
    assert "256" in refused(cli, "run", "maze_world", "--workers", 1000, "--out", tmp_path / "o")
    from infantsim.lab.runner import default_workers
    more = min(default_workers() + 1, 256)
    status, _, err = cli("run", "maze_world", "--subjects", "1", "--age", "18", "--workers", more,
                         "--no-progress", "--out", tmp_path / "o")
    assert status == 0 and f"note: --workers {more} is more than this machine's" in err


def test_duplicates_and_an_empty_out_are_refused(cli, tmp_path):
    assert "--age 18 is given twice" in refused(cli, "run", "maze_world", "--age", "18", "18",
                                                "--out", tmp_path / "o")
    assert "given twice" in refused(cli, "run", "maze_world", "--condition", "standard",
                                    "standard", "--out", tmp_path / "o")
    assert "--out is empty" in refused(cli, "run", "maze_world", "--out", "")
    assert no_parts(tmp_path / "o")


# ---- input files ---------------------------------------------------------------------
@pytest.fixture
def maze(tmp_path):
    src = Path(__file__).resolve().parent.parent / "docs" / "tour" / "my_maze.txt"
    (tmp_path / "m.txt").write_text(src.read_text())
    return tmp_path / "m.txt"


@pytest.mark.parametrize("sidecar,words", [
    ('{"goal_prior":"abc"}', "goal_prior must be a list of 4"),
    ("[1,2]", "expected an object"),
    ('{"demos":["a"]}', "demos must be a list of 4 whole numbers"),
    ('{"demos":[-5, 1, 1, 1]}', "demos must be a list of 4 whole numbers"),
    ('{"colour": 1}', "an unknown field (not quoted"),
    ("{not json", "is not valid JSON"),
])
def test_sidecar_is_checked_field_by_field(cli, tmp_path, maze, sidecar, words):
    maze.with_suffix(".json").write_text(sidecar)
    assert words in refused(cli, *run(tmp_path / "o", "--set", f"layout={maze}"))
    assert no_parts(tmp_path / "o")


def test_only_regular_files_are_read(cli, tmp_path, maze):
    maze.with_suffix(".json").mkdir()
    assert "not a regular file" in refused(cli, *run(tmp_path / "o", "--set", f"layout={maze}"))
    maze.with_suffix(".json").rmdir()
    os.symlink("/dev/zero", maze.with_suffix(".json"))
    assert "not a regular file" in refused(cli, *run(tmp_path / "o", "--set", f"layout={maze}"))
    os.symlink("/dev/zero", tmp_path / "zero.txt")
    assert "not a regular file" in refused(cli, *run(tmp_path / "o", "--set",
                                                     f"layout={tmp_path / 'zero.txt'}"))
    big = tmp_path / "big.txt"
    big.write_text("#" * (21 * 2**20))
    assert "more than the" in refused(cli, *run(tmp_path / "o", "--set", f"layout={big}"))
    assert no_parts(tmp_path / "o")


def test_a_goal_beyond_max_steps_is_warned_about(cli, tmp_path):
    corridor = tmp_path / "corridor.txt"
    corridor.write_text("#" * 302 + "\n#S" + "." * 298 + "1#\n" + "#" * 302 + "\n")
    status, _, err = cli(*run(tmp_path / "o", "--set", f"layout={corridor}", "--set",
                              "max_steps=50", "--age", "0"))
    assert "infantsim: warning: goal 1 of layout" in err and "299 steps" in err


def test_a_layout_edited_before_the_resume_is_refused_by_name(cli, tmp_path, maze, monkeypatch):
    out = tmp_path / "o"
    assert _parts_with_one_done(cli, out, monkeypatch, "--set", f"layout={maze}").is_dir()
    maze.write_text(maze.read_text().replace("#1......#", "#1...#..#"))
    err = refused(cli, *run(out, "--set", f"layout={maze}"))
    assert str(maze) in err and "changed" in err


# ---- results and parts folders -------------------------------------------------------
@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("done")
    assert main(run(out)) == 0
    return out


def _edit(folder: Path, change):
    import hashlib
    change(folder)
    m = json.loads((folder / "manifest.json").read_text())
    if isinstance(m.get("files"), dict):
        for f in m["files"]:
            m["files"][f] = hashlib.sha256((folder / f).read_bytes()).hexdigest()
    (folder / "manifest.json").write_text(json.dumps(m))


def test_report_on_edited_tables(cli, tmp_path, done):
    import shutil

    def text_in_a_measure(d):
        rows = (d / "subjects.csv").read_text().splitlines()
        i = rows[0].split(",").index("intent_accuracy")
        cells = rows[1].split(",")
        cells[i] = "abc"
        rows[1] = ",".join(cells)
        (d / "subjects.csv").write_text("\n".join(rows) + "\n")

    def manifest_field(key, value):
        def change(d):
            m = json.loads((d / "manifest.json").read_text())
            m[key] = value
            (d / "manifest.json").write_text(json.dumps(m))
        return change
    for i, (change, words) in enumerate(((text_in_a_measure, "is not a number"),
                                         (manifest_field("design", {}), "lacks its files or its design"),
                                         (manifest_field("files", []), "lacks its files or its design"))):
        copy = tmp_path / f"case{i}"
        shutil.copytree(done, copy)
        _edit(copy / "maze_world", change)
        assert words in refused(cli, "report", copy)
    assert "no results" in refused(cli, "report", tmp_path / "nothing")


def _parts_with_one_done(cli, out, monkeypatch, *extra):
    """A run stopped (Ctrl-C) after its first subject: its parts folder."""
    from infantsim.lab import runner
    real = runner.run_one
    calls = {"n": 0}

    def stop_after_one(s):
        calls["n"] += 1
        if calls["n"] > 1:
            raise KeyboardInterrupt
        return real(s)
    monkeypatch.setattr(runner, "run_one", stop_after_one)
    assert cli(*run(out, *extra))[0] == 130
    monkeypatch.setattr(runner, "run_one", real)
    return out / "maze_world.parts"


def test_damaged_part_files_are_rerun_whatever_they_are(cli, tmp_path, monkeypatch, done):
    for kind in ("folder", "link to /dev/zero"):
        out = tmp_path / kind.replace(" ", "_").replace("/", "")
        parts = _parts_with_one_done(cli, out, monkeypatch)
        part = next(parts.glob("subject-*.part"))
        part.unlink()
        part.mkdir() if kind == "folder" else os.symlink("/dev/zero", part)
        status, _, err = cli(*run(out))
        assert status == 0 and "Traceback" not in err, (kind, err)
        assert (out / "maze_world" / "subjects.csv").read_bytes() == \
            (done / "maze_world" / "subjects.csv").read_bytes()


def test_a_parts_path_that_is_a_file(cli, tmp_path, done):
    out = tmp_path / "o"
    out.mkdir()
    (out / "maze_world.parts").write_text("not parts")
    assert "is not a parts folder" in refused(cli, *run(out))
    status, _, err = cli(*run(out, "--overwrite"))
    assert status == 0 and "Traceback" not in err
    assert (out / "maze_world" / "subjects.csv").read_bytes() == \
        (done / "maze_world" / "subjects.csv").read_bytes()


def test_stimuli_export_onto_a_file(cli, tmp_path):
    (tmp_path / "f").write_text("x")
    assert "is a file" in refused(cli, "stimuli", "export", tmp_path / "f", "--set", "n=1")


# ---- the disk fills ------------------------------------------------------------------
def test_a_full_disk_is_one_line_and_the_parts_are_kept(tmp_path):
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)],
                       capture_output=True)
    if r.returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root): " + r.stderr.decode()[:80])
    try:
        cmd = [str(BIN), "run", "maze_world", "--subjects", "60", "--age", "18", "--workers", "1",
               "--no-progress", "--out", str(mnt / "o")]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr[-800:]
        assert "no space left" in r.stderr
        kept = list((mnt / "o" / "maze_world.parts").glob("subject-*.part"))
        assert kept, "the finished subjects are kept"
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


# ---- signals and concurrency ---------------------------------------------------------
def _start(out, n=40, workers=2):
    return subprocess.Popen([str(BIN), "run", "maze_world", "--subjects", str(n), "--age", "18",
                             "--workers", str(workers), "--no-progress", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _wait_for_parts(out, k=2, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if len(list((out / "maze_world.parts").glob("subject-*.part"))) >= k:
            return
        time.sleep(0.05)
    raise AssertionError("no parts appeared")


def _sigterm_to_the_group(tmp_path, tries):
    for i in range(tries):
        out = tmp_path / f"t{i}"
        proc = _start(out)
        _wait_for_parts(out)
        os.killpg(proc.pid, signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and "Traceback" not in err, err[-1000:]
        assert [x for x in err.splitlines() if x].pop().startswith("infantsim: stopped; ")


def test_sigterm_to_the_process_group_stops_without_a_traceback(tmp_path):
    _sigterm_to_the_group(tmp_path, 2)


@pytest.mark.slow
def test_sigterm_to_the_process_group_ten_times(tmp_path):
    _sigterm_to_the_group(tmp_path, 10)


def test_a_held_folder_is_refused_naming_its_holder_and_a_stale_lock_is_taken_over(tmp_path):
    from infantsim.lab.lock import FolderLock
    out = tmp_path / "o"
    out.mkdir()
    cmd = [str(BIN), "run", "maze_world", "--subjects", "2", "--age", "18", "--workers", "1",
           "--no-progress", "--out", str(out)]
    with FolderLock(out, "infantsim run (this test)"):
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert one_line(r.returncode, r.stderr), r.stderr
        assert f"PID {os.getpid()}" in r.stderr and not (out / "maze_world.parts").exists()
    # a lock file left by a killed run (its flock died with it) does not block
    (out / ".infantsim.lock").write_text(json.dumps({"pid": 999999, "host": "gone"}))
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.slow
def test_two_runs_into_one_folder_and_a_stale_lock(tmp_path):
    out = tmp_path / "o"
    first = _start(out, n=300)
    _wait_for_parts(out, 1)
    second = subprocess.run([str(BIN), "run", "maze_world", "--subjects", "300", "--age", "18",
                             "--workers", "2", "--no-progress", "--out", str(out)],
                            capture_output=True, text=True, timeout=60)
    assert one_line(second.returncode, second.stderr), second.stderr
    assert "is in use by another run" in second.stderr and f"PID {first.pid}" in second.stderr
    first.communicate(timeout=300)
    assert first.returncode == 0
    alone = tmp_path / "alone"
    assert main(["run", "maze_world", "--subjects", "300", "--age", "18", "--workers", "2",
                 "--no-progress", "--out", str(alone)]) == 0
    for table in ("subjects.csv", "trials.csv"):
        assert (out / "maze_world" / table).read_bytes() == (alone / "maze_world" / table).read_bytes()
    # kill -9 leaves the lock file behind, but not its lock
    killed = tmp_path / "k"
    proc = _start(killed, n=300)
    _wait_for_parts(killed, 1)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=60)
    assert (killed / ".infantsim.lock").exists()
    assert main(["run", "maze_world", "--subjects", "300", "--age", "18", "--workers", "2",
                 "--no-progress", "--out", str(killed)]) == 0
    assert (killed / "maze_world" / "subjects.csv").read_bytes() == \
        (alone / "maze_world" / "subjects.csv").read_bytes()


def test_stimuli_export_interrupted_in_the_background_leaves_nothing(tmp_path):
    out = tmp_path / "faces"
    # a background job: the shell leaves SIGINT ignored; the export must still stop
    proc = subprocess.Popen(["sh", "-c", f"trap '' INT; exec {BIN} stimuli export {out} --set n=3000"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not list(tmp_path.glob(".faces.tmp-*")) and time.time() - t0 < 60:
        time.sleep(0.05)
    time.sleep(0.3)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err[-500:]
    assert not list(tmp_path.glob(".faces.*")) and not out.exists()
