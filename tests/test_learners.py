"""Any agent as the learner (issue 28): the protocol, its loading, the shipped
references on all six paradigms, what other learners do there, the bench's agreement
score, and a misbehaving learner named in one line."""

import math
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
    # on a paradigm with infant data, without --no-accounts: the accounts are the Bayesian
    # learner's settings, so they are not run, and the report says why
    r = subprocess.run([str(BIN), "run", "gaze_following", "--learner", "example_learner.py:Imitator",
                        "--subjects", "2", "--age", "12", "--no-progress", "--workers", "2",
                        "--out", "o"], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "o" / "gaze_following.accounts").exists()
    assert "not run with learner example_learner.py:Imitator" in (tmp_path / "o" / "report.md").read_text()
    # and it has a row of its own in the bench, beside the reference
    r = subprocess.run([str(BIN), "bench", "--quick", "--learner", "example_learner.py:Imitator", "random",
                        "--paradigm", "gaze_following", "--workers", "2", "--out", "b"],
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lb = pd.read_csv(tmp_path / "b" / "leaderboard.csv")
    assert {"example_learner.py:Imitator", "random"} <= set(lb.learner)
    assert "| example_learner.py:Imitator |" in (tmp_path / "b" / "leaderboard.md").read_text()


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
                        "inverse_planning", "--paradigm", "maze_world", "facial_imitation",
                        "--workers", "2", "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "b" / "leaderboard.md").read_text()
    assert "## Agreement with the infant data" in md and "not applicable" in md
    a = pd.read_csv(tmp_path / "b" / "agreement_summary.csv")
    assert set(a.learner) == {"bayesian", "random"}
    assert set(a.paradigm) == {"facial_imitation", "mean over paradigms"}
    assert ((a.ci_low <= a.score) & (a.score <= a.ci_high)).all()
    cells = pd.read_csv(tmp_path / "b" / "agreement.csv")
    # Davis et al.'s pooled d (0-1.6 months) at both quick ages (0 and 1.38), in each
    # condition (it names none, so it applies to each group), per learner
    assert len(cells) == 8 and set(cells.scale) == {"d"} and (cells.n == 4).all()
    assert set(cells.condition) == {"aim", "associative"}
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
    assert md.count("not applicable") == 2 and "No paradigm run here carries infant data" in md


@pytest.mark.parametrize("name", ["maze_world", "body_babbling", "object_lift", "facial_imitation",
                                  "failed_intent", "gaze_following"])
def test_every_shipped_learner_lives_each_paradigm_or_says_why_not(name):
    p = registry.get(name)
    cond = p.default_conditions[0] if p.default_conditions else next(iter(p.conditions))
    age = float(p.default_ages[-1]) if p.default_ages else 18.0
    scored = [m for m in p.measures if m not in p.internal_measures]
    for spec in agents.LEARNERS:
        subject = Subject(1, name, cond, age, None, 7, p.parameters({"learner": spec}, cond), 0)
        try:
            got = p.run_subject(subject).measures
        except agents.NotApplicable as e:
            assert spec == "inverse_planning" and name in str(e) and "applies to" in str(e)
            continue
        assert any(np.isfinite(got[m]) for m in scored), (name, spec)
        if spec != agents.DEFAULT:       # the Bayesian Learner's internals are not another's
            assert all(not np.isfinite(got[m]) for m in p.internal_measures
                       if m in got and not m.startswith(("actions_", "push_"))), (name, spec)


class Mirror:
    """A test learner: in a response it repeats the last expression it watched."""
    name, version = "mirror", "1"

    def begin(self, paradigm, spaces, rng):
        self.rng, self.last = rng, 0

    def babble(self, observation):
        return int(self.rng.integers(5))

    def felt(self, observations, actions):
        pass

    def watch(self, observations, actions, goal):
        self.last = int(observations[-1][0])

    def see_goal(self, goal):
        pass

    def begin_trial(self, goal):
        pass

    def act(self, observation):
        return self.last if self.rng.random() < 0.3 else 0


def test_facial_imitation_gives_another_learner_the_modelled_gesture_as_seen():
    mirror = infants("facial_imitation", 8, [1.38], ["aim"], learner=f"{Path(__file__).resolve()}:Mirror")
    rnd = infants("facial_imitation", 8, [1.38], ["aim"], learner="random")
    assert mirror.matching_contrast.mean() > 2.0 > abs(rnd.matching_contrast.mean())
    assert mirror.correspondence_diagonal.isna().all()


def test_cloning_reenacts_what_it_saw_done_where_infants_reenact_what_was_meant():
    bc = infants("failed_intent", 6, [18.0], ["demonstration_target", "demonstration_intention"],
                 learner="cloning")
    by = bc.groupby("condition").target_acts.mean()
    # it copies the adult's commands: a completed act more often than a failed one
    assert by["demonstration_target"] > by["demonstration_intention"] + 0.5
    assert bc.filter(like="target_acts_at_").isna().all().all()


def test_cloning_follows_an_open_eyed_turn_it_has_watched_and_random_does_not():
    bc = infants("gaze_following", 8, [12.0], ["eyes_open"], learner="cloning")
    rnd = infants("gaze_following", 8, [12.0], ["eyes_open"], learner="random")
    assert bc.prop_correct.mean() > 0.9 > 0.7 > rnd.prop_correct.mean()
    with pytest.raises(InfantsimError, match="geometry=learned shapes the Bayesian infant"):
        registry.get("gaze_following").parameters({"learner": "random", "geometry": "learned"}, "eyes_open")


def test_the_agreement_ceiling_is_what_a_model_that_is_the_infants_scores_on_average():
    from infantsim.lab import bench
    from infantsim.protocol import Published
    rng = np.random.default_rng(0)
    # infants' population: mean 2, SD 1; the published mean of 10 of them; the model's
    # 40 simulated infants drawn from the same population
    pub_means = rng.normal(2.0, 1.0 / np.sqrt(10), 4000)
    sims = rng.normal(2.0, 1.0, (4000, 40))
    scores = [math.exp(-bench._cell_z(Published("m", float(mu), "E", n=10, sd=1.0), x[None], 1.0)[0] ** 2
                       / 2) / bench.CEILING for mu, x in zip(pub_means, sims)]
    assert abs(np.mean(scores) - 1.0) < 0.03
    far = bench._cell_z(Published("m", 5.0, "E", n=10), sims[:1], 1.0)[0]
    assert math.exp(-far ** 2 / 2) / bench.CEILING < 1e-3
    d = bench._cell_z(Published("d", 0.68, "E", scale="d", ci=(0.39, 0.96)), rng.normal(0.68, 1, (1, 400)))
    assert abs(d[0]) < 3
    # no SD published: the Bhatia-Davis bound of the measure's range, the same for every
    # learner, and a learner with no spread of its own is still scored
    from infantsim.protocol import Measure
    m = Measure("target_acts", "", "count", 0, 5)
    assert bench.infant_sd(Published("target_acts", 1.0, "A", n=10), m, {}) == 2.0
    assert bench.infant_sd(Published("target_acts", 1.0, "A", n=10, sd=0.7), m, {}) == 0.7
    z = bench._cell_z(Published("target_acts", 1.0, "A", n=10), np.zeros((1, 10)), 2.0)[0]
    assert math.isfinite(z) and z < 0
