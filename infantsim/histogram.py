"""The one representation of every learned distribution: a sparse conditional histogram.

P(outcome | condition) is estimated from counts n(c, o) with a symmetric Dirichlet
pseudocount alpha over a declared support of K outcomes:

    P(o | c) = (n(c, o) + alpha) / (N(c) + alpha * K)

Only observed (condition, outcome) pairs are stored, so memory grows with what was seen,
not with |conditions| x K. Conditions are integer codes; `encode` turns tuples of
integer parts (state, action, goal...) into one code.

Evidence counts effective observations: samples of one stream (a watched trajectory, a
run of own movements) that repeat the previous sample unchanged are one observation,
however many frames they last (`runs`), so the criterion does not depend on how often a
paradigm samples its stream.

Whether a condition carries information (`informative`) is a Bayesian model comparison
of what it has seen, the hierarchical Dirichlet-multinomial test of whether a context
differs from the population (Kemp, Perfors & Tenenbaum 2007, Dev Sci 10:307): H1, the
condition has a distribution of its own, a Dirichlet draw around the null's with the
histogram's own total pseudocount K alpha; H0, it is the null's, the pooled distribution
over all conditions (the uniform, for a histogram of one condition, where H1 is the
histogram's own Dirichlet(alpha)). Both marginal likelihoods are read with the counts
scaled to effective observations (a power likelihood), for the reason above. A
condition never seen predicts the null's distribution under both.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from math import lgamma

import numpy as np

from .errors import InfantsimError


def encode(parts: Iterable, sizes: Iterable[int]):
    """Mixed-radix code of integer parts (scalars or numpy arrays), e.g. (s, a) -> s*|A|+a."""
    code = 0
    for p, n in zip(parts, sizes):
        code = code * n + p
    return code


def _expit(x: float) -> float:
    """1 / (1 + exp(-x)), without overflow (x may be +-inf)."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


def runs(*columns) -> int:
    """The number of effective observations in a stream: maximal runs of consecutive
    identical samples, a sample being the tuple of the columns at one time step."""
    cols = [np.asarray(c).ravel() for c in columns]
    if not cols or cols[0].size == 0:
        return 0
    change = np.zeros(cols[0].size - 1, dtype=bool)
    for c in cols:
        change |= c[1:] != c[:-1]
    return 1 + int(change.sum())


