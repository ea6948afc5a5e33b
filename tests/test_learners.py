"""Any agent as the learner (issue 28, the maze so far): the protocol, its loading, the
shipped references, and a misbehaving learner named in one line."""

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from infantsim import agents
from infantsim.errors import InfantsimError
from infantsim.lab import registry
from infantsim.protocol import Subject

from helpers import BIN, infants, one_line

ROOT = Path(__file__).resolve().parent.parent
BAD = Path(__file__).parent / "data" / "learners" / "misbehaving.py"


def test_the_shipped_learners_and_names_load_or_say_why_not():
    assert agents.load("bayesian") is agents.BayesianLearner
    assert agents.load(f"{ROOT / 'docs' / 'example_learner.py'}:Imitator").name == "imitator"
    for spec, says in (("nobody", "unknown learner"), ("no_such_module:X", "no module"),
                       ("infantsim.agents:Nothing", "has no"), (f"{BAD}:Missing", "has no"),
                       ("infantsim.agents:InfantsimError", "lacks")):
        with pytest.raises(InfantsimError, match=says):
            agents.load(spec)


def test_a_random_infant_imitates_nothing_and_has_no_intent_and_cloning_copies_routes():
    rnd = infants("maze_world", 6, [18.0], ["standard"], learner="random")
    assert rnd.imitation_success.max() == 0.0
    assert rnd.intent_accuracy.isna().all() and rnd.forward_model_error.isna().all()
    bc = infants("maze_world", 6, [18.0], ["standard"], learner="cloning")
    assert bc.imitation_success.mean() > rnd.imitation_success.mean()


def test_the_same_seed_gives_the_same_bytes_for_a_deterministic_learner():
    a = infants("maze_world", 3, [6.0], ["standard"], learner="cloning", seed=5)
    b = infants("maze_world", 3, [6.0], ["standard"], learner="cloning", seed=5)
    pd.testing.assert_frame_equal(a, b)


def _subject(spec):
    p = registry.get("maze_world")
    params = p.parameters({"learner": spec}, "standard")
    return Subject(1, p.name, "standard", 6.0, None, 3, params, 0)


@pytest.mark.parametrize("kind, says", [("Raiser", r"babble\(\) raised ValueError: boom"),
                                        ("Outside", "outside the action space"),
                                        ("Hang", r"ran past the 0.2 s limit")])
def test_a_misbehaving_learner_is_named_in_one_error(monkeypatch, kind, says):
    monkeypatch.setattr(agents, "CALL_SECONDS", 0.2)
    with pytest.raises(InfantsimError, match=says) as e:
        registry.get("maze_world").run_subject(_subject(f"{BAD}:{kind}"))
    assert f"misbehaving.py:{kind}" in str(e.value)


