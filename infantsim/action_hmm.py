"""hmmlearn's GaussianHMM with a cheaper hot path; imported lazily (hmmlearn takes ~1.5 s).

Same model, same Baum-Welch: the same bits as hmmlearn with scipy 1.17's logsumexp, and
within 1e-12 of hmmlearn whatever scipy's (tests/test_actions.py).
What goes: scipy.special.logsumexp in each E-step's posteriors (~0.17 ms a call, mostly its
array-API dispatch), replaced by the same operations in numpy; a Python round per sequence
for the emission densities and posteriors, now done for all sequences at once (both are row
by row); and, in scoring, `decode`'s input and parameter checks.
"""

from __future__ import annotations

import numpy as np
from hmmlearn import _hmmc, _utils
from hmmlearn.hmm import GaussianHMM


def row_logsumexp(a: np.ndarray) -> np.ndarray:
    """scipy.special.logsumexp(a, axis=1, keepdims=True) for real 2-D a, by the steps of
    scipy's `_logsumexp` (1.17, b=None): the maximum's m terms are kept out of the sum and
    added back as log(m); a non-finite result falls back to log(sum(exp(a)))."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        a_max = np.max(a, axis=1, keepdims=True)
        at_max = a == a_max
        m = np.sum(at_max.astype(a.dtype), axis=1, keepdims=True, dtype=a.dtype)
        rest = np.where(at_max, -np.inf, a)
        s = np.sum(np.exp(rest - a_max), axis=1, keepdims=True, dtype=a.dtype)
        s = np.where(s == 0, s, s / m)
        out = np.log1p(s) + np.log(m) + a_max
        finite = np.isfinite(out)
        if not finite.all():
            out = np.where(finite, out, np.log(np.sum(np.exp(a), axis=1, keepdims=True)))
    return out


def _log_normalise(log_gamma: np.ndarray) -> None:
    """hmmlearn.utils.log_normalize(log_gamma, axis=1), in place."""
    if log_gamma.shape[1] == 1:
        log_gamma[:] = 0
    else:
        log_gamma -= row_logsumexp(log_gamma)


class ActionHMM(GaussianHMM):
    """GaussianHMM with the E-step above; parameters, settings and results are hmmlearn's."""

    def _compute_posteriors_log(self, fwdlattice, bwdlattice):
        log_gamma = fwdlattice + bwdlattice            # as hmmlearn's base.py
        _log_normalise(log_gamma)
        with np.errstate(under="ignore"):
            return np.exp(log_gamma)

    def _do_estep(self, X, lengths):
        if self.implementation != "log":
            return super()._do_estep(X, lengths)
        # hmmlearn's _do_estep with _fit_log inlined; sufficient statistics are still
        # accumulated sequence by sequence, in order (their sums are not re-associated)
        stats = self._initialize_sufficient_statistics()
        self._estep_begin()
        cut = np.cumsum(lengths)[:-1]
        subs = _utils.split_X_lengths(X, lengths)
        frames = np.split(self._compute_log_likelihood(X), cut)
        fwds, bwds, curr_logprob = [], [], 0
        for lf in frames:
            log_prob, fwd = _hmmc.forward_log(self.startprob_, self.transmat_, lf)
            fwds.append(fwd)
            bwds.append(_hmmc.backward_log(self.startprob_, self.transmat_, lf))
            curr_logprob += log_prob
        log_gamma = np.concatenate(fwds) + np.concatenate(bwds)
        _log_normalise(log_gamma)
        for sub_X, lf, fwd, bwd, lg in zip(subs, frames, fwds, bwds, np.split(log_gamma, cut)):
            with np.errstate(under="ignore"):
                posteriors = np.exp(lg)
            self._accumulate_sufficient_statistics(stats, sub_X, lf, posteriors, fwd, bwd)
        return stats, curr_logprob

    def viterbi_loglik(self, X: np.ndarray) -> float:
        """decode(X)[0] for one float64 sequence of a fitted model, without the checks."""
        return self._decode_viterbi(X)[0]
