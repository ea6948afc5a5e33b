"""Actions as hidden Markov models (paper section 4.3): an online library of GaussianHMMs.

Each observed sequence (frames x joint angles) is scored against every model with
hmmlearn's Viterbi decoding. If the best length-normalised log likelihood is above the
threshold epsilon (the paper: 0), the sequence joins that model, which is retrained by
Baum-Welch on all its sequences; otherwise a new model is created from it.

Settings (ours where the paper is silent): `epsilon` = 0.0; `normalise` = "frame"
(log likelihood / number of frames; "frame_dim" also divides by the dimension);
`n_states` = 5 hidden states per model; diagonal covariances with `min_covar` = 1e-3;
`n_iter` = 15 Baum-Welch iterations, each fit from hmmlearn's k-means initialisation.

Beyond the paper, `warm_start=True` (default False): a model that a sequence joins is
retrained starting from its current state means and variances (online EM) instead of
k-means (10 restarts), which then initialises only a new model (or a refit whose number of
states falls because the new sequence is shorter); the object lift runs about 30% faster.
Start and transition probabilities are drawn afresh as hmmlearn initialises them: its
M-step keeps an exact zero there at zero, and fitted models have some, so copying them
would freeze states dead.
"""

from __future__ import annotations

import logging
import warnings

import numpy as np

logging.getLogger("hmmlearn").setLevel(logging.ERROR)   # "not converging" notes on tiny data

from .errors import InfantsimError

NORMALISATIONS = ("frame", "frame_dim")


def _hmm(n_states: int, min_covar: float, n_iter: int, seed: int):
    from .action_hmm import ActionHMM      # lazily: hmmlearn's import takes ~1.5 s
    return ActionHMM(n_components=n_states, covariance_type="diag", min_covar=min_covar,
                       n_iter=n_iter, random_state=seed, algorithm="viterbi")


def fit_hmm(sequences: list[np.ndarray], n_states: int = 5, min_covar: float = 1e-3,
            n_iter: int = 15, seed: int = 0, start=None):
    """Baum-Welch on the given sequences (hmmlearn). With `start` (a fitted model with as
    many states) its means and variances replace k-means as the starting point."""
    X = np.concatenate(sequences)
    n = min(n_states, min(len(s) for s in sequences))
    model = _hmm(n, min_covar, n_iter, seed)
    if start is not None and start.n_components == n:
        model.init_params = "st"            # k-means is skipped; means_, covars_ kept
        model.means_ = start.means_.copy()
        model.covars_ = start._covars_      # diag: (n, features); the setter copies
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # hmmlearn warns on tiny data sets
        model.fit(X, [len(s) for s in sequences])
    return model


class ActionLibrary:
    def __init__(self, epsilon: float = 0.0, n_states: int = 5, normalise: str = "frame",
                 min_covar: float = 1e-3, n_iter: int = 15, seed: int = 0,
                 warm_start: bool = False):
        if normalise not in NORMALISATIONS:
            raise InfantsimError(f"normalise must be one of {NORMALISATIONS}, got {normalise!r}")
        if n_states < 1:
            raise InfantsimError(f"an action HMM needs at least one hidden state, got {n_states}")
        self.epsilon, self.n_states, self.normalise = float(epsilon), int(n_states), normalise
        self.min_covar, self.n_iter, self.seed = min_covar, n_iter, seed
        self.warm_start = bool(warm_start)
        self.models: list = []
        self.sequences: list[list[np.ndarray]] = []

    @classmethod
    def from_labelled(cls, groups: list[list[np.ndarray]], **kw) -> ActionLibrary:
        """One model per labelled group of sequences (supervised), e.g. for classification."""
        lib = cls(**kw)
        for k, seqs in enumerate(groups):
            lib.sequences.append([np.asarray(s, dtype=float) for s in seqs])
            lib.models.append(fit_hmm(lib.sequences[-1], lib.n_states, lib.min_covar, lib.n_iter,
                                      lib.seed + k))
        return lib

    def __len__(self) -> int:
        return len(self.models)

    def _norm(self, loglik: float, seq: np.ndarray) -> float:
        d = len(seq) * (seq.shape[1] if self.normalise == "frame_dim" else 1)
        return loglik / d

    def scores(self, seq: np.ndarray) -> np.ndarray:
        """Length-normalised Viterbi log likelihood of seq under every model."""
        seq = np.asarray(seq, dtype=float)
        return np.array([self._norm(m.viterbi_loglik(seq), seq) for m in self.models])

    def classify(self, seq: np.ndarray) -> int:
        return int(np.argmax(self.scores(seq)))

    def observe(self, seq: np.ndarray) -> tuple[int, bool, float]:
        """Assign seq to the best model above epsilon (retraining it) or to a new model.

        Returns (action index, whether it is new, best normalised log likelihood)."""
        seq = np.asarray(seq, dtype=float)
        best, best_score = -1, -np.inf
        if self.models:
            sc = self.scores(seq)
            best, best_score = int(np.argmax(sc)), float(sc.max())
        if best >= 0 and best_score > self.epsilon:
            self.sequences[best].append(seq)
            self.models[best] = fit_hmm(self.sequences[best], self.n_states, self.min_covar,
                                        self.n_iter, self.seed + best,
                                        self.models[best] if self.warm_start else None)
            return best, False, best_score
        k = len(self.models)
        self.sequences.append([seq])
        self.models.append(fit_hmm([seq], self.n_states, self.min_covar, self.n_iter, self.seed + k))
        return k, True, best_score

    def prototype(self, action: int) -> np.ndarray:
        """The action's motor program: the mean of its sequences (frame by frame)."""
        seqs = self.sequences[action]
        n = min(len(s) for s in seqs)
        return np.mean([s[:n] for s in seqs], axis=0)
