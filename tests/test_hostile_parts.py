"""A part carries its design, and every input is hashed: a resume never mixes a part of
another design, or a layout (whatever its name) or sidecar edited between kill and resume,
into one table."""

import json
import shutil
from pathlib import Path

import pytest
from helpers import refused

MAZE = Path(__file__).resolve().parent.parent / "docs" / "tour" / "my_maze.txt"
BASE = ["run", "maze_world", "--subjects", "4", "--workers", "1", "--no-progress"]


def stopped(cli, monkeypatch, argv, after: int) -> Path:
    """Run in-process and stop it (as Ctrl-C would) after `after` subjects: its parts."""
    from infantsim.lab import runner
    real, calls = runner.run_one, {"n": 0}

    def stop(s):
        calls["n"] += 1
        if calls["n"] > after:
            raise KeyboardInterrupt
        return real(s)
    monkeypatch.setattr(runner, "run_one", stop)
    status, _, err = cli(*argv)
    monkeypatch.setattr(runner, "run_one", real)
    assert status == 130, err
    out = Path(argv[argv.index("--out") + 1])
    return out / "maze_world.parts"


def same_tables(a: Path, b: Path) -> bool:
    return all((a / "maze_world" / f).read_bytes() == (b / "maze_world" / f).read_bytes()
               for f in ("subjects.csv", "trials.csv"))


@pytest.mark.parametrize("other", [["--condition", "states_only", "--age", "18"],
                                   ["--age", "12"]], ids=["condition", "ages"])
def test_a_foreign_part_is_rerun_never_mixed(cli, tmp_path, monkeypatch, other):
    ours = [*BASE, "--age", "18"]
    assert cli(*ours, "--out", tmp_path / "ref")[0] == 0
    manifest = json.loads((tmp_path / "ref/maze_world/manifest.json").read_text())
    assert "inputs" not in manifest                 # the built-in layout is no user file
    theirs = stopped(cli, monkeypatch, [*BASE, *other, "--out", tmp_path / "theirs"], 3)
    parts = stopped(cli, monkeypatch, [*ours, "--out", tmp_path / "o"], 1)
    rec = json.loads((parts / "subject-0000001.part").read_bytes().split(b"\n")[0])
    for k in (2, 3):                                # same subject numbers and seeds
        name = f"subject-{k:07d}.part"
        shutil.copy(theirs / name, parts / name)
    status, _, err = cli(*ours, "--out", tmp_path / "o")
    assert status == 0, err
    assert same_tables(tmp_path / "o", tmp_path / "ref")
    assert "ignored 2 part file(s) of another design" in err, err
    assert "1 of 4 subjects are already done" in err
    assert len(rec.get("key", "")) == 64            # each part holds its run key's hash


def test_parts_without_run_json_are_refused(cli, tmp_path, monkeypatch):
    ours = [*BASE, "--age", "18"]
    assert cli(*ours, "--out", tmp_path / "ref")[0] == 0
    parts = stopped(cli, monkeypatch, [*ours, "--out", tmp_path / "o"], 2)
    (parts / "run.json").unlink()
    for extra in (["--seed", "1"], []):             # another design, and the same command
        err = refused(cli, *ours, *extra, "--out", tmp_path / "o")
        assert "no run.json" in err and "--overwrite" in err and "--out" in err
    assert len(list(parts.glob("subject-*.part"))) == 2      # refused: nothing touched
    status, _, err = cli(*ours, "--out", tmp_path / "o", "--overwrite")
    assert status == 0, err
    assert same_tables(tmp_path / "o", tmp_path / "ref")


@pytest.mark.parametrize("name", ["mymaze", "M.TXT"])
def test_a_layout_of_any_name_edited_between_kill_and_resume(cli, tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text(MAZE.read_text())
    ours = [*BASE, "--age", "18", "--set", f"layout={name}"]
    assert cli(*ours, "--out", "ref")[0] == 0
    inputs = json.loads((tmp_path / "ref/maze_world/manifest.json").read_text())["inputs"]
    assert list(inputs) == [name] and len(inputs[name]) == 64
    stopped(cli, monkeypatch, [*ours, "--out", "o"], 1)
    original = (tmp_path / name).read_text()
    (tmp_path / name).write_text(original.replace("#1......#", "#1...#..#"))
    err = refused(cli, *ours, "--out", "o")
    assert f"another content of {name}" in err and "--set" not in err
    (tmp_path / name).write_text(original)          # restored: the resume completes
    status, _, err = cli(*ours, "--out", "o")
    assert status == 0 and "1 of 4 subjects are already done" in err, err
    assert same_tables(tmp_path / "o", tmp_path / "ref")


@pytest.mark.parametrize("name", ["m.txt", "M.TXT"])
def test_a_sidecar_edited_between_kill_and_resume_is_refused_by_its_name(cli, tmp_path,
                                                                         monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text(MAZE.read_text())
    side = (tmp_path / name).with_suffix(".json")
    side.write_text('{"goal_prior": [0.4, 0.2, 0.2, 0.2]}')
    ours = [*BASE, "--age", "18", "--set", f"layout={name}"]
    stopped(cli, monkeypatch, [*ours, "--out", "o"], 1)
    key = json.loads((tmp_path / "o/maze_world.parts/run.json").read_text())
    assert key["params"]["standard"]["goal_prior"] == [0.4, 0.2, 0.2, 0.2]   # read, any case
    assert side.name in key["inputs"]
    side.write_text('{"goal_prior": [0.25, 0.25, 0.25, 0.25]}')
    err = refused(cli, *ours, "--out", "o")
    assert f"another content of {side.name}" in err and "--set goal_prior" not in err, err
    side.unlink()                                   # removed: named too
    err = refused(cli, *ours, "--out", "o")
    assert f"input file {side.name}, which this command does not read" in err, err
    # another layout is named as the setting that changed
    (tmp_path / "other.txt").write_text(MAZE.read_text())
    err = refused(cli, *BASE, "--age", "18", "--set", "layout=other.txt", "--out", "o")
    assert f"--set layout={name} in condition standard" in err, err


def test_values_alike_when_rounded_are_shown_in_full(cli, tmp_path):
    base = ["run", "maze_world", "--subjects", "1", "--age", "18", "--workers", "1",
            "--no-progress", "--out", tmp_path / "o"]
    assert cli(*base, "--set", "goal_prior=0.3333333,0.3333333,0.3333334")[0] == 0
    err = refused(cli, *base, "--set", "goal_prior=0.33333331,0.33333331,0.33333338")
    assert "0.33333331" in err and "0.3333334" in err
