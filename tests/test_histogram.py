import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from infantsim import InfantsimError, SparseHistogram, TabularForwardModel, encode


def test_pseudocount_estimate():
    h = SparseHistogram(4, alpha=0.5)
    h.update([0, 0, 0, 1], [2, 2, 1, 3])
    assert h.prob(0, 2) == pytest.approx((2 + 0.5) / (3 + 2.0))
    assert h.prob(0, 0) == pytest.approx(0.5 / 5.0)
    assert h.prob(7, 1) == pytest.approx(0.25)          # unseen condition: uniform
    assert h.probs(0).sum() == pytest.approx(1.0)


def test_batch_update_equals_scalar_adds():
    rng = np.random.default_rng(0)
    c, o = rng.integers(0, 30, 500), rng.integers(0, 7, 500)
    w = rng.random(500)
    a, b = SparseHistogram(7, 0.1), SparseHistogram(7, 0.1)
    a.update(c, o, w)
    for ci, oi, wi in zip(c.tolist(), o.tolist(), w.tolist()):
        b.add(ci, oi, wi)
    for ci in range(30):
        np.testing.assert_allclose(a.probs(ci), b.probs(ci))


def test_a_one_step_update_is_the_batch_update_to_the_bit():
    """`update` of one pair (the scalar path through `add`) leaves every sum as the batch
    path leaves it (here reached with explicit unit weights), for every kind of
    `effective` a caller passes: none, a stream's int, a float, zero."""
    rng = np.random.default_rng(3)
    for effective in (None, 1, 0.37, 0, 2.5):
        one, batch = SparseHistogram(7, 0.1), SparseHistogram(7, 0.1)
        for c, o in zip(rng.integers(0, 5, 40).tolist(), rng.integers(0, 7, 40).tolist()):
            one.update([c], [o], effective=effective)
            batch.update([c], [o], weights=[1.0], effective=effective)
        for name in ("_rows", "_totals", "_eff", "_pooled", "_pooled_total", "_effective",
                     "version"):
            a, b = getattr(one, name), getattr(batch, name)
            assert repr(a) == repr(b), (effective, name)


def test_memory_grows_with_observations_not_support():
    n_states, n_actions = 10**6, 5
    fwd = TabularForwardModel(n_states, n_actions)
    rng = np.random.default_rng(1)
    s = rng.integers(0, n_states, 20_000)
    a = rng.integers(0, n_actions, 20_000)
    s2 = np.clip(s + rng.integers(-1, 2, 20_000), 0, n_states - 1)
    fwd.update(s, a, s2)
    assert fwd.hist.n_entries <= 20_000                 # not 5e6 x 1e6
    i = int(np.argmax(s))
    p = fwd.prob(int(s[i]), int(a[i]), int(s2[i]))
    assert 0 < p <= 1
    assert sum(fwd.predict(int(s[i]), int(a[i])).values()) <= 1.0 + 1e-12


def test_encode_mixed_radix():
    assert encode((3, 2), (10, 5)) == 17
    np.testing.assert_array_equal(encode((np.array([0, 1]), np.array([4, 0])), (2, 5)), [4, 5])


def test_bad_parameters():
    with pytest.raises(InfantsimError):
        SparseHistogram(0)
    with pytest.raises(InfantsimError):
        SparseHistogram(3, alpha=-1)
    with pytest.raises(InfantsimError):
        SparseHistogram(3).update([0], [3])


obs = st.lists(st.tuples(st.integers(0, 5), st.integers(0, 4),
                         st.floats(0.0, 100.0, allow_nan=False)), max_size=40)


@settings(max_examples=200, deadline=None)
@given(obs, st.floats(0.0, 5.0), st.integers(0, 5))
def test_posteriors_are_distributions(data, alpha, cond):
    h = SparseHistogram(5, alpha)
    for c, o, w in data:
        h.add(c, o, w)
    p = h.probs(cond)
    assert np.all(np.isfinite(p)) and np.all(p >= 0)
    assert p.sum() == pytest.approx(1.0)
    assert sum(h.prob(cond, o) for o in range(5)) == pytest.approx(1.0)
    e = h.entropy(cond)
    assert math.isfinite(e) and -1e-12 <= e <= math.log(5) + 1e-9
    ref = -sum(x * math.log(x) for x in p if x > 0)
    assert e == pytest.approx(ref, abs=1e-9)


@given(obs, st.floats(0.0, 5.0), st.lists(st.tuples(st.integers(-2, 8), st.integers(0, 4)),
                                          min_size=1, max_size=20), st.booleans())