class SparseHistogram:
    """Counts keyed by integer condition and outcome, with a Dirichlet pseudocount.

    Parameters
    ----------
    n_outcomes : size K of the declared outcome support (outcomes are 0..K-1).
    alpha : Dirichlet pseudocount per outcome (>= 0). With alpha = 0 an unseen
        condition is treated as uniform, so no probability is ever NaN.
    """

    __slots__ = ("n_outcomes", "alpha", "_rows", "_totals", "_frozen", "_effective", "version",
                 "_pooled", "_pooled_total", "_cache", "_cached_at", "_eff")

    def __init__(self, n_outcomes: int, alpha: float = 1.0):
        if int(n_outcomes) < 1:
            raise InfantsimError(f"a histogram needs at least one outcome, got {n_outcomes}")
        if not (alpha >= 0 and math.isfinite(alpha)):
            raise InfantsimError(f"pseudocount alpha must be a finite number >= 0, got {alpha}")
        self.n_outcomes = int(n_outcomes)
        self.alpha = float(alpha)
        self._rows: dict[int, dict[int, float]] = {}
        self._totals: dict[int, float] = {}
        self._frozen = None          # sorted arrays for vectorised reads; reset on learning
        self._effective = 0.0        # effective observations, for `evidence`
        self.version = 0             # counts learning events, for readers' caches
        self._pooled: dict[int, float] = {}   # counts per outcome over all conditions
        self._pooled_total = 0.0     # effective observations over all conditions
        self._eff: dict[int, dict[int, float]] = {}   # effective observations per pair
        self._cache: dict = {}       # model-comparison reads, valid at `_cached_at`
        self._cached_at = -1

    # ---- learning -------------------------------------------------------------------
    def add(self, condition: int, outcome: int, weight: float = 1.0,
            effective: float | None = None) -> None:
        """Add one (weighted) observation; the scalar fast path. `effective`: how many
        effective observations it is (default: its weight)."""
        self._frozen = None
        self.version += 1
        e = weight if effective is None else effective
        self._effective += e
        er = self._eff.setdefault(condition, {})
        er[outcome] = er.get(outcome, 0.0) + e
        self._pooled[outcome] = self._pooled.get(outcome, 0.0) + e
        self._pooled_total += e
        row = self._rows.get(condition)
        if row is None:
            row = self._rows[condition] = {}
            self._totals[condition] = 0.0
        row[outcome] = row.get(outcome, 0.0) + weight
        self._totals[condition] += weight

    def update(self, conditions, outcomes, weights=None, effective: float | None = None) -> None:
        """Vectorised batch update: aggregate duplicate pairs with numpy, then store.
        `effective`: how many effective observations the batch holds (default: the sum of
        its weights; a stream's `runs`)."""
        c = np.asarray(conditions, dtype=np.int64).ravel()
        o = np.asarray(outcomes, dtype=np.int64).ravel()
        if c.shape != o.shape:
            raise InfantsimError("conditions and outcomes must have the same length")
        if c.size == 0:
            return
        if o.min() < 0 or o.max() >= self.n_outcomes:
            raise InfantsimError(f"outcome outside the declared support 0..{self.n_outcomes - 1}")
        if c.size == 1 and weights is None:     # one step of a learner's own: `add` does
            self.add(int(c[0]), int(o[0]), 1.0,  # the same sums, without numpy's overhead
                     None if effective is None else float(effective))
            return
        w = np.ones(c.size) if weights is None else np.asarray(weights, dtype=float).ravel()
        self._frozen = None
        self.version += 1
        self._effective += float(w.sum()) if effective is None else float(effective)
        keys, inverse = np.unique(c * self.n_outcomes + o, return_inverse=True)
        sums = np.bincount(inverse, weights=w)
        conds, outs = np.divmod(keys, self.n_outcomes)
        rows, totals, pooled, eff = self._rows, self._totals, self._pooled, self._eff
        total = float(w.sum())
        # a batch's effective observations are shared among its conditions by their counts
        share = 1.0 if effective is None or total <= 0.0 else float(effective) / total
        for ci, oi, wi in zip(conds.tolist(), outs.tolist(), sums.tolist()):
            row = rows.get(ci)
            if row is None:
                row = rows[ci] = {}
                totals[ci] = 0.0
            row[oi] = row.get(oi, 0.0) + wi
            totals[ci] += wi
            er = eff.get(ci)
            if er is None:
                er = eff[ci] = {}
            er[oi] = er.get(oi, 0.0) + wi * share
            pooled[oi] = pooled.get(oi, 0.0) + wi * share
        self._pooled_total += total * share

    # ---- reading --------------------------------------------------------------------
    def count(self, condition: int, outcome: int) -> float:
        row = self._rows.get(condition)
        return 0.0 if row is None else row.get(outcome, 0.0)

    def total(self, condition: int) -> float:
        """N(c): the number (weight) of observations of condition c."""
        return self._totals.get(condition, 0.0)

    def prob(self, condition: int, outcome: int) -> float:
        """P(outcome | condition) with the pseudocount."""
        row = self._rows.get(condition)
        if row is None:
            return 1.0 / self.n_outcomes
        denom = self._totals[condition] + self.alpha * self.n_outcomes
        if denom <= 0.0:
            return 1.0 / self.n_outcomes
        return (row.get(outcome, 0.0) + self.alpha) / denom

    def prob_row(self, condition: int) -> list[float]:
        """`prob(condition, o)` for every outcome o, as a list (for small supports)."""
        row = self._rows.get(condition)
        k = self.n_outcomes
        if row is None:
            return [1.0 / k] * k
        denom = self._totals[condition] + self.alpha * k
        if denom <= 0.0:
            return [1.0 / k] * k
        alpha, get = self.alpha, row.get
        return [(get(o, 0.0) + alpha) / denom for o in range(k)]

    def probs(self, condition: int) -> np.ndarray:
        """The dense distribution over the whole support (use for small supports)."""
        row = self._rows.get(condition)
        p = np.full(self.n_outcomes, self.alpha)
        if row:
            p[list(row)] += list(row.values())
        z = p.sum()
        return p / z if z > 0 else np.full(self.n_outcomes, 1.0 / self.n_outcomes)

    DENSE_LIMIT = 1 << 22     # up to 4M cells (32 MB), reads go through a dense table
    # (the last row, beyond every condition seen, is the uniform of an unseen condition)

    def probs_at(self, conditions, outcomes) -> np.ndarray:
        """P(outcome | condition) for arrays of pairs at once: the same numbers as `prob`.

        The first read after learning freezes the counts: into a dense table of
        probabilities when the conditions seen span few enough cells, otherwise into
        sorted keys read with np.searchsorted. The dict of counts stays the one record."""
        c = np.asarray(conditions, dtype=np.int64)
        o = np.asarray(outcomes, dtype=np.int64)
        k = self.n_outcomes
        if self._frozen is None:
            self._frozen = self._freeze()
        kind, *arrays = self._frozen
        shape = np.broadcast(c, o).shape
        if kind == "empty":
            return np.full(shape, 1.0 / k)
        if kind == "dense":        # the table's last row is the uniform of unseen rows
            (table,) = arrays
            last = table.shape[0] - 1
            return table[np.where((c >= 0) & (c < last), c, last), o]
        keys, vals, conds, tots = arrays
        want = c * k + o
        i = np.minimum(np.searchsorted(keys, want), keys.size - 1)
        count = np.where(keys[i] == want, vals[i], 0.0)
        j = np.minimum(np.searchsorted(conds, c), conds.size - 1)
        seen = conds[j] == c
        denom = np.where(seen, tots[j], 0.0) + self.alpha * k
        with np.errstate(divide="ignore", invalid="ignore"):
            p = (count + self.alpha) / denom
        return np.where(seen & (denom > 0.0), p, 1.0 / k)

    def _freeze(self):
        k = self.n_outcomes
        if not self._rows:
            return ("empty",)
        pairs = [(c * k + o, v) for c, row in self._rows.items() for o, v in row.items()]
        keys = np.fromiter((x for x, _ in pairs), np.int64, len(pairs))
        vals = np.fromiter((v for _, v in pairs), float, len(pairs))
        conds = np.fromiter(self._totals, np.int64, len(self._totals))
        tots = np.fromiter(self._totals.values(), float, len(self._totals))
        span = int(conds.max()) + 1
        if conds.min() >= 0 and span * k <= self.DENSE_LIMIT:
            counts = np.zeros((span + 1) * k)
            counts[keys] = vals
            total = np.zeros(span + 1)
            total[conds] = tots
            denom = total + self.alpha * k
            with np.errstate(divide="ignore", invalid="ignore"):
                table = (counts.reshape(span + 1, k) + self.alpha) / denom[:, None]
            seen = np.zeros(span + 1, dtype=bool)
            seen[conds] = True
            table[~(seen & (denom > 0.0))] = 1.0 / k
            return ("dense", table)
        order, corder = np.argsort(keys), np.argsort(conds)
        return ("sorted", keys[order], vals[order], conds[corder], tots[corder])

    def seen(self, condition: int) -> dict[int, float]:
        """The observed outcomes of a condition and their counts (a read-only view)."""
        return self._rows.get(condition, {})

    def entropy(self, condition: int) -> float:
        """Shannon entropy (nats) of P(. | c), computed sparsely: unseen outcomes share alpha."""
        row = self._rows.get(condition)
        k = self.n_outcomes
        if row is None:
            return math.log(k)
        denom = self._totals[condition] + self.alpha * k
        if denom <= 0.0:
            return math.log(k)
        h = 0.0
        for n in row.values():
            p = (n + self.alpha) / denom
            if p > 0.0:
                h -= p * math.log(p)
        unseen = k - len(row)
        if unseen and self.alpha > 0.0:
            p = self.alpha / denom
            if p > 0.0:
                h -= unseen * p * math.log(p)
        return min(max(h, 0.0), math.log(k))

    def evidence(self) -> float:
        """Effective observations per free parameter over the conditions seen,
        N_eff / (C (K - 1)): how far what was learned has moved from the pseudocount prior.
        0 before any data."""
        if not self._rows:
            return 0.0
        return self._effective / (len(self._rows) * max(self.n_outcomes - 1, 1))

    # ---- is a condition informative? Bayesian model comparison -----------------------
    def _cached(self) -> dict:
        if self._cached_at != self.version:
            self._cache, self._cached_at = {}, self.version
        return self._cache

    def null_probs(self, null: str = "pooled") -> list[float]:
        """The null model's P(o), which ignores the condition: "pooled", the posterior mean
        of one Dirichlet(alpha) over the effective observations of all conditions,
        (N_o + alpha) / (N + alpha K); or "uniform", 1/K. Cached until the next learning
        event."""
        cache = self._cached()
        q = cache.get(("null", null))
        if q is None:
            k = self.n_outcomes
            if null == "uniform" or self._pooled_total <= 0.0:
                q = [1.0 / k] * k
            elif null == "pooled":
                denom = self._pooled_total + self.alpha * k
                q = [(self._pooled.get(o, 0.0) + self.alpha) / denom for o in range(k)]
            else:
                raise InfantsimError(f"null must be 'pooled' or 'uniform', got {null!r}")
            cache["null", null] = q
        return q

    def _null_terms(self, null: str) -> dict[int, tuple[float, float, float]]:
        """Per outcome o, (K alpha q_o, lgamma(K alpha q_o), log q_o) of the null: filled
        as `informative` first reads o, and kept until the next learning event, for all
        the conditions it compares."""
        cache = self._cached()
        terms = cache.get(("null terms", null))
        if terms is None:
            terms = cache["null terms", null] = {}
        return terms

    def informative(self, condition: int, log_odds: float = 0.0, null: str = "pooled") -> float:
        """P(H1 | what condition c has seen): the posterior probability that c has a
        distribution of its own, theta_c ~ Dirichlet(K alpha q) (H1), rather than the
        null's q (H0, `null_probs`), at prior log odds `log_odds` for H1:

            log P(n_c | H1) = lgamma(K alpha) - lgamma(K alpha + N_c)
                              + sum_o [lgamma(K alpha q_o + n_co) - lgamma(K alpha q_o)]
            log P(n_c | H0) = sum_o n_co log q_o

        with n the condition's effective observations of each outcome (a batch's
        effective observations are shared among its pairs by their counts). A condition never seen has its prior probability (both models predict q
        for it); with alpha = 0 H1 is improper and the condition's own distribution is
        taken (1.0)."""
        w = self._cached().get((condition, log_odds, null))
        return w if w is not None else self._informative_many((condition,), log_odds, null)[0]

    def _informative_many(self, conditions, log_odds: float, null: str) -> list[float]:
        """`informative` of each condition, computed in one pass with the null's terms
        read once (the same arithmetic, in the same order: the same bits), each kept
        until the next learning event."""
        cache, out = self._cached(), []
        rows, totals, eff = self._rows, self._totals, self._eff
        ka, terms = self.alpha * self.n_outcomes, None
        for condition in conditions:
            key = (condition, log_odds, null)
            w = cache.get(key)
            if w is None:
                if not rows.get(condition) or totals[condition] <= 0.0:
                    w = _expit(log_odds)
                elif self.alpha <= 0.0:
                    w = 1.0
                else:
                    if terms is None:
                        q, terms = self.null_probs(null), self._null_terms(null)
                    er = eff[condition]
                    l1 = lgamma(ka) - lgamma(ka + sum(er.values()))
                    l0 = 0.0
                    for o, x in er.items():
                        t = terms.get(o)
                        if t is None:           # alpha > 0 here, so q_o > 0
                            a = ka * q[o]
                            t = terms[o] = (a, lgamma(a), math.log(q[o]))
                        l1 += lgamma(t[0] + x) - t[1]
                        l0 += x * t[2]
                    w = _expit(log_odds + l1 - l0)
                cache[key] = w
            out.append(w)
        return out

    def centred(self, condition: int, outcome: int, null: str = "pooled") -> float:
        """P(o | c) under H1 of `informative`: (n_co + K alpha q_o) / (N_c + K alpha), the
        condition's counts shrunk towards the null's q (with the uniform null, `prob`)."""
        q = self.null_probs(null)[outcome]
        ka, n = self.alpha * self.n_outcomes, self._totals.get(condition, 0.0)
        return q if n + ka <= 0.0 else (self.count(condition, outcome) + ka * q) / (n + ka)

    def centred_row(self, condition: int, null: str = "pooled") -> list[float]:
        """`centred` for every outcome, as a list (for small supports)."""
        q = self.null_probs(null)
        ka, n = self.alpha * self.n_outcomes, self._totals.get(condition, 0.0)
        if n + ka <= 0.0:
            return list(q)
        row = self._rows.get(condition, {})
        return [(row.get(o, 0.0) + ka * x) / (n + ka) for o, x in enumerate(q)]

    def centred_at(self, conditions, outcomes, null: str = "pooled") -> np.ndarray:
        """`centred` for arrays of pairs at once."""
        c = np.asarray(conditions, dtype=np.int64)
        o = np.asarray(outcomes, dtype=np.int64)
        c, o = np.broadcast_arrays(c, o)
        keys, inverse = np.unique(c, return_inverse=True)
        n = np.array([self._totals.get(k, 0.0) for k in keys.tolist()])[inverse].reshape(c.shape)
        q = np.asarray(self.null_probs(null))[o]
        ka = self.alpha * self.n_outcomes
        count = (self.probs_at(c, o) * (n + ka) - self.alpha) if ka > 0 else None
        if count is None:       # alpha = 0: the counts themselves
            count = np.array([self.count(a, b) for a, b in zip(c.ravel().tolist(), o.ravel().tolist())]
                             ).reshape(c.shape)
        with np.errstate(divide="ignore", invalid="ignore"):
            p = (np.where(n > 0.0, count, 0.0) + ka * q) / (n + ka)
        return np.where(n + ka > 0.0, p, q)

    def pooled_count(self, outcome: int) -> float:
        """The effective observations of an outcome over all conditions."""
        return self._pooled.get(outcome, 0.0)

    def informative_at(self, conditions, log_odds: float = 0.0, null: str = "pooled") -> np.ndarray:
        """`informative` for an array of conditions (each distinct one computed once)."""
        c = np.asarray(conditions, dtype=np.int64)
        keys, inverse = np.unique(c, return_inverse=True)
        w = np.array(self._informative_many(keys.tolist(), log_odds, null))
        return w[inverse].reshape(c.shape)

    def use(self, log_odds: float = 0.0, null: str = "pooled") -> float:
        """How far the histogram as a whole is in use: the mean of `informative` over the
        conditions it has seen; 0 before any data (a term that has seen nothing predicts
        what its null does, so there is nothing of it to use)."""
        cache = self._cached()
        key = ("use", log_odds, null)
        u = cache.get(key)
        if u is None:
            seen = list(self._rows)
            u = sum(self._informative_many(seen, log_odds, null)) / len(seen) if seen else 0.0
            cache[key] = u
        return u

    def conditions(self) -> list[int]:
        return list(self._rows)

    @property
    def n_entries(self) -> int:
        """Stored (condition, outcome) pairs: the memory footprint in entries."""
        return sum(len(r) for r in self._rows.values())

    def __len__(self) -> int:
        return len(self._rows)

    def __repr__(self) -> str:
        return (f"SparseHistogram(n_outcomes={self.n_outcomes}, alpha={self.alpha}, "
                f"conditions={len(self._rows)}, entries={self.n_entries})")
