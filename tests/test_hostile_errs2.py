"""A hostile user, part errs2: settings, seeds, layouts and bounds. Each bad input is one
line and exit 2 (no traceback, no hang, no huge memory); probabilities within our own
tolerance are renormalised before numpy sees them."""

import json
import resource
import subprocess
import time
from pathlib import Path

import pytest
from helpers import BIN, one_line, refused

SMALL = ["--subjects", "1", "--age", "18", "--workers", "1", "--no-progress"]
PARADIGMS = ("maze_world", "body_babbling", "object_lift", "gaze_following",
             "facial_imitation", "failed_intent")
MAZE = Path(__file__).resolve().parent.parent / "docs" / "tour" / "my_maze.txt"


def run(out, *extra, paradigm="maze_world"):
    return ["run", paradigm, *SMALL, "--out", str(out), *map(str, extra)]


def nothing_in(folder: Path) -> bool:
    return not folder.exists() or not any(folder.iterdir())


def field(side: int, goals: int = 2) -> str:
    """An open side x side layout: start bottom left, goals in other corners."""
    rows = [["."] * side for _ in range(side)]
    rows[-1][0], rows[0][-1] = "S", "1"
    if goals > 1:
        rows[0][0] = "2"
    return "\n".join("".join(r) for r in rows) + "\n"


# ---- probabilities -------------------------------------------------------------------
def test_goal_prior_within_tolerance_is_renormalised(cli, tmp_path):
    # 0.3333333 x 3 sums to 0.9999999: ours accepts it (1e-6), numpy's choice did not
    status, _, err = cli(*run(tmp_path / "a", "--set", "goal_prior=0.3333333,0.3333333,0.3333333"))
    assert status == 0 and "Traceback" not in err, err
    # renormalised, it is the uniform prior: the same infants as exact thirds
    third = repr(1 / 3)
    assert cli(*run(tmp_path / "b", "--set", f"goal_prior={third},{third},{third}"))[0] == 0
    assert (tmp_path / "a" / "maze_world" / "subjects.csv").read_bytes() == \
        (tmp_path / "b" / "maze_world" / "subjects.csv").read_bytes()


def test_a_sidecar_goal_prior_within_tolerance_is_renormalised(cli, tmp_path):
    maze = tmp_path / "m.txt"
    maze.write_text(MAZE.read_text())
    maze.with_suffix(".json").write_text(json.dumps({"goal_prior": [0.4000004, 0.3, 0.2, 0.1]}))
    status, _, err = cli(*run(tmp_path / "o", "--set", f"layout={maze}"))
    assert status == 0 and "Traceback" not in err, err


# ---- seeds ---------------------------------------------------------------------------
@pytest.mark.parametrize("paradigm", PARADIGMS)
def test_demo_seeds_are_checked(cli, tmp_path, paradigm):
    for seed in (-1, 2**63):
        assert "--seed must be a whole number between 0 and" in refused(
            cli, "demo", paradigm, "--seed", seed, "--out", tmp_path / "d.gif")
    assert nothing_in(tmp_path)


def test_replicate_and_run_seeds_are_checked(cli, tmp_path):
    for seed in (-1, 2**63):
        assert "--seed must be" in refused(cli, "replicate", "maze_world", "--seed", seed,
                                           "--quick", "--out", tmp_path / "r")
        assert "--seed must be" in refused(cli, *run(tmp_path / "o", "--seed", seed))
    assert nothing_in(tmp_path / "r") and nothing_in(tmp_path / "o")


def test_stimulus_and_study_seeds_have_an_upper_bound(cli, tmp_path):
    assert "seed: must be between 0 and" in refused(cli, "stimuli", "export", tmp_path / "s",
                                                    "--set", f"seed={2**63}", "--set", "n=1")
    study = tmp_path / "s.toml"
    assert cli("init", study, "--paradigm", "maze_world")[0] == 0
    text = study.read_text()
    assert "seed = 0" in text
    study.write_text(text.replace("seed = 0", f"seed = {2**64}", 1))
    for argv in (("run", study, "--no-progress"), ("power", study, "--n", "2:4:2")):
        assert "[study] seed: expected a whole number 0 to" in refused(cli, *argv)
    assert nothing_in(tmp_path / "s")


