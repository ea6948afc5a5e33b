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


def _reaches(p, seeds, tries, toy_seed=7):
    """The share of the infant's own pursuits of the target that put a familiar toy's
    block on its site, in the physics, over infants of 18 months living under `p`."""
    env, done = FailedIntentEnv(max_cycles=10**9), []
    for seed in seeds:
        learner, _, _ = E.live(p, 18.0, np.random.default_rng(seed))
        rng = np.random.default_rng(toy_seed)
        for _ in range(tries):
            toy = FamiliarToy.draw(FAMILIAR[int(rng.integers(len(FAMILIAR)))], rng)
            done.append(E.try_and_correct(env, toy, learner, E.TARGET_GOAL, p, rng,
                                          period=5.0, learn=False)["done"])
    return float(np.mean(done))


def test_more_object_play_its_own_plan_reaches_the_site_more_often():
    # the same watched adults; only the infant's own tries differ (none vs twice the
    # schedule): its forward model comes from them, and its plan needs it
    none = _reaches(_params(**{"experience.object_play": 0}), range(3), 4)
    more = _reaches(_params(**{"experience.object_play": 2}), range(3), 4)
    assert more > none


def test_the_means_are_its_own_commands_not_the_adults_programs(monkeypatch):
    # pursuing on every toy (threshold 0), the infant never plays a motor program
    # through `perform`: every command it gives comes from its models, 0.1 s at a time
    calls = []
    real = E.perform

    def spy(env, agent, *a, **k):
        calls.append(agent)
        return real(env, agent, *a, **k)
    monkeypatch.setattr(E, "perform", spy)
    p = _params("demonstration_target", threshold=0.0)
    res = E.run_experience(Subject(0, "failed_intent", "demonstration_target", 18.0, None, 3, p))
    assert calls and set(calls) == {"instructor"}
    assert all(t["response"].startswith("pursues") for t in res.trials)
    assert all(t["commands"] > 0 for t in res.trials)


def test_a_trial_shows_failed_attempts_and_their_correction():
    _, trials = _batch(4, [18], ["demonstration_target"])
    own = trials[trials.response.str.startswith("pursues")]
    assert len(own)
    assert (own.failed_attempts <= own.attempts).all()
    assert (own.corrected == (own.target_act & (own.failed_attempts > 0))).all()
    # some attempt of its own failed and it went on to the target act in the same period
    assert own.corrected.any()
    # and some failure of its own it did not correct
    assert ((own.failed_attempts > 0) & ~own.target_act).any()


def test_maturation_runs_the_shared_protocol_by_default():
    # at 18 months the timeline unlocks every term: maturation then is the shared
    # protocol with every term used, the same subject as experience with gate=none
    mat = _batch(2, [18], ["demonstration_intention"], development="maturation")[0]
    exp = _batch(2, [18], ["demonstration_intention"], gate="none")[0]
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