def test_the_example_learner_runs_from_a_folder_outside_the_checkout(tmp_path):
    import subprocess
    shutil.copy(ROOT / "docs" / "example_learner.py", tmp_path / "example_learner.py")
    r = subprocess.run([str(BIN), "run", "maze_world", "--learner", "example_learner.py:Imitator",
                        "--subjects", "3", "--age", "6", "--no-accounts", "--no-progress",
                        "--workers", "2", "--out", "out"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    import json
    m = json.loads((tmp_path / "out" / "maze_world" / "manifest.json").read_text())
    assert m["learner"]["name"] == "imitator" and m["learner"]["version"] == "1"
    s = pd.read_csv(tmp_path / "out" / "maze_world" / "subjects.csv")
    assert len(s) == 3 and s.imitation_success.notna().all()
    r = subprocess.run([str(BIN), "run", "gaze_following", "--learner", "random", "--out", "o"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert one_line(r.returncode, r.stderr) and "only the toolkit's own learner" in r.stderr


def test_the_bayesian_learner_named_is_the_default_run_to_the_byte():
    from infantsim.lab.runner import batch
    a = batch("maze_world", 3, 2, [6.0, 18.0], ["standard", "states_only"], workers=2)
    b = batch("maze_world", 3, 2, [6.0, 18.0], ["standard", "states_only"], workers=2,
              learner="bayesian")
    for x, y in zip(a, b):
        pd.testing.assert_frame_equal(x, y)


def test_bench_quick_writes_a_leaderboard_with_gaps_and_says_what_it_did_not_run(tmp_path):
    import subprocess
    r = subprocess.run([str(BIN), "bench", "--quick", "--learner", "bayesian", "random",
                        "inverse_planning", "--paradigm", "maze_world", "gaze_following",
                        "--workers", "2", "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "b" / "leaderboard.md").read_text()
    assert "gaze_following" in md and "runs only the toolkit's own learner so far" in md
    lb = pd.read_csv(tmp_path / "b" / "leaderboard.csv")
    maze = lb[(lb.paradigm == "maze_world") & (lb.measure == "imitation_success")]
    assert set(maze.learner) == {"bayesian", "random", "inverse_planning"}
    gaps = pd.read_csv(tmp_path / "b" / "gaps.csv")
    g = gaps[(gaps.learner == "random") & (gaps.measure == "imitation_success")].iloc[0]
    assert g.ci_low <= g.minus_bayesian <= g.ci_high and g.minus_bayesian < 0
    assert (tmp_path / "b" / "leaderboard.png").stat().st_size > 0
    r = subprocess.run([str(BIN), "bench", "--learner", "nobody", "--out", str(tmp_path / "c")],
                       capture_output=True, text=True)
    assert one_line(r.returncode, r.stderr) and not (tmp_path / "c").exists()


def test_object_lift_takes_a_learner_whose_repertoire_is_what_it_watched():
    from infantsim.lab.runner import batch
    a = batch("object_lift", 2, 3, None, ["frames_differ"], workers=2)
    b = batch("object_lift", 2, 3, None, ["frames_differ"], workers=2, learner="bayesian")
    for x, y in zip(a, b):
        pd.testing.assert_frame_equal(x, y)
    q = infants("object_lift", 4, [18.0], ["frames_differ"], learner="qlearning")
    r = infants("object_lift", 4, [18.0], ["frames_differ"], learner="random")
    assert q.robot_success_rate.notna().all() and r.robot_success_rate.notna().all()
    with pytest.raises(InfantsimError, match="not a grid world"):
        registry.get("object_lift").run_subject(Subject(
            1, "object_lift", "frames_differ", 18.0, None, 3,
            registry.get("object_lift").parameters({"learner": "inverse_planning"}, "frames_differ"), 0))


def test_body_babbling_takes_a_learner_scored_by_what_it_predicts():
    from infantsim.lab.runner import batch
    a = batch("body_babbling", 2, 4, None, None, workers=2)
    b = batch("body_babbling", 2, 4, None, None, workers=2, learner="bayesian")
    for x, y in zip(a, b):
        pd.testing.assert_frame_equal(x, y)
    r = infants("body_babbling", 3, None, None, learner="random")
    assert r.forward_model_error.isna().all()
    assert r.prediction_accuracy.max() < a[0].prediction_accuracy.min()


@pytest.mark.parametrize("kind, says", [("Swallower", r"ran past the 0.2 s limit"),
                                        ("Texter", "outside the action space")])
def test_a_learner_cannot_swallow_its_time_limit_nor_answer_in_text(monkeypatch, kind, says):
    monkeypatch.setattr(agents, "CALL_SECONDS", 0.2)
    with pytest.raises(InfantsimError, match=says):
        registry.get("maze_world").run_subject(_subject(f"{BAD}:{kind}"))
    sp = __import__("gymnasium").spaces.Discrete(5)
    for bad in (True, "1", 2.0, None):
        with pytest.raises(InfantsimError):
            agents.check_action("x", bad, sp)
    assert agents.check_action("x", np.int64(2), sp) == 2


def test_bench_with_nothing_to_score_still_writes_its_leaderboard(tmp_path):
    import subprocess
    r = subprocess.run([str(BIN), "bench", "--quick", "--learner", "inverse_planning",
                        "--paradigm", "object_lift", "gaze_following", "--workers", "2",
                        "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "b" / "leaderboard.md").read_text()
    assert "not applicable" in md and "runs only the toolkit's own learner" in md
