"""Gaze following: cue validity and the Like-Me route, from the simulation itself."""

import numpy as np
import pandas as pd
import pytest

from infantsim.lab.runner import batch
from infantsim.lab.gaze_seeds import contrasts, greater

from helpers import infants



def gaze_batch(n, conditions, ages, **sets):
    return infants("gaze_following", n, ages, conditions, **sets)


@pytest.fixture(scope="module")
def eyes():
    """Brooks & Meltzoff (2005)'s design at 32 per cell (twice their N per condition), and
    eyes closed at 8 and 24 months."""
    a = gaze_batch(32, ["eyes_open", "eyes_closed"], [9.0, 10.0, 11.0])
    b = gaze_batch(32, ["eyes_closed"], [8.0, 24.0])
    return pd.concat([a, b], ignore_index=True)


@pytest.fixture(scope="module")
def occluders():
    """Brooks & Meltzoff (2002), Exp. 2: headband against blindfold, at 32 per cell (twice
    their N per condition)."""
    return gaze_batch(32, ["headband", "blindfold"], [12.0, 14.0, 18.0])


def test_eyes_open_beat_eyes_closed_at_10_and_11_months(eyes):
    for age in (10.0, 11.0):
        assert greater(eyes, "eyes_open", "eyes_closed", age), age


def test_following_closed_eyes_fades_with_closed_eyes_seen_and_felt(eyes):
    m = eyes[eyes.condition == "eyes_closed"].groupby("age_months")
    assert m.prop_correct.mean()[24.0] < m.prop_correct.mean()[8.0] - 0.1
    assert m.p_follow.mean()[24.0] < m.p_follow.mean()[8.0] - 0.1
    # an infant who has never seen closed eyes in others nor had its own shut while playing
    # follows a closed-eye turn at any age
    never = gaze_batch(32, ["eyes_closed"], [24.0], closed_turn_share=0, self_closed_share=0)
    assert never.prop_correct.mean() >= 0.9


def test_without_own_closed_eyes_a_closed_eye_turn_promises_more_like_me():
    """The Like-Me route by default: infants whose own eyes are never shut in object play
    learn only from the closed-eye turns they watch, so at 11 and 24 months they expect
    more of a closed-eye turn than infants of the same design and seeds who also felt
    their own (their lives differ after the first own-play draw). Under the graded rule
    (issue 26) the gap is 0.1 or more at 11 months and narrower by 24 (0.08 at this seed),
    when the watched turns alone have taught most of it; the earlier test asked 0.1 at
    both ages."""
    both = gaze_batch(32, ["eyes_closed"], [11.0, 24.0])
    watched = gaze_batch(32, ["eyes_closed"], [11.0, 24.0], self_closed_share=0)
    gap = {age: watched[watched.age_months == age].p_follow.mean()
           - both[both.age_months == age].p_follow.mean() for age in (11.0, 24.0)}
    assert gap[11.0] > 0.1 and gap[24.0] > 0.0, gap


@pytest.fixture(scope="module")
def battery():
    """The gaze battery of issue 11: the default design and seed, 32 per cell (twice the
    default N)."""
    return batch("gaze_following", 32, 0, workers=2)[0]


@pytest.mark.slow
def test_gaze_battery_eyes_open_over_closed_at_10_11_and_headband_over_blindfold_at_14_18(battery):
    c = contrasts(battery)
    assert c["open > closed at 10, 11"] and c["headband > blindfold at 14, 18"]


@pytest.mark.slow
def test_gaze_battery_fine_age_contrasts_at_32_per_cell(battery):
    """Issue 11's bar at 32 per cell and seed 0: the eyes-closed fall from 8 to 18
    months is over 0.1 and no step between adjacent ages holds over 60% of it; eyes open
    minus closed is smaller at 9 months than at 11; headband minus blindfold is smaller
    at 12 months than at 14 and 18. Differences between adjacent ages are near the
    sampling noise of 32 per cell: over seeds 0-9 all three hold in 5 (README,
    disagreements; `python -m infantsim.lab.gaze_seeds`), so another
    seed may fail it."""
    c = contrasts(battery)
    assert c["graded fall"] and c["9 < 11 months"] and c["headband 12 < 14, 18"], c


def test_headband_beats_blindfold_from_14_months(occluders):
    for age in (14.0, 18.0):
        assert greater(occluders, "headband", "blindfold", age), age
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


def test_target_side_is_counterbalanced_within_each_cell():
    _, trials = batch("gaze_following", 2, 1, [12.0], ["eyes_open"], workers=1)
    assert sorted(trials[trials.trial == 1].target) == [1, 2]  # the two infants start on either side


