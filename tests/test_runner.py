"""Batches at scale: the same bytes on every backend, resuming, interrupts, damaged parts."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from infantsim.lab import registry

EXE = str(Path(sys.executable).parent / "infantsim")
# the cheapest batch that still gives every worker several subjects: 2 groups x 2
SMALL = {name: ["--subjects", "2", "--age", str(registry.get(name).default_ages[0]),
                "--condition", *list(registry.get(name).default_conditions)[:2]]
         for name in registry.paradigms()}
CHEAP = {"object_lift": ["demos=8", "iterations=8", "push_train=2", "push_demos=4"],
         "failed_intent": ["experience.watched_actions=0.2", "experience.object_play=0.2"],
         "body_babbling": ["reference_steps=4000", "babbling_steps=300", "held_out=200"]}
for name, sets in CHEAP.items():
    for item in sets:
        SMALL[name] += ["--set", item]
SMALL["failed_intent"].append("--no-accounts")   # the accounts' runs: maze and gaze here


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("dask.distributed")
    import logging
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.ERROR)
    yield cluster.scheduler_address
    cluster.close()


@pytest.mark.parametrize("name", sorted(SMALL))
def test_every_backend_gives_the_same_bytes(cli, tmp_path, dask_cluster, name):
    runs = {"w1": ["--workers", "1"], "w2": ["--workers", "2"],
            "dask": ["--backend", "dask", "--scheduler", dask_cluster]}
    for label, extra in runs.items():
        status, _, err = cli("run", name, "--out", tmp_path / label, "--seed", "11",
                             "--no-progress", *SMALL[name], *extra)
        assert status == 0, err
    for fname in ("subjects.csv", "trials.csv"):
        ref = (tmp_path / "w1" / name / fname).read_bytes()
        for label in ("w2", "dask"):
            assert (tmp_path / label / name / fname).read_bytes() == ref, (label, fname)


def test_dask_local_cluster_by_default(cli, tmp_path):
    pytest.importorskip("dask.distributed")
    args = ["run", "maze_world", "--subjects", "6", "--age", "18", "--no-progress"]
    assert cli(*args, "--out", tmp_path / "a", "--workers", "2")[0] == 0
    status, _, err = cli(*args, "--out", tmp_path / "b", "--backend", "dask", "--workers", "2")
    assert status == 0, err
    assert ((tmp_path / "a/maze_world/subjects.csv").read_bytes()
            == (tmp_path / "b/maze_world/subjects.csv").read_bytes())


def test_missing_dask_is_a_clear_error(cli, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)      # as if not installed
    status, _, err = cli("run", "maze_world", "--backend", "dask", "--out", tmp_path)
    assert status == 2 and "pip install 'infantsim[dask]'" in err and err.count("\n") == 1
    status, _, err = cli("run", "maze_world", "--scheduler", "tcp://x:1", "--out", tmp_path)
    assert status == 2 and "--scheduler needs --backend dask" in err


# ---- several paradigms in one run ----------------------------------------------------
TWO = ["run", "gaze_following", "maze_world", "--age", "12", "--seed", "3", "--no-progress",
       "--set", "maze_world.development=maturation", "--set", "maze_world.protocol=paper"]
TWO_ALONE = [*TWO, "--no-accounts"]     # the two runs only: the other accounts' are not stopped


def test_paradigms_sharing_the_pool_write_what_they_write_one_by_one(cli, tmp_path):
    # 2 workers: one pool for both, the first merged and summarised while the second runs
    got = {}
    for workers in ("1", "2"):
        status, out, err = cli(*TWO, "--subjects", "3", "--workers", workers,
                               "--out", tmp_path / workers)
        assert status == 0, err
        got[workers] = out, err.replace(str(tmp_path / workers), "OUT")
    assert got["1"] == got["2"]                             # the same summaries, in order
    assert got["2"][0].index("gaze_following") < got["2"][0].index("maze_world")
    for name in ("gaze_following", "maze_world"):
        for fname in ("subjects.csv", "trials.csv"):
            assert ((tmp_path / "1" / name / fname).read_bytes()
                    == (tmp_path / "2" / name / fname).read_bytes())
    assert (tmp_path / "1/report.md").read_bytes() == (tmp_path / "2/report.md").read_bytes()


def test_a_run_of_two_paradigms_stopped_in_the_second_resumes(cli, tmp_path):
    ref = tmp_path / "ref"
    assert cli(*TWO_ALONE, "--subjects", "30", "--workers", "2", "--out", ref)[0] == 0
    out = tmp_path / "stopped"
    proc = subprocess.Popen([EXE, *TWO_ALONE, "--subjects", "30", "--workers", "2", "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    parts, deadline = out / "maze_world.parts", time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if parts.is_dir() and len(list(parts.glob("subject-*.part"))) >= 20:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the run finished before it could be stopped"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err
    line = [x for x in err.splitlines() if x].pop()
    assert line.startswith("infantsim: stopped; ") and "maze_world subjects are saved" in line
    assert "gaze_following subjects" not in line            # merged before the stop
    assert (out / "gaze_following" / "subjects.csv").exists()
    assert not (out / "gaze_following.parts").exists() and not (out / "maze_world").exists()
    status, _, err = cli(*TWO_ALONE, "--subjects", "30", "--workers", "2", "--out", out)
    assert status == 0, err
    assert "gaze_following: all 120 subjects are already in" in err
    for name in ("gaze_following", "maze_world"):
        for fname in ("subjects.csv", "trials.csv"):
            assert (out / name / fname).read_bytes() == (ref / name / fname).read_bytes()


def test_a_paradigm_that_cannot_start_leaves_no_parts_of_the_others(cli, tmp_path, monkeypatch):
    import errno

    from infantsim.lab import parts
    real = parts.PartStore.prepare

    def prepare(self, key):
        if self.folder.name == "maze_world.parts":
            raise OSError(errno.ENOSPC, "No space left on device", str(self.folder))
        real(self, key)
    monkeypatch.setattr(parts.PartStore, "prepare", prepare)
    status, _, err = cli(*TWO, "--subjects", "2", "--workers", "2", "--out", tmp_path)
    assert status == 2 and err.count("\n") == 1 and "no space left" in err
    assert not (tmp_path / "gaze_following.parts").exists()


# ---- resuming ----------------------------------------------------------------------
# the paper's protocol keeps subjects quick: these tests are about stopping
N = 120
ARGS = ["run", "maze_world", "--subjects", str(N), "--age", "18", "--seed", "4",
        "--workers", "2", "--no-progress", "--set", "development=maturation",
        "--set", "protocol=paper"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted N-subject maze batch."""
    out = tmp_path_factory.mktemp("ref")
    r = subprocess.run([EXE, *ARGS, "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out / "maze_world"


def _start_and_stop(out: Path, sig: int, after: int = 30):
    """Start the batch, send `sig` once `after` subjects are saved; returns the process."""
    proc = subprocess.Popen([EXE, *ARGS, "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    parts = out / "maze_world.parts"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if parts.is_dir() and len(list(parts.glob("subject-*.part"))) >= after:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the batch finished before it could be stopped"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    return proc, err


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT, signal.SIGTERM],
                         ids=["kill-9", "SIGINT", "SIGTERM"])
def test_stopped_batch_resumes_to_the_same_bytes(tmp_path, reference, sig):
    proc, err = _start_and_stop(tmp_path, sig)
    saved = len(list((tmp_path / "maze_world.parts").glob("subject-*.part")))
    assert 30 <= saved < N
    assert not (tmp_path / "maze_world").exists()              # nothing half-written
    if sig != signal.SIGKILL:
        assert proc.returncode == 130
        assert "Traceback" not in err and err.count("\n") == 1
        assert "run the same command again" in err and f"{saved} of {N}" in err
    r = subprocess.run([EXE, *ARGS, "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"{saved} of {N} subjects are already done" in r.stderr
    subj = (tmp_path / "maze_world" / "subjects.csv").read_text().splitlines()
    numbers = [int(line.split(",")[0]) for line in subj[1:]]
    assert numbers == list(range(1, N + 1))                    # all, each exactly once
    for fname in ("subjects.csv", "trials.csv"):
        assert (tmp_path / "maze_world" / fname).read_bytes() == (reference / fname).read_bytes()
    assert not (tmp_path / "maze_world.parts").exists()
    time.sleep(1.0)                    # orphaned workers (kill -9) notice and leave
    ps = subprocess.run(["ps", "-eo", "args"], capture_output=True, text=True).stdout
    assert str(tmp_path) not in ps


def _interrupted(cli, out, monkeypatch, after: int, extra=()):
    """Run in-process and stop it (as Ctrl-C would) after `after` subjects."""
    import infantsim.lab.runner as runner
    real = runner.execute

    def stops(*a, **k):
        for i, item in enumerate(real(*a, **k)):
            if i == after:
                raise KeyboardInterrupt
            yield item
    monkeypatch.setattr(runner, "execute", stops)
    status, _, err = cli("run", "maze_world", "--subjects", "10", "--age", "18", "--workers",
                         "1", "--no-progress", "--out", out, *extra)
    monkeypatch.setattr(runner, "execute", real)
    return status, err


def test_damaged_parts_are_detected_and_rerun(cli, tmp_path, monkeypatch):
    args = ["run", "maze_world", "--subjects", "10", "--age", "18", "--workers", "1",
            "--no-progress"]
    assert cli(*args, "--out", tmp_path / "ref")[0] == 0
    status, err = _interrupted(cli, tmp_path / "cut", monkeypatch, after=6)
    assert status == 130 and "6 of 10" in err
    status, _, err = cli("report", tmp_path / "cut")
    assert status == 2 and "holds an unfinished run" in err
    parts = tmp_path / "cut" / "maze_world.parts"
    a, b, c = sorted(parts.glob("subject-*.part"))[:3]
    a.write_bytes(a.read_bytes()[:40])                          # truncated
    data = bytearray(b.read_bytes())
    data[20] ^= 1                                               # one flipped bit
    b.write_bytes(bytes(data))
    c.write_bytes(b"")                                          # empty
    (parts / ".subject-0000009.part.x.tmp").write_bytes(b"half")   # a killed write
    status, _, err = cli(*args, "--out", tmp_path / "cut")
    assert status == 0, err
    assert "3 part file(s) were truncated or corrupt" in err and "3 of 10" in err
    for fname in ("subjects.csv", "trials.csv"):
        assert ((tmp_path / "cut/maze_world" / fname).read_bytes()
                == (tmp_path / "ref/maze_world" / fname).read_bytes())


def test_other_parameters_are_refused_by_name_unless_overwrite(cli, tmp_path, monkeypatch):
    out = tmp_path / "o"
    base = ["run", "maze_world", "--subjects", "3", "--age", "18", "--no-progress",
            "--workers", "1", "--out", out]
    assert cli(*base)[0] == 0
    cases = [(["--seed", "5"], "--seed 0 (this command: --seed 5)"),
             (["--set", "epsilon=0.2"], "--set epsilon=0.1 in condition standard"),
             (["--subjects", "4"], "--subjects 3 (this command: --subjects 4)")]
    for extra, words in cases:
        status, _, err = cli(*base, *extra)
        assert status == 2 and words in err and "--overwrite" in err, err
        assert err.count("\n") == 1
    before = (out / "maze_world" / "subjects.csv").read_bytes()
    status, _, err = cli(*base)                                 # same run: nothing to do
    assert status == 0 and "nothing to run" in err
    assert (out / "maze_world" / "subjects.csv").read_bytes() == before
    status, _, err = cli(*base, "--seed", "5", "--overwrite")
    assert status == 0, err
    assert (out / "maze_world" / "subjects.csv").read_bytes() != before
    # an interrupted run is protected the same way
    status, _ = _interrupted(cli, tmp_path / "p", monkeypatch, after=2)
    assert status == 130
    status, _, err = cli("run", "maze_world", "--subjects", "10", "--age", "18", "--seed", "1",
                         "--no-progress", "--out", tmp_path / "p")
    assert status == 2 and "maze_world.parts holds a run with --seed 0" in err


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(registry.paradigms()))
def test_records_are_the_bytes_written_before_the_house_moved(cli, tmp_path, name):
    # tests/data/records/README.md: the same command, the same bytes
    assert cli("run", name, "--subjects", "2", "--seed", "5", "--workers", "1",
               "--out", tmp_path)[0] == 0
    ref = Path(__file__).parent / "data" / "records" / name
    for table in ("subjects.csv", "trials.csv"):
        assert (tmp_path / name / table).read_bytes() == (ref / table).read_bytes(), table


def test_a_measure_outside_the_design_is_an_error_that_names_it(monkeypatch):
    from dataclasses import replace

    from infantsim import InfantsimError
    from infantsim.lab.runner import plan, run_one
    from infantsim.protocol import SubjectResult
    p = registry.get("gaze_following")
    misspelt = replace(p, run_subject=lambda s: SubjectResult({"prop_corect": 1.0}))
    monkeypatch.setattr(registry, "get", lambda name: misspelt)
    with pytest.raises(InfantsimError, match="unknown measure prop_corect.*missing measure"):
        run_one(plan(p, 1, 0, ages=[12], conditions=["eyes_open"])[0])
