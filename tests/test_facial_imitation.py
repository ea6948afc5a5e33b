"""Facial imitation: both accounts of neonatal imitation, from the simulation itself."""

import pytest

from infantsim.lab.runner import batch

from helpers import infants_and_trials



def facial_batch(n, ages, **sets):
    return infants_and_trials("facial_imitation", n, ages, **sets)


@pytest.fixture(scope="module")
def facial():
    return facial_batch(40, [0.0, 1.38])        # birth and 6 weeks


def dz(x):
    return x.mean() / x.std(ddof=1)


@pytest.mark.xfail(strict=True, reason="changed by issue 26's graded rule, reported: the newborn's "
                   "prior model is nearly unused, so Eq. 5 reads the pooled one, and AIM's d_z "
                   "per gesture is 0.29-0.69 (seed 1), not 0.5 or more for each")
def test_aim_imitates_each_gesture(facial):
    s, _ = facial
    for age, g in s[s.condition == "aim"].groupby("age_months"):
        for gesture in ("tp", "mo", "lp", "fm"):
            assert dz(g[f"contrast_{gesture}"]) >= 0.5, (age, gesture)


def test_aim_matches_every_gesture_more_than_the_others(facial):
    s, _ = facial
    for age, g in s[s.condition == "aim"].groupby("age_months"):
        for gesture in ("tp", "mo", "lp", "fm"):
            assert g[f"contrast_{gesture}"].mean() > 0.0, (age, gesture)
        assert dz(g["matching_contrast"]) >= 0.5, age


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


def test_facial_sweep_rows_carry_both_accounts_and_a_verdict_per_age():
    from infantsim.lab.facial_sweep import rows_for
    rows = rows_for("coder reliability", 0.5, 6, 1)
    assert [r["age_days"] for r in rows] == [0, 21, 42]
    for r in rows:
        assert {"aim d_z", "associative d_z", "data favour", "Bayes factor"} <= set(r)
        assert r["data favour"] in ("aim", "associative") and r["Bayes factor"] >= 1.0


def test_gesture_order_is_counterbalanced_within_each_cell(facial):
    subjects, trials = facial
    periods = trials[trials.phase == "period"].merge(subjects[["subject", "condition", "age_months"]])
    for _, cell in periods.groupby(["condition", "age_months"]):
        firsts = cell[cell.period == 1].model
        assert firsts.value_counts().nunique() == 1          # 40 infants: each gesture 10 times first
        assert firsts.nunique() == 4
    _, trials = batch("facial_imitation", 4, 1, [0.0], ["aim"], workers=1, counterbalance="none")
    assert trials[(trials.phase == "period") & (trials.period == 1)].model.nunique() == 1
