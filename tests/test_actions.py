"""The HMM action library: ActionHMM is hmmlearn's GaussianHMM, and the warm start."""

import numpy as np
import pytest
from hmmlearn.hmm import GaussianHMM
from scipy.special import logsumexp

from infantsim import InfantsimError
from infantsim.action_hmm import ActionHMM, row_logsumexp
from infantsim.actions import ActionLibrary, fit_hmm


def _walks(rng, n=4, frames=30, dims=3):
    return [np.cumsum(rng.normal(0, 0.1, (frames + k, dims)), axis=0) for k in range(n)]


def test_row_logsumexp_is_scipys():
    rng = np.random.default_rng(0)
    for k in range(300):
        a = rng.normal(0, [1, 30, 700][k % 3], (int(rng.integers(1, 40)), int(rng.integers(2, 7))))
        a[rng.random(a.shape) < 0.15] = -np.inf
        a[:, 1] = np.where(rng.random(len(a)) < 0.3, a[:, 0], a[:, 1])      # ties at the max
        a[0] = -np.inf                                                       # an impossible frame
        with np.errstate(divide="ignore", invalid="ignore"):
            ref = logsumexp(a, axis=1, keepdims=True)
        ours = row_logsumexp(a)
        assert ours.shape == ref.shape
        assert np.array_equal(np.isfinite(ours), np.isfinite(ref))
        np.testing.assert_allclose(ours[np.isfinite(ref)], ref[np.isfinite(ref)], rtol=1e-12, atol=0)
        assert np.array_equal(ours[~np.isfinite(ref)], ref[~np.isfinite(ref)])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_action_hmm_fits_and_scores_as_hmmlearn(seed):
    rng = np.random.default_rng(seed)
    seqs = _walks(rng)
    X, lengths = np.concatenate(seqs), [len(s) for s in seqs]
    kw = dict(n_components=4, covariance_type="diag", min_covar=1e-3, n_iter=15, random_state=seed)
    ref, ours = GaussianHMM(**kw).fit(X, lengths), ActionHMM(**kw).fit(X, lengths)
    close = dict(rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(ours.monitor_.history, ref.monitor_.history, **close)  # log likelihoods
    for name in ("startprob_", "transmat_", "means_", "_covars_"):
        np.testing.assert_allclose(getattr(ours, name), getattr(ref, name), **close, err_msg=name)
    np.testing.assert_allclose(ours.score(X, lengths), ref.score(X, lengths), **close)
    for s in seqs + _walks(rng, 2):
        assert ours.viterbi_loglik(s) == ours.decode(s)[0]
        np.testing.assert_allclose(ours.viterbi_loglik(s), ref.decode(s)[0], **close)


def _kmeans_fits(monkeypatch):
    from sklearn.cluster import KMeans
    calls, fit = [], KMeans.fit
    monkeypatch.setattr(KMeans, "fit", lambda self, *a, **k: calls.append(1) or fit(self, *a, **k))
    return calls


def _one_action(rng, n=4):
    base = np.cumsum(np.full((40, 4), 0.02), axis=0)
    return [base + rng.normal(0, 0.02, base.shape) for _ in range(n)]


def test_cold_library_refits_from_scratch_on_all_sequences(monkeypatch):
    seqs = _one_action(np.random.default_rng(3))
    calls = _kmeans_fits(monkeypatch)
    lib = ActionLibrary(seed=7)
    assert not lib.warm_start                                # the paper's retraining
    assert [lib.observe(s)[:2] for s in seqs] == [(0, True)] + [(0, False)] * 3
    assert len(calls) == 4                                   # k-means at every refit
    ref = fit_hmm(seqs, seed=7)                              # as before warm starts
    for name in ("startprob_", "transmat_", "means_", "_covars_"):
        assert np.array_equal(getattr(lib.models[0], name), getattr(ref, name)), name


def test_warm_library_refits_from_the_models_own_means(monkeypatch):
    seqs = _one_action(np.random.default_rng(3))
    calls = _kmeans_fits(monkeypatch)
    lib = ActionLibrary(seed=7, warm_start=True)
    for s in seqs:
        lib.observe(s)
    assert len(lib) == 1 and len(calls) == 1                 # k-means for the new model only
    m = lib.models[0]
    assert np.isfinite(m.means_).all() and np.isfinite(m._covars_).all()
    np.testing.assert_allclose(m.transmat_.sum(axis=1), 1.0)
    # the refit began at the previous means: it equals fit_hmm started there
    start = fit_hmm(seqs[:3], seed=7, start=fit_hmm(seqs[:2], seed=7, start=fit_hmm(seqs[:1], seed=7)))
    again = fit_hmm(seqs, seed=7, start=start)
    assert np.array_equal(again.means_, m.means_)
    assert not np.array_equal(again.means_, fit_hmm(seqs, seed=7).means_)


def test_a_shorter_sequence_that_cuts_the_states_refits_from_scratch(monkeypatch):
    rng = np.random.default_rng(4)
    long, short = _one_action(rng, 1)[0], _one_action(rng, 1)[0][:3]      # 3 frames: 3 states
    calls = _kmeans_fits(monkeypatch)
    lib = ActionLibrary(n_states=5, epsilon=-1e9, seed=1, warm_start=True)
    lib.observe(long)
    lib.observe(short)
    assert lib.models[0].n_components == 3 and len(calls) == 2


def test_the_object_lift_setting_reaches_the_library(monkeypatch):
    from infantsim.lab import registry
    from infantsim.paradigms.object_lift import protocol
    p = registry.get("object_lift")
    assert p.parameters({}, "frames_differ")["hmm_warm_start"] is False
    assert p.parameters({"hmm_warm_start": "true"}, "frames_differ")["hmm_warm_start"] is True
    with pytest.raises(InfantsimError, match="hmm_warm_start"):
        p.parameters({"hmm_warm_start": "maybe"}, "frames_differ")
    seen = []

    class Spy(ActionLibrary):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            seen.append(self.warm_start)

    monkeypatch.setattr(protocol, "ActionLibrary", Spy)
    from infantsim.lab.runner import plan, run_one
    sets = {"demos": "3", "iterations": "1", "push_train": "1", "push_demos": "1", "hmm_warm_start": "true"}
    run_one(plan(p, 1, 0, conditions=["frames_differ"], overrides=sets)[0])
    assert seen[0] is True