def test_vectorised_reads_equal_scalar_reads(data, alpha, queries, sparse):
    """probs_at (dense table or sorted keys) gives exactly what prob gives."""
    h = SparseHistogram(5, alpha)
    for c, o, w in data:
        h.add(c, o, w)
    c, o = np.array(queries).T
    limit = SparseHistogram.DENSE_LIMIT
    SparseHistogram.DENSE_LIMIT = 0 if sparse else limit     # 0: the sorted-keys path
    try:
        got = h.probs_at(c, o)
    finally:
        SparseHistogram.DENSE_LIMIT = limit
    want = [h.prob(int(ci), int(oi)) for ci, oi in queries]
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
    h.add(0, 1, 2.0)                            # learning again unfreezes
    assert h.probs_at([0], [1])[0] == pytest.approx(h.prob(0, 1))


def test_evidence_counts_a_repeated_sample_of_a_stream_once():
    from infantsim.histogram import runs
    assert runs([3, 3, 3, 4, 4, 3]) == 3
    assert runs([1, 1, 2], [0, 1, 1]) == 3          # a sample is the tuple of the columns
    assert runs([]) == 0
    # the same watched trajectory sampled at 10 Hz and at 40 Hz: more counts, same evidence
    from infantsim.learner import Learner
    from infantsim.models import TabularForwardModel
    states, actions = [0, 0, 1, 1, 2, 2, 3], [1, 1, 1, 1, 1, 1]
    slow, fast = (Learner(4, 2, 1, TabularForwardModel(4, 2)) for _ in range(2))
    slow.watch(states, actions, 0)
    fast.watch(np.repeat(states, 4), np.repeat(actions + [1], 4)[:-1], 0)
    assert fast.state_model.count(0, 1) == 4 * slow.state_model.count(0, 1)
    assert fast.evidence() == pytest.approx(slow.evidence())
    # separate episodes (stream=False) count one each
    batch = Learner(4, 2, 1, TabularForwardModel(4, 2))
    batch.watch(states, actions, 0, stream=False)
    assert batch.state_model.evidence() == pytest.approx(7 / 3)


def _expit(x: float) -> float:
    return 1.0 / (1.0 + math.exp(-x)) if x >= 0.0 else math.exp(x) / (1.0 + math.exp(x))


def _informative_one_by_one(h: SparseHistogram, c: int, log_odds: float) -> float:
    """`informative` as it was computed before the one-pass version, for one condition."""
    row = h._rows.get(c)
    if not row or h._totals[c] <= 0.0:
        return _expit(log_odds)
    if h.alpha <= 0.0:
        return 1.0
    q, ka = h.null_probs(), h.alpha * h.n_outcomes
    er = h._eff[c]
    l1 = math.lgamma(ka) - math.lgamma(ka + sum(er.values()))
    l0 = 0.0
    for o, x in er.items():
        a = ka * q[o]
        l1 += math.lgamma(a + x) - math.lgamma(a)
        l0 += x * math.log(q[o])
    return _expit(log_odds + l1 - l0)


@given(obs, st.sampled_from([0.0, 0.01, 0.1, 1.0, 5.0]), st.floats(-3.0, 3.0))
def test_model_comparison_of_all_conditions_is_each_ones_own(data, alpha, log_odds):
    """`use` and `informative_at` compute every condition in one pass: each is, to the
    bit, the condition's own posterior of H1 computed alone, and that is the formula."""
    import copy
    h = SparseHistogram(5, alpha)
    for c, o, w in data:
        h.add(c, o, w)
    batch = copy.deepcopy(h)                # nothing read yet: no cached value in either
    seen = h.conditions()
    one = {c: _informative_one_by_one(h, c, log_odds) for c in seen + [99]}
    u = batch.use(log_odds)
    assert u == (sum(one[c] for c in seen) / len(seen) if seen else 0.0)
    assert all(batch.informative(c, log_odds) == one[c] for c in seen)     # what use kept
    at = copy.deepcopy(h).informative_at(list(reversed(seen)) + [99], log_odds)
    assert at.tolist() == [one[c] for c in reversed(seen)] + [one[99]]
    q, ka = h.null_probs(), alpha * 5
    for c in seen:
        n = [h.count(c, o) for o in range(5)]
        if sum(n) <= 0.0 or alpha <= 0.0:
            continue
        l1 = math.lgamma(ka) - math.lgamma(ka + sum(n)) + sum(
            math.lgamma(ka * q[o] + n[o]) - math.lgamma(ka * q[o]) for o in range(5))
        l0 = sum(n[o] * math.log(q[o]) for o in range(5))
        assert one[c] == pytest.approx(_expit(log_odds + l1 - l0), rel=1e-9, abs=1e-12)
