"""Eq. 5 and Eq. 8 against brute-force enumeration of the joint distribution."""

import itertools
import math

import numpy as np
import pytest

from infantsim import EgocentricForwardModel, GridBody, Learner, Stage, TabularForwardModel

S, A, G = 4, 3, 3


def random_learner(seed, stage=Stage.INFERRING_INTENT):
    rng = np.random.default_rng(seed)
    fwd = TabularForwardModel(S, A, alpha=0.3)
    n = 200
    fwd.update(rng.integers(0, S, n), rng.integers(0, A, n), rng.integers(0, S, n))
    lrn = Learner(S, A, G, fwd, stage, alpha_prior=0.2, alpha_state=0.1, alpha_goal=0.5)
    for _ in range(12):
        g = int(rng.integers(G))
        states = rng.integers(0, S, 8)
        lrn.watch(states, rng.integers(0, A, 7), g)
        lrn.observe_goal(g)
    return lrn


def joint(lrn):
    """Dense P(s, a, s', g) = P(g) P(s|g) P(a|s,g) P(s'|s,a), term by term."""
    J = np.zeros((S, A, S, G))
    for s, a, s2, g in itertools.product(range(S), range(A), range(S), range(G)):
        J[s, a, s2, g] = (lrn.goal_prior.prob(0, g) * lrn.state_model.prob(g, s)
                          * lrn.prior.prob(s * G + g, a) * lrn.forward.prob(s, a, s2))
    return J


@pytest.mark.parametrize("seed", range(5))
def test_eq5_action_posterior_matches_enumeration(seed):
    lrn = random_learner(seed)
    J = joint(lrn)
    for s, s2, g in itertools.product(range(S), range(S), range(G)):
        brute = J[s, :, s2, g] / J[s, :, s2, g].sum()
        np.testing.assert_allclose(lrn.action_posterior(s, s2, g), brute, rtol=1e-10)


@pytest.mark.parametrize("seed", range(5))
def test_eq8_intent_matches_enumeration(seed):
    lrn = random_learner(seed)
    J = joint(lrn)
    for s, a, s2 in itertools.product(range(S), range(A), range(S)):
        brute = J[s, a, s2, :] / J[s, a, s2, :].sum()
        np.testing.assert_allclose(lrn.intent(s, a, s2), brute, rtol=1e-9)
    for s, s2 in itertools.product(range(S), range(S)):          # actions not observed
        m = J[s, :, s2, :].sum(axis=0)
        np.testing.assert_allclose(lrn.intent(s, None, s2), m / m.sum(), rtol=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_accumulated_intent_matches_trajectory_enumeration(seed):
    lrn = random_learner(seed)
    rng = np.random.default_rng(100 + seed)
    states, actions = rng.integers(0, S, 7).tolist(), rng.integers(0, A, 6).tolist()
    tracker = lrn.intent_tracker()
    for t in range(6):
        post = tracker.update(states[t], actions[t], states[t + 1])
        brute = np.array([
            lrn.goal_prior.prob(0, g) * lrn.state_model.prob(g, states[0]) * math.prod(
                lrn.prior.prob(states[k] * G + g, actions[k])
                * lrn.forward.prob(states[k], actions[k], states[k + 1]) for k in range(t + 1))
            for g in range(G)])
        np.testing.assert_allclose(post, brute / brute.sum(), rtol=1e-9)


def test_locked_components_do_not_learn_and_are_not_used():
    l1 = random_learner(0, Stage.BODY_BABBLING)
    assert len(l1.prior) == 0 and len(l1.state_model) == 0 and len(l1.goal_prior) == 0
    np.testing.assert_allclose(l1.intent(0, 1, 2), np.full(G, 1 / G))   # cannot infer intent
    l2 = random_learner(0, Stage.BODY_IMITATION)
    assert len(l2.prior) > 0 and len(l2.state_model) == 0 and len(l2.goal_prior) == 0
    l3 = random_learner(0, Stage.OBJECT_IMITATION)
    assert len(l3.state_model) > 0 and len(l3.goal_prior) == 0
    l4 = random_learner(0)
    # stage 2 uses only P(s'|s,a) P(a|s,g): the state and goal terms are dropped
    J = np.array([l4.prior.prob(1 * G + g, 2) for g in range(G)])
    l2b = Learner(S, A, G, l4.forward, Stage.BODY_IMITATION)
    l2b.prior = l4.prior
    np.testing.assert_allclose(l2b.intent(1, 2, 3), J / J.sum(), rtol=1e-9)


def test_stage1_learner_babbles_instead_of_imitating():
    lrn = random_learner(0, Stage.BODY_BABBLING)
    rng = np.random.default_rng(0)
    acts = [lrn.act(0, 0, rng) for _ in range(3000)]
    counts = np.bincount(acts, minlength=A) / len(acts)
    np.testing.assert_allclose(counts, np.full(A, 1 / A), atol=0.03)


def test_unobserved_actions_become_soft_counts():
    body = GridBody(3, 3)
    fwd = EgocentricForwardModel(body, 5)
    s = np.array([0, 1, 2, 5])
    fwd.update(np.repeat(4, 50), np.arange(50) % 5, np.repeat(4, 50) + np.array(
        [3, -3, 1, -1, 0] * 10))              # every action works on a free body
    lrn = Learner(9, 5, 1, fwd, Stage.BODY_IMITATION)
    lrn.watch(s, None, 0)
    assert lrn.prior.total(0) == pytest.approx(1.0)
    assert np.argmax(lrn.prior.probs(0)) == 2           # 0 -> 1 is an east move


def test_map_and_probability_matching():
    lrn = random_learner(3)
    rng = np.random.default_rng(0)
    lrn.action_selection = "sample"
    acts = [lrn.act(1, 0, rng) for _ in range(200)]
    assert len(set(acts)) > 1


def test_normalising_logs_gives_numpys_bits_for_any_number_of_goals():
    """`_normalise_logs` sums fewer than 8 terms in Python, relying on numpy summing them
    in order; it must give exactly what numpy's own exp, sum and divide give."""
    from infantsim.learner import _normalise_logs
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 5, 7, 8, 9, 20):
        for _ in range(300):
            logs = (rng.standard_normal(n) * rng.uniform(0, 30)).tolist()
            p = np.array(logs) - max(logs)
            np.exp(p, out=p)
            want = p / np.add.reduce(p)
            assert _normalise_logs(logs).tobytes() == want.tobytes(), (n, logs)


