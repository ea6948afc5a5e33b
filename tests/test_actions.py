"""The HMM action library: ActionHMM is hmmlearn's GaussianHMM."""

import numpy as np
import pytest
from hmmlearn.hmm import GaussianHMM
from scipy.special import logsumexp

from infantsim.action_hmm import ActionHMM, row_logsumexp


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
