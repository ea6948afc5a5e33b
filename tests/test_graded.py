"""The one rule of issue 26: a term is used as far as Bayesian model comparison says its
contexts carry information (`SparseHistogram.informative`, `Learner(gate="bayes")`)."""

import math

import numpy as np
import pytest

from infantsim.histogram import SparseHistogram
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel


def test_informative_is_the_prior_before_data_and_grows_with_data_that_differ():
    h = SparseHistogram(2, 0.1)
    assert h.informative(0) == pytest.approx(0.5)                 # even odds, no data
    assert h.informative(0, math.log(3.0)) == pytest.approx(0.75)
    h.update(np.full(200, 1), np.zeros(200, int))                 # a context always "0"
    ws = []
    for k in range(6):                                            # another, half "1"
        h.update([0, 0], [0, 1])
        ws.append(h.informative(0))
    assert all(b > a for a, b in zip(ws, ws[1:])) and ws[-1] > 0.99
    # contexts that look like the pool are not informative (Occam's razor)
    same = SparseHistogram(2, 0.1)
    same.update([0] * 20 + [1] * 20, [0, 1] * 20)
    assert same.informative(0) < 0.5 and same.informative(1) < 0.5


def test_informative_scales_counts_to_effective_observations():
    """A stream whose frames repeat counts once, in the model comparison too."""
    a, b = SparseHistogram(3, 0.1), SparseHistogram(3, 0.1)
    a.update([0, 1], [0, 1])
    b.update([0, 1], [0, 1])
    a.update([0] * 50, [2] * 50, effective=1)        # one held posture, 50 frames
    b.update([0], [2])
    raw = SparseHistogram(3, 0.1)
    raw.update([0, 1], [0, 1])
    raw.update([0] * 50, [2] * 50)
    for c in (0, 1):
        assert a.informative(c) == pytest.approx(b.informative(c))
    assert raw.informative(0) < b.informative(0) - 0.1       # every frame counted


def _learner(**kw):
    return Learner(3, 2, 2, TabularForwardModel(3, 2, 0.1), **kw)


def _babble(lrn, n=200):
    rng = np.random.default_rng(0)
    s = rng.integers(3, size=n)
    a = rng.integers(2, size=n)
    lrn.learn_forward(s, a, (s + a) % 3, stream=False)   # action 1 moves on, 0 stays


def test_use_of_the_prior_model_is_graded_by_what_a_context_has_seen():
    lrn = _learner()
    _babble(lrn)
    for _ in range(30):                                   # goal 1: anything, everywhere
        lrn.watch([1, 2], [int(_ % 2)], 1, stream=False)
    uses = []
    for _ in range(6):                                    # goal 0 from state 0: always 1
        lrn.watch([0, 1], [1], 0)
        uses.append(lrn.action_prior(0, 0)[1])
    assert all(b > a for a, b in zip(uses, uses[1:]))
    own = lrn.policy(0, 0)[1]
    pooled = lrn.prior.null_probs()[1]
    assert pooled < uses[0] and uses[-1] <= own + 1e-12 and own - uses[-1] < 0.05


def test_a_term_is_used_only_as_far_as_the_terms_before_it():
    """Without babbling the forward model has seen nothing, so the prior model is not
    used however much was watched: the stage drives behaviour."""
    none, some = _learner(), _learner()
    _babble(some)
    for lrn in (none, some):
        for _ in range(10):
            lrn.watch([0, 1], [1], 0)
            lrn.watch([2, 2], [0], 1)
    assert none.uses()["forward"] == 0.0 and none.uses()["prior"] == 0.0
    assert none.stage == 0 and none.stage_expected == 0.0
    assert np.allclose(none.action_prior(0, 0), none.prior.null_probs())
    assert some.uses()["prior"] > 0.5 and some.stage >= 2
    assert some.stage_expected == pytest.approx(sum(some.uses().values()))
    assert some.action_prior(0, 0)[1] > none.action_prior(0, 0)[1]


def test_prior_odds_move_the_use_smoothly_and_zero_odds_use_nothing():
    out = []
    for odds in (0.0, 0.5, 1.0, 2.0):
        lrn = _learner(prior_odds=odds)
        _babble(lrn)
        for _ in range(3):
            lrn.watch([0, 1], [1], 0)
        lrn.watch([2, 0], [0], 1)
        out.append(lrn.uses()["prior"])
    assert out[0] == 0.0 and out[1] < out[2] < out[3]


