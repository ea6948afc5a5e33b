"""Facial imitation and gaze following results (issue 4), from the simulation itself."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from infantsim.lab.runner import batch


def facial_batch(n, ages, **sets):
    return batch("facial_imitation", n, 1, ages, workers=2, **sets)


@pytest.fixture(scope="module")
def facial():
    return facial_batch(40, [0.0, 1.38])        # birth and 6 weeks


def dz(x):
    return x.mean() / x.std(ddof=1)


def test_aim_imitates_each_gesture(facial):
    s, _ = facial
    for age, g in s[s.condition == "aim"].groupby("age_months"):
        for gesture in ("tp", "mo", "lp", "fm"):
            assert dz(g[f"contrast_{gesture}"]) >= 0.5, (age, gesture)


def test_associative_newborns_have_no_map_and_do_not_imitate(facial):
    s, _ = facial
    new = s[(s.condition == "associative") & (s.age_months == 0.0)]
    # no experience after birth: P(felt | seen) is still uniform over the five gestures
    assert new.correspondence_diagonal.max() == pytest.approx(0.2)
    # d's sampling SD at N = 40 is about 0.16: within 2.5 SD of 0, far below aim's
    assert abs(dz(new.matching_contrast)) < 0.4


def test_associative_map_grows_from_experience_hands_first(facial):
    s, trials = facial
    a = s[s.condition == "associative"]
    by_age = a.groupby("age_months").correspondence_diagonal.mean()
    assert by_age[1.38] > by_age[0.0] + 0.05
    # by 6 weeks it has seen its own hand move far more often than it has been imitated
    old = a[a.age_months == 1.38]
    assert dz(old.contrast_fm) > max(dz(old.contrast_tp), dz(old.contrast_lp))
    life = trials[trials.phase == "life"].merge(old[["subject"]], on="subject")
    assert life.pairs_own_hand.sum() > life.filter(like="imitated").sum().sum()


def test_aim_corrects_its_attempts_when_its_face_is_new_to_it():
    """AIM's proprioceptive loop: with no babbling behind it (`experience.babbling=0`) the
    forward model starts empty, and attempts improve as their feedback comes in."""
    s, trials = facial_batch(80, [0.0], **{"experience.babbling": 0.0})
    a = trials[trials.phase == "attempt"].merge(s[["subject", "condition"]], on="subject")
    aim = a[a.condition == "aim"]
    early = aim[aim.attempt <= 2].matched.astype(float).mean()
    late = aim[aim.attempt >= 5].matched.astype(float).mean()
    assert late > early + 0.03


def test_forest_plot_and_pooled_estimate(facial):
    from infantsim.analysis.meta import summary
    from infantsim.paradigms.facial_imitation.protocol import DESIGN
    s, _ = facial
    m = summary(DESIGN.meta, s, ["condition", "age_months"])
    assert m["pooled_all"]["DerSimonian-Laird"]["k"] == 336
    # Davis et al. (2021): 0.68 [0.39, 0.96]
    assert 0.39 <= m["pooled"]["DerSimonian-Laird"]["d"] <= 0.96
    labels = [x["label"] for x in m["simulated"]]
    assert any("aim" in x for x in labels) and any("associative" in x for x in labels)


def test_each_account_beside_the_infants_of_its_age(facial, tmp_path):
    from infantsim.analysis.meta import by_age, by_age_rows, forest_by_age, summary
    from infantsim.paradigms.facial_imitation.protocol import DESIGN
    s, _ = facial
    rows = by_age(summary(DESIGN.meta, s, ["condition", "age_months"]), s)
    assert {round(r["age_days"]) for r in rows} == {0, 42}
    for r in rows:
        assert set(r["simulated"]) == {"aim", "associative"}
        assert r["favoured"] in r["simulated"] and 0.5 <= r["p_favoured"] <= 1.0
    # Oostenbroek et al. (2016) at 6 weeks: d about 0.1, far from aim's prediction
    oo = [r for r in rows if r["published"].startswith("Oostenbroek") and round(r["age_days"]) == 42]
    assert oo and oo[0]["favoured"] == "associative"
    head, body = by_age_rows(rows)
    assert len(body) == len(rows) and all(len(b) == len(head) for b in body)
    forest_by_age(rows, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 10_000


def gaze_batch(n, conditions, ages, **sets):
    return batch("gaze_following", n, 1, ages, conditions, workers=2, **sets)[0]


@pytest.fixture(scope="module")
def eyes():
    """Brooks & Meltzoff (2005)'s design, 32 per cell, and eyes closed at 8 and 24 months."""
    a = gaze_batch(32, ["eyes_open", "eyes_closed"], [9.0, 10.0, 11.0])
    b = gaze_batch(32, ["eyes_closed"], [8.0, 24.0])
    return pd.concat([a, b], ignore_index=True)


@pytest.fixture(scope="module")
def occluders():
    """Brooks & Meltzoff (2002), Exp. 2: headband against blindfold, 32 per cell."""
    return gaze_batch(32, ["headband", "blindfold"], [12.0, 14.0, 18.0])


def _welch(s, age, a, b):
    g = s[s.age_months == age]
    return stats.ttest_ind(g[g.condition == a].looking_score, g[g.condition == b].looking_score,
                           equal_var=False)


def _diff(s, age, a, b):
    g = s[s.age_months == age]
    return g[g.condition == a].prop_correct.mean() - g[g.condition == b].prop_correct.mean()


