"""The speed paths compute the same numbers as the paths they stand beside (byte for
byte): a scalar path against the vector one, a whole table against its rows."""

import math

import numpy as np
import pytest

from infantsim import development
from infantsim.paradigms.failed_intent.experience import (GRIP_REACH, HAND_BINS, N_ACTIONS, N_CONTACTS,
                                               N_QUADRANTS, N_STATES, PART_BINS, HandEffects,
                                               state_code, state_codes)

SITE = (0.1, 0.2)


def _frames(rng, n):
    """Frames (hand x, y, part x, y, held), a third with the hand exactly at a bin's edge,
    some with the part exactly at the grip's reach, and a few NaN."""
    f = rng.uniform([-0.5, 0.0, -0.5, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5, 1.0], size=(n, 5))
    edges = np.array(HAND_BINS + PART_BINS + (GRIP_REACH,))
    k = rng.integers(len(edges), size=n // 3)
    f[: n // 3, 0], f[: n // 3, 1] = SITE[0] + edges[k], SITE[1]
    f[n // 3: n // 2, 2] = f[n // 3: n // 2, 0] + GRIP_REACH
    f[n // 3: n // 2, 3] = f[n // 3: n // 2, 1]
    f[-3:, :2] = np.nan
    f[-1, 4] = 0.5
    return f


def test_one_frame_s_state_is_the_vector_rule_s():
    f = _frames(np.random.default_rng(0), 30000)
    assert [state_code(*row, SITE) for row in f] == state_codes(*f.T, SITE).tolist()


def _transitions(rng, n):
    s = rng.integers(N_STATES, size=n)
    # half of them a single effect away (the rest mostly not an effect: not learned from)
    near = s + N_QUADRANTS * rng.integers(-1, 2, size=n) + N_QUADRANTS * N_CONTACTS * rng.integers(-1, 2, size=n)
    s2 = np.where(np.arange(n) % 2 == 0, np.clip(near, 0, N_STATES - 1), rng.integers(N_STATES, size=n))
    return s.tolist(), rng.integers(N_ACTIONS, size=n).tolist(), s2.tolist()


def _state(h):
    return (h._rows, h._totals, h._eff, h._pooled, h._pooled_total, h._effective, h.version)


@pytest.mark.parametrize("alpha", [0.1, 0.0])
def test_one_transition_s_update_is_the_batch_path_s(alpha):
    scalar, batch = HandEffects(alpha), HandEffects(alpha)
    for s, a, s2 in zip(*_transitions(np.random.default_rng(1), 4000)):
        scalar.update([s], [a], [s2])
        batch._update_batch([s], [a], [s2], stream=False)
    assert _state(scalar.hist) == _state(batch.hist)


@pytest.mark.parametrize("alpha", [0.1, 0.0])
def test_the_planning_kernel_is_each_context_s_distribution(alpha):
    h = HandEffects(alpha)
    n = N_ACTIONS * N_CONTACTS * N_QUADRANTS
    assert np.array_equal(h.kernel(), np.array([h.hist.probs(c) for c in range(n)]))  # empty
    s, a, s2 = _transitions(np.random.default_rng(2), 3000)
    h.update(s[:1500], a[:1500], s2[:1500])          # some contexts stay unseen
    assert np.array_equal(h.kernel(), np.array([h.hist.probs(c) for c in range(n)]))
    for x, y, z in zip(s[1500:2000], a[1500:2000], s2[1500:2000]):   # the scalar path,
        h.update([x], [y], [z])                                       # then a stream
    h.update(s[2000:], a[2000:], s2[2000:], stream=True)
    assert np.array_equal(h.kernel(), np.array([h.hist.probs(c) for c in range(n)]))


def _reach_by_einsum(h, goal, horizon):
    """The planner's dynamic programme as first written: the reference for `reach`."""
    succ = np.array([[N_STATES if (t := h.apply(s, e)) is None else t for e in range(h.n_effects)]
                     for s in range(N_STATES)])
    ctx = np.array([[h._context(s, a) for a in range(N_ACTIONS)] for s in range(N_STATES)])
    kc, v = h.kernel()[ctx], np.append(goal.astype(float), 0.0)
    q = np.zeros((N_STATES, N_ACTIONS))
    for _ in range(horizon):
        q = np.einsum("sae,se->sa", kc, v[succ])
        v[:N_STATES] = np.maximum(goal, q.max(axis=1))
    return q


@pytest.mark.parametrize("seen", [0, 200, 3000])
def test_the_planner_s_matrix_products_are_the_dynamic_programme(seen):
    """`reach` sums in BLAS's order: the same numbers to rounding, and the same commands
    within the MAP's tie tolerance (1e-12) at every state."""
    from infantsim.paradigms.failed_intent.experience import AT_SITE, HORIZON
    h = HandEffects()
    s, a, s2 = _transitions(np.random.default_rng(3), seen)
    h.update(s, a, s2)
    got, want = h.reach(AT_SITE, HORIZON), _reach_by_einsum(h, AT_SITE, HORIZON)
    assert np.abs(got - want).max() < 1e-14
    best = lambda q: q >= q.max(axis=1, keepdims=True) - 1e-12     # noqa: E731
    assert np.array_equal(best(got), best(want))


def test_the_schedule_s_hours_are_its_rates_summed_step_by_step():
    for kind in development.KINDS:
        for age in [-6.0, -5.5, -0.01, 0.0, 0.69, 1.38, 2.99, 3.0, 9.0, 12.0, 17.75, 24.0, 36.0]:
            n = max(1, int(math.ceil((age - development.PRENATAL_START) / 0.05)))
            a = np.linspace(development.PRENATAL_START, age, n + 1)
            mid = (a[:-1] + a[1:]) / 2
            rate = np.array([development.awake_hours(x) * development.share(kind, x) for x in mid]
                            ) * development.DAYS_PER_MONTH
            want = 0.0 if age <= development.PRENATAL_START else float((rate * np.diff(a)).sum())
            development.hours.cache_clear()
            assert development.hours(kind, age) == want, (kind, age)


def test_body_babbling_s_evaluation_is_its_sum_over_every_outcome():
    """`evaluate`'s shortcuts (the reference's predictions kept, one number for every
    outcome the learned model has not seen, a (s, a) whose counts have not grown not
    recomputed) give the sums over `prob` of each outcome."""
    from infantsim.models import TabularForwardModel
    from infantsim.paradigms.body_babbling import protocol as bb
    rng = np.random.default_rng(4)
    n, k = 30, 4
    ref, model = TabularForwardModel(n, k, alpha=0.0), TabularForwardModel(n, k, alpha=0.01)
    ref.update(rng.integers(n, size=3000), rng.integers(k, size=3000), rng.integers(n, size=3000))
    held = np.stack([rng.integers(n, size=400), rng.integers(k, size=400),
                     rng.integers(n, size=400)], axis=1)
    memo, batch = {}, None
    # some conditions never seen, then most, then the same transitions again: counts grow
    # with no outcome new to its condition
    for seen in (0, 50, 2000, "again"):
        if seen != "again":
            batch = rng.integers(n, size=seen), rng.integers(k, size=seen), rng.integers(n, size=seen)
        model.update(*batch)
        tv, hits = [], 0
        for s, a, s2 in held.tolist():
            true, pred = ref.predict(s, a), model.predict(s, a)
            learned = {o: model.prob(s, a, o) for o in set(true) | set(pred)}
            rest = 1.0 - sum(learned.values())
            tv.append(0.5 * (sum(abs(learned.get(o, 0.0) - true.get(o, 0.0)) for o in learned) + rest))
            hits += (max(pred, key=pred.__getitem__) if pred else -1) == s2
        want = (float(np.mean(tv)), hits / len(held))
        assert bb.evaluate(model, ref, held, memo) == want == bb.evaluate(model, ref, held)
