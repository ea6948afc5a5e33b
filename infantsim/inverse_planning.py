"""Bayesian inverse planning (Baker, Saxe & Tenenbaum 2009): a peer observer.

Not the paper's model. Where Shon et al.'s learner reads intent greedily from histograms
it learned by watching (Eq. 8), this observer knows the true dynamics, plans for every
candidate goal by value iteration, and assumes the actor is Boltzmann-rational:

    Q_g(s, a) = -cost + sum_s' P(s'|s,a) V_g(s'),  V_g(g) = 0,  V_g(s) = max_a Q_g(s, a)
    P(a | s, g) ∝ exp(beta * Q_g(s, a))                        (BST 2009, Eq. 1)

Goal inference, online (the posterior after each observed step):
- M1: one goal for the whole trajectory, P(g | s_1:t, a_1:t) ∝ P(g) prod_t P(a_t | s_t, g);
- M2: the goal may switch before each step with probability gamma, to a goal drawn from
  P(g) (a forward filter over goals; BST 2009, their M2).

BST's best fit for online inference is beta = 2, gamma = 0.25: our defaults. The step
cost (1 per step, undiscounted) is theirs too. When actions are not observed, the step
likelihood sums over them: P(s'|s, g) = sum_a P(s'|s,a) P(a|s,g).
"""

from __future__ import annotations

import numpy as np
from scipy.special import logsumexp

from .errors import InfantsimError


def value_iteration(next_state: np.ndarray, effect_probs: np.ndarray, goal: int,
                    active: np.ndarray, cost: float = 1.0, tol: float = 1e-6,
                    max_iter: int | None = None) -> np.ndarray:
    """Q_g(s, a) for one goal by undiscounted value iteration (BST 2009).

    next_state[s, e] is the state effect e leads to from s; effect_probs[a, e] is P(e|a).
    `active` marks the states from which the goal can be reached: elsewhere values would
    fall without bound, so they are held at 0 (a flat policy)."""
    n, _ = next_state.shape
    v = np.zeros(n)
    max_iter = max_iter or 20 * n + 100
    for _ in range(max_iter):
        q = -cost + v[next_state] @ effect_probs.T
        q[goal] = 0.0
        q[~active] = 0.0
        new = q.max(axis=1)
        if np.max(np.abs(new - v)) < tol:
            return q
        v = new
    return q


class InversePlanner:
    """An ideal observer of goal-directed action (BST 2009), over a discrete MDP.

    Planning happens once, at construction (its cost is part of what it costs to infer).
    """

    def __init__(self, next_state: np.ndarray, effect_probs: np.ndarray, goal_states,
                 active: np.ndarray | None = None, beta: float = 2.0, gamma: float = 0.25,
                 goal_prior=None, cost: float = 1.0):
        if not np.isfinite(beta) or beta < 0:
            raise InfantsimError(f"bip_beta must be a finite number >= 0, got {beta}")
        if not 0.0 <= gamma <= 1.0:
            raise InfantsimError(f"bip_gamma must be between 0 and 1, got {gamma}")
        self.next_state = np.asarray(next_state, dtype=np.intp)
        self.effect_probs = np.asarray(effect_probs, dtype=float)
        self.goal_states = [int(g) for g in goal_states]
        k = len(self.goal_states)
        n, _ = self.next_state.shape
        prior = np.full(k, 1.0 / k) if goal_prior is None else np.asarray(goal_prior, float)
        with np.errstate(divide="ignore"):
            self.log_prior = np.log(prior / prior.sum())
        self.prior = prior / prior.sum()
        self.beta, self.gamma = float(beta), float(gamma)
        if active is None:
            active = np.ones((k, n), dtype=bool)
        q = np.stack([value_iteration(self.next_state, self.effect_probs, g, active[i], cost)
                      for i, g in enumerate(self.goal_states)])          # (G, S, A)
        self.q = q
        self.log_policy = beta * q - logsumexp(beta * q, axis=2, keepdims=True)

    def step_loglik(self, states, actions=None) -> np.ndarray:
        """log P(a_t | s_t, g) per goal and step, shape (goals, steps); when actions are
        unseen, log P(s_t+1 | s_t, g) = log sum_a P(s_t+1|s_t,a) P(a|s_t,g). A step that
        no goal explains (impossible under the dynamics) carries no evidence (0)."""
        s = np.asarray(states[:-1], dtype=np.intp)
        if actions is not None:
            ll = self.log_policy[:, s, np.asarray(actions, dtype=np.intp)]
        else:
            s2 = np.asarray(states[1:], dtype=np.intp)
            hits = self.next_state[s] == s2[:, None]                       # (T, E)
            p_next = hits.astype(float) @ self.effect_probs.T               # (T, A)
            with np.errstate(divide="ignore"):
                ll = logsumexp(self.log_policy[:, s, :] + np.log(p_next)[None], axis=2)
        ll = ll.copy()
        ll[:, ~np.isfinite(ll).any(axis=0)] = 0.0
        return ll

    def posteriors(self, states, actions=None, model: str = "M1") -> np.ndarray:
        """The online goal posterior after each observed step, shape (steps, goals)."""
        if model not in ("M1", "M2"):
            raise InfantsimError(f"inverse-planning model must be M1 or M2, got {model!r}")
        ll = self.step_loglik(states, actions)
        if model == "M1":          # one goal: the running product of likelihoods
            logs = self.log_prior[:, None] + np.cumsum(ll, axis=1)
            return np.exp(logs - logsumexp(logs, axis=0, keepdims=True)).T
        out = np.empty((ll.shape[1], len(self.goal_states)))
        lik = np.exp(ll - ll.max(axis=0, keepdims=True))                     # per step
        b = self.prior.copy()
        for t in range(ll.shape[1]):   # forward filter: switch with prob gamma, then see
            b = ((1.0 - self.gamma) * b + self.gamma * self.prior) * lik[:, t]
            b /= b.sum()
            out[t] = b
        return out