def test_the_goal_prior_is_weighed_against_the_uniform():
    lrn = _learner()
    _babble(lrn)
    lrn.watch([0, 1], [1], 0)
    before = lrn.goal_logprior()
    for _ in range(20):
        lrn.observe_goal(0)
    after = lrn.goal_logprior()
    assert before[0] - before[1] < after[0] - after[1]
    assert lrn.goal_prior.informative(0, 0.0, "uniform") > 0.99


def test_whole_term_gates_stay_beside_the_graded_one():
    lrn = _learner(gate="none")
    _babble(lrn)
    lrn.watch([0, 1], [1], 0)
    assert np.allclose(lrn.action_prior(0, 0), lrn.policy(0, 0))   # used whole
    assert 0.0 < lrn.uses()["prior"] < 1.0        # the stage is still measured by Bayes
    with pytest.raises(Exception, match="gate must be"):
        _learner(gate="threshold")
    with pytest.raises(Exception, match="prior_odds"):
        _learner(prior_odds=-1)


@pytest.mark.parametrize("paradigm, condition, age, measure", [
    ("gaze_following", "eyes_closed", 9.0, "p_follow"),
    ("facial_imitation", "associative", 0.69, "matching_contrast"),
])
def test_maturation_gates_the_terms_in_gaze_and_facial_imitation(paradigm, condition, age, measure):
    """Maturation does what its name says in every paradigm: the timeline, not what was
    learned, decides how far a term is used, so the same infants (same seeds) differ."""
    from infantsim.lab.runner import batch
    runs = [batch(paradigm, 3, 0, [age], [condition], 1, development=d)[0].sort_values("subject")
            for d in ("experience", "maturation")]
    assert not np.allclose(runs[0][measure].to_numpy(), runs[1][measure].to_numpy())


def test_no_paradigm_keeps_an_inference_rule_of_its_own():
    """Whether a term is used is decided in the Learner only: no paradigm computes a
    marginal likelihood or reads raw counts to decide what to expect."""
    import re
    from pathlib import Path
    root = Path(__file__).resolve().parent.parent / "paradigms"
    rule = re.compile(r"\b(betaln|gammaln|lgamma|expit|prior_counts|usable_evidence)\b")
    found = [f"{p.relative_to(root)}:{i}" for p in root.rglob("*.py") if p.name != "constants.py"
             for i, line in enumerate(p.read_text().splitlines(), 1) if rule.search(line)]
    assert not found, found


def test_graded_measure_tells_a_step_from_a_ramp_and_says_its_uncertainty():
    """`python -m infantsim.lab.graded`: a linear rise over four ages has a largest step of a
    third of the rise, a switch all of it; the bootstrap interval brackets the point value,
    and a curve whose cells are noise around a flat line is not called graded."""
    import numpy as np
    import pandas as pd
    from infantsim.lab.graded import effect_row, largest_share

    assert largest_share(np.array([0.0, 1.0, 2.0, 3.0]), 1) == pytest.approx(1 / 3)
    assert largest_share(np.array([0.0, 0.0, 3.0, 3.0]), 1) == pytest.approx(1.0)
    assert largest_share(np.array([3.0, 2.0, 1.0, 0.0]), -1) == pytest.approx(1 / 3)
    assert largest_share(np.array([0.0, 1.0, 0.0]), 1) == float("inf")
    rng = np.random.default_rng(0)
    ramp = pd.DataFrame({"age_months": np.repeat([0.0, 3.0, 6.0, 9.0], 40),
                         "m": np.repeat([0.0, 1.0, 2.0, 3.0], 40) + rng.normal(0, 0.1, 160)})
    r = effect_row(ramp, "m", 1, np.random.default_rng(1))
    lo, hi = (float(x) for x in r["share 95% CI"].strip("[]").split(","))
    assert r["graded"] and lo <= r["largest step share"] <= hi and r["P(graded)"] > 0.99
    flat = ramp.assign(m=rng.normal(0, 1, 160))
    f = effect_row(flat, "m", 1, np.random.default_rng(1))
    assert f["P(graded)"] < 0.5, f
