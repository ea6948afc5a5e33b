"""Meltzoff (1995) re-enactment: detectors, the stage rule, Like-Me, and the results."""

import numpy as np
import pytest
from scipy import stats

from infantsim.lab import registry
from infantsim.lab.runner import batch

from helpers import infants
from infantsim.paradigms.failed_intent.acts import TARGET
from infantsim.paradigms.failed_intent.toys import TOYS, Keyframe, Scene


def test_doing_nothing_scores_0_and_the_scripted_act_scores_5():
    idle = [Keyframe(0, -0.3, 0.3, False), Keyframe(2.0, -0.3, 0.3, False)]

    def score(programs):
        total = 0
        for t in TOYS:
            s = Scene(t)
            s.run(programs(t), 20.0)          # the physics runs; the detector reads its state
            total += s.target_act()
        return total
    assert score(lambda t: idle) == 0
    assert score(lambda t: TARGET[t]) == 5


@pytest.fixture(scope="module")
def batch18():
    # the earlier maturation protocol (protocol=familiarisation): the stepped results, 50
    # infants (about 20 s on 2 cores), so its reproductions are slow
    return batch("failed_intent", 10, 1, [18], workers=2, development="maturation",
                 protocol="familiarisation")[0]


def _g(s, c):
    return s[s.condition == c].target_acts


def _above_controls_and_device(s, measure="target_acts"):
    """DI and DT each >= 1.5 acts above baseline and adult manipulation, and DI above the
    device, every contrast p < .001 (Welch)."""
    g = lambda c: s[s.condition == c][measure]
    di, dt = g("demonstration_intention"), g("demonstration_target")
    for group, controls in ((di, ("baseline", "adult_manipulation", "device")),
                            (dt, ("baseline", "adult_manipulation"))):
        for control in controls:
            c = g(control)
            assert group.mean() - c.mean() >= 1.5, control
            assert stats.ttest_ind(group, c, equal_var=False).pvalue < 0.001, control


@pytest.mark.slow
def test_18_month_olds_re_enact_what_was_meant(batch18):
    s = batch18
    assert abs(_g(s, "demonstration_intention").mean() - _g(s, "demonstration_target").mean()) <= 1.0
    _above_controls_and_device(s)


@pytest.mark.slow
def test_12_month_olds_need_stage_4_for_the_unseen_goal(batch18):
    s12 = batch("failed_intent", 12, 2, [12], ["demonstration_intention"], workers=2,
                development="maturation", protocol="familiarisation")[0]
    assert s12.target_acts.mean() <= _g(batch18, "demonstration_intention").mean() - 2.0


def test_like_me_rule():
    from infantsim.learner import Learner
    from infantsim.models import TabularForwardModel
    from infantsim.paradigms.failed_intent.maturation import N_ACTIONS, N_GOALS, N_STATES, act, familiarise, infer
    from infantsim.paradigms.failed_intent.acts import FAILED
    rng = np.random.default_rng(0)
    lrn = Learner(N_STATES, N_ACTIONS, N_GOALS, TabularForwardModel(N_STATES, N_ACTIONS, 0.1), 4)
    familiarise(lrn, {"familiar_acts": 4}, rng)
    _, path = act("box", FAILED["box"][0][1], 20.0)
    prior = np.exp(lrn.goal_logprior())
    prior = prior / prior.sum()
    assert infer(lrn, [path], "box", "device") == pytest.approx(prior[0])   # no goal for a device
    assert infer(lrn, [path], "box", "hand") > 0.9                          # a goal for a person


# ---- development from experience (the default) ---------------------------------------
def _experience(ages, n, conditions=None, **sets):
    return infants("failed_intent", n, ages, conditions, **sets)


@pytest.fixture(scope="module")
def lived18():
    return _experience([18], 12)


def test_familiarisation_never_shows_the_test_toys(monkeypatch):
    import importlib
    from infantsim.paradigms.failed_intent import experience
    from infantsim.paradigms.failed_intent.toys import FamiliarToy
    env = importlib.import_module("infantsim.paradigms.failed_intent.env")
    seen = []
    real = experience.Scene

    def spy(toy, *a, **k):
        seen.append(toy)
        return real(toy, *a, **k)
    monkeypatch.setattr(experience, "Scene", spy)       # watched adults
    monkeypatch.setattr(env, "Scene", spy)              # its own play, through the env
    p = registry.get("failed_intent").parameters({}, "demonstration_intention")
    experience.live(p, 18.0, np.random.default_rng(0))
    assert seen and all(isinstance(t, FamiliarToy) for t in seen)


def test_like_me_is_a_graded_body_correspondence():
    from infantsim.paradigms.failed_intent.acts import FAILED
    from infantsim.paradigms.failed_intent.experience import BodyModel, body_points
    from infantsim.paradigms.failed_intent.toys import Scene
    rng = np.random.default_rng(0)
    s = Scene("box")
    s.run(FAILED["box"][0][1], 20.0)
    body = BodyModel()
    assert body.correspondence(body_points(s.seen, "hand", rng)) == 0.0     # no body model yet
    body.babble(500, rng)
    hand = body.correspondence(body_points(s.seen, "hand", rng))
    device = body.correspondence(body_points(s.seen, "device", rng))
    assert hand > 0.7 and device < 0.05


