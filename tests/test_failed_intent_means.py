"""Failed intent, issue 26: the infant finds its own means, and maturation shares the
protocol. What is tested is what emerges from the simulation, not a rule written in."""

import numpy as np
import pytest

from infantsim.lab import registry
from infantsim.paradigms.failed_intent import experience as E
from infantsim.paradigms.failed_intent.env import FailedIntentEnv
from infantsim.paradigms.failed_intent.toys import FAMILIAR, FamiliarToy
from infantsim.protocol import Subject

from infantsim.lab.runner import batch

FI = registry.get("failed_intent")


def _batch(n, ages, conditions, **sets):
    """(subjects, trials), one worker."""
    return batch("failed_intent", n, 1, ages, conditions, workers=1, **sets)


def _params(condition="demonstration_intention", **sets):
    return FI.parameters({k: str(v) for k, v in sets.items()}, condition)


def test_more_object_play_its_forward_model_predicts_its_own_commands_better():
    # the same schedule but for object play (none vs twice): the forward model comes
    # from its own commands, so with more play it predicts what a command does (on
    # held-out tries of another infant's commands) better
    env = FailedIntentEnv(max_cycles=10**9)
    rng = np.random.default_rng(5)
    other, _, _, _ = E.live(_params(), 12.0, np.random.default_rng(9))
    held_out = []
    for _ in range(3):
        toy = FamiliarToy.draw(FAMILIAR[int(rng.integers(len(FAMILIAR)))], rng)
        real = other.forward.update
        other.forward.update = lambda s, a, s2, stream=False: held_out.append((s[0], a[0], s2[0]))
        E.try_and_correct(env, toy, other, E.TARGET_GOAL, _params(), rng, period=3.0)
        other.forward.update = real

    def loglik(factor):
        lrn, _, _, _ = E.live(_params(**{"experience.object_play": factor}), 12.0,
                           np.random.default_rng(2))
        return np.mean([np.log(max(lrn.forward.prob(s, a, s2), 1e-12)) for s, a, s2 in held_out])
    assert loglik(2) > loglik(0)


def test_the_means_are_its_own_commands_not_the_adults_programs(monkeypatch):
    # pursuing (threshold 0), the infant never plays a motor program through `perform`:
    # every command it gives comes from its models, 0.1 s at a time; only its play
    # (no goal) runs its handling program
    calls, playing = [], []
    real_perform, real_play = E.perform, E.play

    def spy(env, agent, *a, **k):
        calls.append((agent, bool(playing)))
        return real_perform(env, agent, *a, **k)

    def play(*a, **k):
        playing.append(1)
        try:
            return real_play(*a, **k)
        finally:
            playing.pop()
    monkeypatch.setattr(E, "perform", spy)
    monkeypatch.setattr(E, "play", play)
    p = _params("demonstration_target", threshold=0.0)
    res = E.run_experience(Subject(0, "failed_intent", "demonstration_target", 18.0, None, 3, p))
    assert ("instructor", False) in calls
    assert all(in_play for agent, in_play in calls if agent == "learner")
    own = [t for t in res.trials if t["response"].startswith("pursues")]
    assert own and all(t["commands"] > 0 for t in own)


def test_a_trial_shows_failed_attempts_and_their_correction():
    _, trials = _batch(2, [18], ["demonstration_target"])
    own = trials[trials.response.str.startswith("pursues")]
    assert len(own)
    assert (own.failed_attempts <= own.attempts).all()
    assert (own.corrected == (own.target_act & (own.failed_attempts > 0))).all()
    # a failure of its own that it did not correct within the period
    assert ((own.failed_attempts > 0) & ~own.target_act).any()


def test_an_attempt_fails_and_the_infant_corrects_it():
    """The trial table shows an attempt of the infant's own that failed in the physics and
    one after it, planned again from where the part now was, that succeeded. Corrections
    are rare (1 of about 110 pursuits in `infantsim run failed_intent --age 18 --subjects
    10 --seed 0`); this is that batch's infant 11, run alone."""
    from infantsim.lab.runner import plan, run_subjects
    subjects = plan(registry.get("failed_intent"), 10, 0, ages=[18.0])
    (result,) = run_subjects([s for s in subjects if s.subject == 11], workers=1, progress=False)
    rows = [t for t in result.trials if t.get("failed_attempts", 0) >= 1 and t["target_act"]]
    assert rows and all(t["corrected"] and t["attempts"] >= 2 for t in rows), result.trials


