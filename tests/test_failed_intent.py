"""Meltzoff (1995) re-enactment: detectors, the stage rule, Like-Me, and the results."""

import numpy as np
import pytest
from scipy import stats

from infantsim import registry
from infantsim.runner import plan, run_subjects, tables
from paradigms.failed_intent.acts import TARGET
from paradigms.failed_intent.toys import TOYS, Keyframe, Scene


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
    p = registry.get("failed_intent")
    subjects = plan(p, 20, 1, ages=[18])          # effects are large: d > 3
    return tables(subjects, run_subjects(subjects, workers=2, progress=False), p.measures)[0]


def _g(s, c):
    return s[s.condition == c].target_acts


def test_18_month_olds_re_enact_what_was_meant(batch18):
    s = batch18
    di, dt = _g(s, "demonstration_intention"), _g(s, "demonstration_target")
    assert abs(di.mean() - dt.mean()) <= 1.0
    for group in (di, dt):
        for control in ("baseline", "adult_manipulation"):
            c = _g(s, control)
            assert group.mean() - c.mean() >= 1.5
            assert stats.ttest_ind(group, c).pvalue < 0.001
    dev = _g(s, "device")
    assert di.mean() - dev.mean() >= 1.5 and stats.ttest_ind(di, dev).pvalue < 0.001


def test_12_month_olds_need_stage_4_for_the_unseen_goal(batch18):
    p = registry.get("failed_intent")
    subjects = plan(p, 20, 2, ages=[12], conditions=["demonstration_intention"])
    s12 = tables(subjects, run_subjects(subjects, workers=2, progress=False), p.measures)[0]
    assert s12.target_acts.mean() <= _g(batch18, "demonstration_intention").mean() - 2.0


def test_like_me_rule():
    from infantsim.learner import Learner
    from infantsim.models import TabularForwardModel
    from paradigms.failed_intent.protocol import N_ACTIONS, N_GOALS, N_STATES, act, familiarise, infer
    from paradigms.failed_intent.acts import FAILED
    rng = np.random.default_rng(0)
    lrn = Learner(N_STATES, N_ACTIONS, N_GOALS, TabularForwardModel(N_STATES, N_ACTIONS, 0.1), 4)
    familiarise(lrn, {"familiar_acts": 4}, rng)
    _, path = act("box", FAILED["box"][0][1], 20.0)
    prior = np.exp(lrn.goal_logprior())
    prior = prior / prior.sum()
    assert infer(lrn, [path], "box", "device") == pytest.approx(prior[0])   # no goal for a device
    assert infer(lrn, [path], "box", "hand") > 0.9                          # a goal for a person