# Issue 26: the infant now finds its own means (plans its commands, corrects them in the
# physics) instead of replaying the adult's target keyframes. With its own means the
# ordering DT >= DI > AM > BL and device < DI holds in the means, but DI is about 1 act
# (DT about 2), not 1.5 above the controls at p < .001: the published bars below are not
# met. Strict xfail: they are the bars, not tuned to; a pass is reported as XPASS.
# Each needs 12 or more lived infants per cell (about 80 s), so they are slow reproductions.
OWN_MEANS = pytest.mark.xfail(strict=True, reason="issue 26: with its own means the infant "
                              "completes fewer acts (DI ~1, DT ~2 at 18 months); see README")


@pytest.mark.slow
@OWN_MEANS
def test_experienced_18_month_olds_re_enact_and_not_for_a_device(lived18):
    _above_controls_and_device(lived18)


def test_no_watched_actions_no_re_enactment():
    s = _experience([18], 6, conditions=["demonstration_intention", "baseline"],
                    **{"experience.watched_actions": 0})
    assert abs(_g(s, "demonstration_intention").mean() - _g(s, "baseline").mean()) <= 0.5


@pytest.mark.slow
@OWN_MEANS
def test_di_near_dt_and_device_below_at_every_threshold(lived18):
    # 12 per condition: the SE of DT - DI is about 0.45 acts, so the bar (within 1
    # act at 40 per condition) is `test_failed_intent_battery_at_40_per_condition`
    from infantsim.paradigms.failed_intent.protocol import THRESHOLDS, sweep_measure
    assert abs(_g(lived18, "demonstration_intention").mean()
               - _g(lived18, "demonstration_target").mean()) <= 1.5
    for th in THRESHOLDS:
        di = lived18[lived18.condition == "demonstration_intention"][sweep_measure(th)]
        dev = lived18[lived18.condition == "device"][sweep_measure(th)]
        assert di.mean() - dev.mean() >= 1.5, th
        assert stats.ttest_ind(di, dev, equal_var=False).pvalue < 0.001, th


@pytest.mark.slow
@OWN_MEANS
def test_re_enactment_rises_from_12_to_24_months(lived18):
    s = _experience([12, 24], 12, conditions=["demonstration_intention"])
    m = s.groupby("age_months").target_acts.mean()
    m[18.0] = _g(lived18, "demonstration_intention").mean()       # 12 at 18 months
    assert m[12] < m[18] - 0.5 and m[18] < m[24]
    assert m[12] < m[24] - 1.0


@pytest.mark.slow
@OWN_MEANS
def test_failed_intent_battery_at_40_per_condition():
    # 18 months, 40 per condition, novel test toys (seed 1, as the README)
    s = _experience([18], 40)
    assert abs(_g(s, "demonstration_intention").mean() - _g(s, "demonstration_target").mean()) <= 1.0
    _above_controls_and_device(s)
    from infantsim.paradigms.failed_intent.protocol import THRESHOLDS, sweep_measure
    for th in THRESHOLDS:
        d = s[s.condition == "demonstration_intention"][sweep_measure(th)]
        dev = s[s.condition == "device"][sweep_measure(th)]
        assert d.mean() - dev.mean() >= 1.5
        assert stats.ttest_ind(d, dev, equal_var=False).pvalue < 0.001


@pytest.mark.slow
@OWN_MEANS
def test_di_rises_gradually_from_12_to_24_months():
    # DI at 12, 14, 16, 18, 20, 24 months (40 per age, seed 1): 12 months at
    # least 1 act below 18, and no step between adjacent ages over 70% of the rise
    s = _experience([12, 14, 16, 18, 20, 24], 40, conditions=["demonstration_intention"])
    m = s.groupby("age_months").target_acts.mean()
    assert m[12] <= m[18] - 1.0
    assert m.diff().dropna().max() <= 0.70 * (m[24] - m[12])


def test_toy_order_is_counterbalanced_within_each_cell():
    from infantsim.protocol import counterbalanced
    toys = list(TOYS)
    square = [counterbalanced(toys, "latin_square", i) for i in range(5)]
    for place in range(5):                       # every toy once in every position
        assert sorted(row[place] for row in square) == sorted(toys)
    full = {tuple(counterbalanced(toys, "full", i)) for i in range(120)}
    assert len(full) == 120
    assert counterbalanced(toys, "none", 3) == toys
    s, trials = batch("failed_intent", 5, 1, [18], ["demonstration_intention"], workers=2,
                      counterbalance="latin_square")
    firsts = trials[trials.position == 1].toy.tolist()
    assert sorted(firsts) == sorted(toys)        # the five infants start with five toys