# ---- layouts: size, memory and time --------------------------------------------------
def test_a_huge_layout_is_refused_at_once_in_little_memory(tmp_path):
    big = tmp_path / "big.txt"
    big.write_text(field(4000))            # 16 MB, under the 20 MiB file limit
    t = time.monotonic()
    r = subprocess.run([str(BIN), "run", "maze_world", *SMALL, "--set", f"layout={big}",
                        "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=60)
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    assert one_line(r.returncode, r.stderr), r.stderr[-800:]
    assert "16,000,000 cells" in r.stderr and "1,000,000" in r.stderr
    assert time.monotonic() - t < 10 and peak_mb < 1024
    assert nothing_in(tmp_path / "o")


def test_a_layout_over_the_memory_budget_is_refused_with_the_numbers(cli, tmp_path, monkeypatch):
    monkeypatch.setenv("INFANTSIM_MEMORY_MB", "100")
    err = refused(cli, *run(tmp_path / "o", "--set", f"layout={MAZE}"))
    assert "MB of memory per process, more than the budget of 100 MB" in err
    assert "INFANTSIM_MEMORY_MB" in err
    monkeypatch.setenv("INFANTSIM_MEMORY_MB", "lots")
    assert "INFANTSIM_MEMORY_MB must be" in refused(cli, *run(tmp_path / "o"))
    assert nothing_in(tmp_path / "o")


def test_the_default_budget_is_half_the_machine(monkeypatch):
    import os

    from infantsim.budget import memory_budget
    monkeypatch.delenv("INFANTSIM_MEMORY_MB", raising=False)
    half = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    assert memory_budget() == (half, "half this machine's memory; set INFANTSIM_MEMORY_MB "
                                     "to change it")


def test_inverse_planning_is_bounded(cli, tmp_path):
    lay = tmp_path / "f.txt"
    lay.write_text(field(101))             # 10,201 cells: planning would take seconds
    for extra in (["--set", "observer=bip"], ["--condition", "bip"]):
        err = refused(cli, *run(tmp_path / "o", "--set", f"layout={lay}", *extra))
        assert "observer=bip plans on layouts of at most 10,000 cells" in err
    assert nothing_in(tmp_path / "o")


def test_list_states_the_layout_bounds(cli):
    status, out, _ = cli("list", "maze_world")
    assert status == 0 and "at most 10,000 cells" in out and "1 to 100000" in out
    assert "(at most 1,000,000 cells)" in out


# ---- layout errors quote no file content ---------------------------------------------
def test_a_layout_error_does_not_quote_the_file(cli, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:x:0:0:root:/root:/bin/bash\n")
    err = refused(cli, *run(tmp_path / "o", "--set", f"layout={secret}"))
    assert "secret.txt:1:1: not a layout character; use # (wall)" in err
    assert "'r'" not in err and "root" not in err.replace(str(tmp_path), "")


def test_the_docs_example_is_the_real_message(cli, tmp_path):
    readme = (Path(__file__).resolve().parent.parent / "docs" / "paradigms" / "maze_world.md").read_text()
    text = " ".join(readme.split())
    start = text.index("`my_maze.txt:3:3: ")
    shown = text[start + 1:text.index("`", start + 1)]
    lines = MAZE.read_text().splitlines()
    lines[2] = lines[2][:2] + "x" + lines[2][3:]
    maze = tmp_path / "my_maze.txt"
    maze.write_text("\n".join(lines) + "\n")
    err = refused(cli, *run(tmp_path / "o", "--set", f"layout={maze}"))
    assert err.strip().endswith(shown) and "'x'" not in err, (err, shown)


@pytest.mark.parametrize("sidecar", ['{"goal_prior": "topsecret"}', '{"topsecret": 1}',
                                     '{"demos": ["topsecret", 1, 1, 1]}'])
def test_a_sidecar_error_does_not_quote_the_file(cli, tmp_path, sidecar):
    maze = tmp_path / "m.txt"
    maze.write_text(MAZE.read_text())
    maze.with_suffix(".json").write_text(sidecar)
    err = refused(cli, *run(tmp_path / "o", "--set", f"layout={maze}"))
    assert "topsecret" not in err and "layout sidecar" in err


# ---- settings without a sensible bound -----------------------------------------------
@pytest.mark.parametrize("paradigm,key,value", [
    ("object_lift", "epsilon", "1e300"), ("object_lift", "epsilon", "-1e300"),
    ("object_lift", "robot_offset", "1e300,0"), ("maze_world", "max_steps", 1_000_000),
])
def test_settings_that_were_unbounded(cli, tmp_path, paradigm, key, value):
    err = refused(cli, *run(tmp_path / "o", "--set", f"{key}={value}", paradigm=paradigm))
    assert f"--set {key}: must be between" in err
    assert nothing_in(tmp_path / "o")


# the old maxima, which ran for hours: each bound now keeps a subject within minutes
@pytest.mark.parametrize("paradigm,key,value", [
    ("body_babbling", "reference_steps", 10_000_000), ("body_babbling", "babbling_steps", 1_000_000),
    ("body_babbling", "held_out", 1_000_000), ("object_lift", "demos", 1000),
    ("object_lift", "iterations", 10_000), ("object_lift", "push_train", 1000),
    ("object_lift", "push_demos", 10_000), ("maze_world", "experience.watched_actions", 100),
    ("failed_intent", "experience.babbling", 100),
])
def test_count_settings_are_bounded_by_time(cli, tmp_path, paradigm, key, value):
    err = refused(cli, *run(tmp_path / "o", "--set", f"{key}={value}", paradigm=paradigm))
    assert f"--set {key}: must be between" in err
    assert nothing_in(tmp_path / "o")


def test_a_learning_curve_of_too_many_points_is_refused(cli, tmp_path):
    err = refused(cli, *run(tmp_path / "o", "--set", "babbling_steps=100000", "--set",
                            "checkpoint=1", paradigm="body_babbling"))
    assert "100,000 learning-curve points, more than the 2,000" in err
    assert nothing_in(tmp_path / "o")


def test_trajectories_that_may_run_to_the_step_limit_are_bounded(cli, tmp_path):
    err = refused(cli, *run(tmp_path / "o", "--set", "max_steps=100000", "--set",
                            "imitation_trials=1000"))
    assert "3,010 trajectories" in err and "5,000,000 steps" in err
    assert nothing_in(tmp_path / "o")


def test_every_float_setting_has_finite_bounds():
    from infantsim.lab import registry
    from infantsim.protocol import accepts
    for p in registry.paradigms().values():
        for k, st in p.settings.items():
            text = accepts(st.parse)
            if "number" in text and "whole number" not in text:
                assert " to " in text, (p.name, k, text)


# ---- empty names ---------------------------------------------------------------------
def test_an_empty_out_or_timeline_is_refused(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert "--out is empty" in refused(cli, "replicate", "maze_world", "--quick", "--out", "")
    assert "--timeline is empty" in refused(cli, *run(tmp_path / "o", "--timeline", ""))
    assert nothing_in(tmp_path)


# ---- Dask workers --------------------------------------------------------------------
def test_dask_local_workers_are_capped_like_local_ones(cli, tmp_path):
    pytest.importorskip("dask.distributed")
    status, _, err = cli("run", "maze_world", "--subjects", "1", "--age", "18", "--backend",
                         "dask", "--workers", "256", "--no-progress", "--out", tmp_path / "o")
    assert status == 0 and "note: --workers 256 is more than this machine's" in err, err


def test_the_number_of_ages_on_the_command_line_is_bounded(cli, tmp_path):
    ages = [str(a) for a in range(1, 71)]
    err = refused(cli, "run", "maze_world", "--subjects", "1", "--age", *ages,
                  "--out", tmp_path / "o")
    assert "at most 64 ages" in err and not (tmp_path / "o").exists()