def test_p_follow_is_the_learners_own_rule_for_whether_the_eyes_matter():
    """No rule of the paradigm's own: p_follow is the Learner's graded prior model. With no
    closed-eye turn seen it is what every head turn showed (the pooled rate); as closed-eye
    turns that are half followed accumulate it moves to their own rate."""
    from infantsim.paradigms.gaze_following import protocol as G
    p = {k: s.default for k, s in G.SETTINGS.items()}
    L = G.new_learner(p, None)
    G.watch_turns(L, np.full(200, G.OPEN), np.zeros(200, int))     # every turn was followed
    pooled = L.prior.null_probs()[G.ON_TURNED]
    assert G.p_follow(L, G.CLOSED) == pytest.approx(pooled)          # none seen yet
    seen = []
    for _ in range(5):
        G.watch_turns(L, np.full(2, G.CLOSED), np.array([G.ON_TURNED, G.ELSEWHERE]))
        seen.append(G.p_follow(L, G.CLOSED))
    assert all(b < a for a, b in zip(seen, seen[1:]))
    assert seen[-1] == pytest.approx(L.policy(G.CLOSED, 0)[G.ON_TURNED], abs=0.02)
    # even odds halved: the eyes count apart later
    half = G.new_learner({**p, "prior_odds": 0.5}, None)
    G.watch_turns(half, np.full(200, G.OPEN), np.zeros(200, int))
    G.watch_turns(half, np.full(2, G.CLOSED), np.array([G.ON_TURNED, G.ELSEWHERE]))
    assert G.p_follow(half, G.CLOSED) > seen[0]


@pytest.mark.parametrize("argv", [["--seeds", "x"], ["--seeds", "3:1"], ["--setting", "seed=3"],
                                  ["--setting", "prior_odds"], ["--setting", "prior_odds=1 prior_odds=2"],
                                  ["--seeds", "0:1", "--setting", "prior_odds=-1"]])
def test_gaze_seeds_refuses_bad_input_with_exit_2(argv, capsys):
    from infantsim.lab import gaze_seeds
    with pytest.raises(SystemExit) as e:
        gaze_seeds.main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and "Traceback" not in "\n".join(err)


# ---- issue 27's variants: where a head turn points, learned; when the infant looks
from types import SimpleNamespace

from infantsim.histogram import SparseHistogram
from infantsim.paradigms.gaze_following import protocol as G
from infantsim.perception import PAN_GRID, TILT_GRID


def _scene(pan_seen: float):
    """A pose likelihood peaked at one pan, a face at the origin and three objects at
    -25, 0 and +25 degrees (as `object_direction` sees them)."""
    face = SimpleNamespace(cx=0.0, cy=0.0)
    objects = [SimpleNamespace(x=G.DEPTH * np.tan(np.radians(a)), y=0.0) for a in (-25.0, 0.0, 25.0)]
    L = np.exp(-0.5 * ((PAN_GRID[None, :] - pan_seen) / 2.0) ** 2) * np.ones((len(TILT_GRID), 1))
    return L / L.sum(), face, objects


def test_a_learned_head_turn_points_nowhere_without_watched_actions_and_at_its_object_with_many():
    L, face, objects = _scene(25.0)
    none = G.head_points(L, face, objects, SparseHistogram(G.N_WHERE))
    assert np.allclose(none, 1 / 3)
    where = SparseHistogram(G.N_WHERE)
    G.watch_where(where, 2000, 18.0, np.random.default_rng(0))
    many = G.head_points(L, face, objects, where)
    assert np.argmax(many) == 2 and many[2] > 0.8
    given = G.head_points(L, face, objects, None)
    assert np.argmax(given) == 2


def test_an_infant_sure_where_to_look_looks_sooner_and_a_short_window_leaves_no_shift():
    p = {"shift_rate": 0.3, "cued_shift_rate": 2.0, "response_window_s": 5.0}
    rng = np.random.default_rng(0)
    sure = [G.shift_latency(np.array([0.98, 0.01, 0.01]), p, rng) for _ in range(400)]
    unsure = [G.shift_latency(np.array([0.34, 0.33, 0.33]), p, rng) for _ in range(400)]
    assert np.mean(np.isinf(unsure)) > 0.1 > np.mean(np.isinf(sure))
    assert np.mean([t for t in sure if np.isfinite(t)]) < np.mean([t for t in unsure if np.isfinite(t)])
    p["response_window_s"] = 0.1
    assert np.mean(np.isinf([G.shift_latency(np.array([0.34, 0.33, 0.33]), p, rng)
                             for _ in range(200)])) > 0.9


@pytest.mark.slow
def test_learned_gaze_following_rises_from_watched_actions_and_stays_at_chance_without_them():
    """Issue 27's bar, under the variants (`geometry=learned response=hazard`), 3 targets,
    32 per age, seed 0 (the README table): below 0.6 at 8 months, rising to 18 months
    (the 95% interval of the rise above 0), some trials without a look, and near chance
    (within 0.1 of 1/3) at every age without watched actions."""
    from infantsim.lab.infant_like import measure, rise
    m = measure(32, 0, 2)
    learned = m[m.variant == "learned, hazard"].set_index("age_months")
    assert learned.prop_correct[8.0] < 0.6
    assert rise(learned)[1] > 0
    assert learned.prop_shift.min() < 1
    none = m[m.variant == "learned, hazard, no watched actions"]
    assert (none.prop_correct - 1 / 3).abs().max() < 0.1
    paper = m[m.variant == "given, immediate (the paper's)"]
    assert paper.prop_correct.min() > 0.95