def test_maturation_runs_the_shared_protocol_by_default():
    # at 18 months the timeline unlocks every term: maturation then is the shared
    # protocol with every term used, the same subject as experience with gate=none
    mat = _batch(1, [18], ["demonstration_intention"], development="maturation")[0]
    exp = _batch(1, [18], ["demonstration_intention"], gate="none")[0]
    cols = ["target_acts"] + [f"target_act_{t}" for t in E.TOYS]
    assert mat[cols].equals(exp[cols])


def test_maturation_gates_the_same_life_by_the_timeline():
    # at 9 months the timeline locks P(g): the same protocol, other gating, and the
    # maturation infant's P(target | watched) is not the experience infant's
    _, mt = _batch(2, [9], ["demonstration_intention"], development="maturation")
    _, et = _batch(2, [9], ["demonstration_intention"])
    assert set(mt.columns) == set(et.columns)
    assert not np.allclose(mt.p_target_goal, et.p_target_goal)


def test_the_earlier_protocol_is_a_named_alternative(cli, tmp_path):
    status, _, err = cli("run", "failed_intent", "--subjects", "1", "--set",
                         "protocol=familiarisation", "--out", tmp_path / "a")
    assert status == 2 and "development=maturation" in err and len(err.strip().splitlines()) == 1
    status, _, err = cli("run", "failed_intent", "--subjects", "1", "--set", "familiar_acts=4",
                         "--set", "development=maturation", "--out", tmp_path / "b")
    assert status == 2 and "protocol=familiarisation" in err
    _, out, _ = cli("list", "failed_intent")
    assert "protocol = shared" in out


def test_perceived_actions_are_commands_the_infant_can_give():
    # an adult's familiar carry, read in the infant's own terms, reaches, grasps, moves
    # and releases; a command's effect is learned in the same state space
    rng = np.random.default_rng(0)
    toy = FamiliarToy.draw("platform", rng)
    ok, states, actions = E.familiar_act(toy, True, 0.0, 20.0, rng)
    assert ok
    seen = {E.ACTIONS[a] for a in actions.tolist()}
    assert {"reach", "grasp", "release"} <= seen
    assert max(states.tolist()) < E.N_STATES
    fm = E.HandEffects()
    fm.update(states[:-1], actions, states[1:])
    s, a, s2 = int(states[0]), int(actions[0]), int(states[1])
    if fm.prob(s, a, s2) > 0:
        assert s2 in fm.predict(s, a)


# ---- issue 27's variant free_play=reproduce: baseline acts from the infant's own play
def test_free_play_seeks_only_an_outcome_its_own_play_produced_or_chose():
    """With free_play=reproduce the infant seeks the part-at-its-site outcome as often as
    its own object play produced it: never after none, always after only that; habit, as
    often as it chose it; the default (handle) never seeks it. Without object play it has
    produced and chosen nothing."""
    from infantsim.histogram import SparseHistogram
    env = FailedIntentEnv(max_cycles=10**9)
    learner, _, _, own = E.live(_params("baseline", **{"experience.object_play": 0}), 12.0,
                                np.random.default_rng(4))
    assert own.total(E.TARGET_GOAL) + own.total(E.NO_GOAL) == 0
    produced = SparseHistogram(len(E.OWN_OUTCOMES), alpha=0.0)
    produced.add(E.NO_GOAL, E.AT_ITS_SITE, 5)            # by chance, while handling
    chose = SparseHistogram(len(E.OWN_OUTCOMES), alpha=0.0)
    chose.add(E.TARGET_GOAL, E.ELSEWHERE, 5)             # chosen, never produced
    assert E.own_play_share(produced, "reproduce") == 1 and E.own_play_share(produced, "habit") == 0
    assert E.own_play_share(chose, "reproduce") == 0 and E.own_play_share(chose, "habit") == 1
    assert E.own_play_share(own, "habit") is None and E.own_play_share(produced, "handle") is None
    seek = lambda mode, h, k=0: E.play(env, "dumbbell", _params("baseline", free_play=mode),  # noqa: E731
                                       np.random.default_rng(k), learner, h)["own_goal"]
    assert [seek("reproduce", produced), seek("reproduce", chose), seek("reproduce", own)] == [True, False, False]
    assert [seek("habit", chose), seek("habit", produced)] == [True, False]
    assert not seek("handle", produced)
