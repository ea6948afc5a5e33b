"""Facial imitation and gaze following results (issue 4), from the simulation itself."""

import pytest
from scipy import stats

from infantsim import registry
from infantsim.runner import plan, run_subjects, tables


def batch(name, n, seed=1, **sets):
    p = registry.get(name)
    subjects = plan(p, n, seed, overrides={k: str(v) for k, v in sets.items()})
    return tables(subjects, run_subjects(subjects, workers=2, progress=False), p.measures)


@pytest.fixture(scope="module")
def facial():
    return batch("facial_imitation", 40)


@pytest.fixture(scope="module")
def gaze():
    return batch("gaze_following", 32)


def dz(x):
    return x.mean() / x.std(ddof=1)


def test_aim_imitates_each_gesture(facial):
    s, _ = facial
    aim = s[s.condition == "aim"]
    for g in ("tp", "mo", "lp", "fm"):
        assert dz(aim[f"contrast_{g}"]) >= 0.5, g


def test_no_matching_does_not(facial):
    s, _ = facial
    nm = s[s.condition == "no_matching"]
    assert abs(dz(nm.matching_contrast)) < 0.2
    # per gesture, d's sampling SD at N = 40 is 1/sqrt(40) = 0.16: test within 2.2 SD of 0
    for g in ("tp", "mo", "lp", "fm"):
        assert abs(dz(nm[f"contrast_{g}"])) < 0.35, g


def test_aim_matching_improves_over_attempts(facial):
    s, trials = facial
    a = trials[trials.phase == "attempt"].merge(s[["subject", "condition"]], on="subject")
    aim = a[a.condition == "aim"]
    early = aim[aim.attempt <= 2].matched.astype(float).mean()
    late = aim[aim.attempt >= 5].matched.astype(float).mean()
    assert late > early


def test_forest_plot_and_pooled_estimate(facial):
    from analysis.meta import summary
    from paradigms.facial_imitation.protocol import DESIGN
    s, _ = facial
    m = summary(DESIGN.meta, s, ["condition", "age_months"])
    assert m["pooled_all"]["k"] == 336
    assert 0.39 <= m["pooled"]["d"] <= 0.96             # Davis et al. (2021): 0.68 [0.39, 0.96]
    labels = [x["label"] for x in m["simulated"]]
    assert any("aim" in x for x in labels) and any("no_matching" in x for x in labels)


def _t(s, age):
    g = s[s.age_months == age]
    return stats.ttest_ind(g[g.condition == "eyes_open"].looking_score,
                           g[g.condition == "eyes_closed"].looking_score)


def test_eyes_matter_from_10_months(gaze):
    s, _ = gaze
    for age in (10.0, 11.0):
        r = _t(s, age)
        assert r.statistic > 0 and r.pvalue < 0.05, age
    assert _t(s, 9.0).pvalue >= 0.05


def test_correct_first_looks_rise_with_age(gaze):
    s, _ = gaze
    m = s[s.condition == "eyes_open"].groupby("age_months").prop_correct.mean()
    assert m[18.0] - m[9.0] >= 0.15
    assert stats.spearmanr(m.index, m.to_numpy()).statistic > 0.8


def test_pose_error_is_small(gaze):
    s, _ = gaze
    assert s.pose_error_deg.median() <= 5


def test_cues_follow_the_capability_timeline():
    from infantsim.learner import Learner
    from infantsim.models import TabularForwardModel
    young = Learner(1, 1, 1, TabularForwardModel(1, 1), 3, age_months=9.0)
    old = Learner(1, 1, 1, TabularForwardModel(1, 1), 3, age_months=10.0)
    assert young.can("head_following") and not young.can("eye_cue") and old.can("eye_cue")