def test_eyes_open_beat_eyes_closed_at_10_and_11_months(eyes):
    for age in (10.0, 11.0):
        r = _welch(eyes, age, "eyes_open", "eyes_closed")
        assert r.statistic > 0 and r.pvalue < 0.05, age


def test_following_closed_eyes_fades_with_watched_closed_eye_turns(eyes):
    m = eyes[eyes.condition == "eyes_closed"].groupby("age_months")
    assert m.prop_correct.mean()[24.0] < m.prop_correct.mean()[8.0] - 0.1
    assert m.p_follow.mean()[24.0] < m.p_follow.mean()[8.0] - 0.1
    # an infant who has never watched a closed-eye turn follows one at any age
    never = gaze_batch(32, ["eyes_closed"], [24.0], closed_turn_share=0)
    assert never.prop_correct.mean() >= 0.9


@pytest.fixture(scope="module")
def battery():
    """Issue 11's gaze battery: the default design and seed of `infantsim run`, 32 per cell."""
    return batch("gaze_following", 32, 0, workers=2)[0]


@pytest.mark.slow
def test_gaze_battery_significance_as_the_issue_states_it(battery):
    for age in (10.0, 11.0):
        assert _welch(battery, age, "eyes_open", "eyes_closed").pvalue < 0.05
    for age in (14.0, 18.0):
        assert _welch(battery, age, "headband", "blindfold").pvalue < 0.05


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the model's age differences between adjacent ages are "
                   "smaller than sampling noise at 32 per cell (README: disagreements); it "
                   "passes when the model meets the bar")
def test_gaze_battery_fine_age_contrasts_as_the_issue_states_them(battery):
    m = battery[battery.condition == "eyes_closed"].groupby("age_months").prop_correct.mean()
    m = m.reindex([8.0, 9.0, 10.0, 11.0, 12.0, 14.0, 18.0]).to_numpy()
    fall = m[0] - m[-1]
    assert fall > 0.1 and (-np.diff(m)).max() <= 0.6 * fall
    assert _diff(battery, 9.0, "eyes_open", "eyes_closed") < _diff(battery, 11.0, "eyes_open", "eyes_closed")
    d12 = _diff(battery, 12.0, "headband", "blindfold")
    assert d12 < _diff(battery, 14.0, "headband", "blindfold")
    assert d12 < _diff(battery, 18.0, "headband", "blindfold")


def test_headband_beats_blindfold_from_14_months(occluders):
    for age in (14.0, 18.0):
        r = _welch(occluders, age, "headband", "blindfold")
        assert r.statistic > 0 and r.pvalue < 0.05, age
    # the blindfold's expectation falls as covered-eye turns are watched
    pf = occluders[occluders.condition == "blindfold"].groupby("age_months").p_follow.mean()
    assert pf[18.0] < pf[12.0]


def test_self_experience_with_a_blindfold_changes_the_looks():
    """Meltzoff & Brooks (2008)'s training: an infant who has worn an opaque blindfold
    expects a blindfolded adult not to see; one who has worn a see-through one expects her
    to see. The same 12-month-olds (same seeds), only the self-experience differs."""
    runs = {k: gaze_batch(24, ["blindfold"], [12.0], self_experience=f"{k}:20")
            for k in ("blindfold_opaque", "blindfold_see_through")}
    opaque, through = (runs[k].sort_values("subject") for k in runs)
    assert opaque.p_follow.mean() < 0.6 < through.p_follow.mean()
    assert opaque.prop_correct.mean() < through.prop_correct.mean() - 0.2
    # a headband leaves the eyes seen open, so its self-experience says nothing of blindfolds
    band = gaze_batch(24, ["blindfold"], [12.0], self_experience="headband:20")
    base = gaze_batch(24, ["blindfold"], [12.0])
    assert band.prop_correct.mean() == pytest.approx(base.prop_correct.mean())


def test_pose_error_is_small(eyes):
    assert eyes.pose_error_deg.median() <= 5


def test_facial_sweep_rows_carry_both_accounts_and_a_verdict_per_age():
    from infantsim.lab.facial_sweep import rows_for
    rows = rows_for("coder reliability", 0.5, 6, 1)
    assert [r["age_days"] for r in rows] == [0, 21, 42]
    for r in rows:
        assert {"aim d_z", "associative d_z", "data favour", "Bayes factor"} <= set(r)
        assert r["data favour"] in ("aim", "associative") and r["Bayes factor"] >= 1.0


def test_gesture_order_and_target_side_are_counterbalanced_within_each_cell(facial):
    subjects, trials = facial
    periods = trials[trials.phase == "period"].merge(subjects[["subject", "condition", "age_months"]])
    for _, cell in periods.groupby(["condition", "age_months"]):
        firsts = cell[cell.period == 1].model
        assert firsts.value_counts().nunique() == 1          # 40 infants: each gesture 10 times first
        assert firsts.nunique() == 4
    _, trials = batch("facial_imitation", 4, 1, [0.0], ["aim"], workers=1, counterbalance="none")
    assert trials[(trials.phase == "period") & (trials.period == 1)].model.nunique() == 1
    _, trials = batch("gaze_following", 2, 1, [12.0], ["eyes_open"], workers=1)
    assert sorted(trials[trials.trial == 1].target) == [1, 2]  # the two infants start on either side