@pytest.mark.parametrize("gate,stage", [("bayes", None), ("evidence", None), ("none", None),
                                        ("bayes", Stage.OBJECT_IMITATION)])
def test_what_the_learner_keeps_is_forgotten_when_it_learns(gate, stage):
    """Interleaved with learning of every kind, the kept decisions and intents are those of
    a learner built afresh from the same experience (which has kept nothing)."""
    rng = np.random.default_rng(7)
    fwd = lambda: TabularForwardModel(S, A, alpha=0.3)   # noqa: E731
    kept = Learner(S, A, G, fwd(), stage, gate=gate, alpha_state=0.1)
    steps = []                                   # the experience, to replay into a fresh one
    for k in range(40):
        kind = k % 4
        if kind == 0:
            x = (rng.integers(0, S, 5), rng.integers(0, A, 5), rng.integers(0, S, 5))
        elif kind == 1:
            x = (rng.integers(0, S, 6), rng.integers(0, A, 5), int(rng.integers(G)))
        elif kind == 2:
            x = (int(rng.integers(G)),)
        else:                                    # a model changed in place, then said so
            x = (rng.integers(0, S, 30), rng.integers(0, A, 30), rng.integers(0, S, 30))
        steps.append((kind, x))
        fresh = Learner(S, A, G, fwd(), stage, gate=gate, alpha_state=0.1)
        for lrn, todo in ((kept, [(kind, x)]), (fresh, steps)):
            for kd, y in todo:
                if kd == 0:
                    lrn.learn_forward(*y)
                elif kd == 1:
                    lrn.watch(*y)
                elif kd == 2:
                    lrn.observe_goal(*y)
                else:
                    lrn.forward.update(*y)
                    lrn.model_changed()
        kept.begin_episode()                     # the same trail (an episode's) in both
        for s, g in itertools.product(range(S), range(G)):
            assert kept.desired_next_state(s, g) == fresh.desired_next_state(s, g)
            a = int(rng.integers(A))
            s2 = int(rng.integers(S))
            assert kept.intent(s, a, s2).tolist() == fresh.intent(s, a, s2).tolist()
            seed = int(rng.integers(2**31))
            assert (kept.act(s, g, np.random.default_rng(seed))
                    == fresh.act(s, g, np.random.default_rng(seed)))
