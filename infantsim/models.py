"""Forward models P(s'|s,a), both built on the one SparseHistogram.

* `TabularForwardModel` keys the histogram by (s, a): the general case (body states,
  object states).
* `EgocentricForwardModel` keys it by the action alone and stores the *effect* on the body
  (a displacement), which a `body` maps to and from states. This is the paper's maze forward
  model: "restricted so that only moves to adjacent maze locations are possible", one
  action-outcome kernel shared by all locations (Fig. 3c).
"""

from __future__ import annotations

import numpy as np

from .histogram import SparseHistogram, encode, runs


class TabularForwardModel:
    """P(s'|s,a) with a histogram keyed by (s, a) over a support of n_states outcomes."""

    def __init__(self, n_states: int, n_actions: int, alpha: float = 0.01):
        self.n_states, self.n_actions = int(n_states), int(n_actions)
        self.hist = SparseHistogram(self.n_states, alpha)

    def update(self, s, a, s_next, stream: bool = False) -> None:
        """Learn transitions; `stream`: they are consecutive steps of one run (repeats of
        the same transition count once as evidence, `runs`)."""
        self.hist.update(encode((np.asarray(s), np.asarray(a)), (self.n_states, self.n_actions)),
                         s_next, effective=runs(s, a, s_next) if stream else None)

    def prob(self, s: int, a: int, s_next: int) -> float:
        return self.hist.prob(s * self.n_actions + a, s_next)

    def probs_to(self, s: int, s_next: int) -> list[float]:
        """P(s'|s,a) for every action a."""
        return [self.prob(s, a, s_next) for a in range(self.n_actions)]

    def predict(self, s: int, a: int) -> dict[int, float]:
        """The observed next states of (s, a) with their probabilities."""
        c = s * self.n_actions + a
        return {o: self.hist.prob(c, o) for o in self.hist.seen(c)}

    def samples(self, s: int, a: int) -> float:
        return self.hist.total(s * self.n_actions + a)

    def evidence(self) -> float:
        return self.hist.evidence()


class GridBody:
    """A body on a width x height grid; effects are the displacements N, S, E, W, X.

    States are cell indices (y-1)*width + (x-1) in the paper's coordinates (x to the
    right, y up, 1-based). A displacement off the grid leaves the body where it is.
    """

    EFFECTS = ((0, 1), (0, -1), (1, 0), (-1, 0), (0, 0))  # N S E W X
    n_effects = 5

    def __init__(self, width: int, height: int):
        self.width, self.height = int(width), int(height)

    def apply(self, s: int, e: int) -> int:
        w = self.width
        x, y = s % w + self.EFFECTS[e][0], s // w + self.EFFECTS[e][1]
        if 0 <= x < w and 0 <= y < self.height:
            return y * w + x
        return s

    def effect(self, s: int, s_next: int) -> int:
        """The displacement from s to s_next, or -1 if it is not a single step."""
        d = s_next - s
        if d == 0:
            return 4
        if d == self.width:
            return 0
        if d == -self.width:
            return 1
        if d == 1 and s_next % self.width:
            return 2
        if d == -1 and s % self.width:
            return 3
        return -1

    def effects(self, s, s_next) -> np.ndarray:
        """Vectorised `effect` for arrays of transitions."""
        s, s_next = np.asarray(s), np.asarray(s_next)
        d = s_next - s
        out = np.full(d.shape, -1)
        out[d == 0] = 4
        out[d == self.width] = 0
        out[d == -self.width] = 1
        out[(d == 1) & (s_next % self.width != 0)] = 2
        out[(d == -1) & (s % self.width != 0)] = 3
        return out


class EgocentricForwardModel:
    """P(s'|s,a) = K(effect(s, s') | a): one learned action-outcome kernel (Fig. 3c)."""

    def __init__(self, body, n_actions: int, alpha: float = 0.1):
        self.body, self.n_actions = body, int(n_actions)
        self.hist = SparseHistogram(body.n_effects, alpha)
        self._kernel: list[list[float]] | None = None
        self._predicted: dict[tuple[int, int], dict[int, float]] = {}   # reset on learning

    def update(self, s, a, s_next, stream: bool = False) -> None:
        """Learn the effects of transitions (as `TabularForwardModel.update`)."""
        e = self.body.effects(s, s_next)
        keep = e >= 0
        a = np.asarray(a)[keep]
        n = runs(np.asarray(s)[keep], a, np.asarray(s_next)[keep]) if stream else None
        self.hist.update(a, e[keep], effective=n)
        self._kernel, self._predicted = None, {}

    def kernel(self) -> np.ndarray:
        """The learned |A| x |effects| matrix, rows P(effect | a)."""
        return np.array(self._rows())

    def _rows(self) -> list[list[float]]:
        if self._kernel is None:
            self._kernel = [self.hist.probs(a).tolist() for a in range(self.n_actions)]
        return self._kernel

    def prob(self, s: int, a: int, s_next: int) -> float:
        e = self.body.effect(s, s_next)
        return 0.0 if e < 0 else self._rows()[a][e]

    def probs_to(self, s: int, s_next: int) -> list[float]:
        """P(s'|s,a) for every action a (the effect is found once)."""
        e = self.body.effect(s, s_next)
        return [0.0] * self.n_actions if e < 0 else [row[e] for row in self._rows()]

    def predict(self, s: int, a: int) -> dict[int, float]:
        """The next states of (s, a) with their probabilities (do not modify the dict)."""
        out = self._predicted.get((s, a))
        if out is None:
            out = {}
            apply = self.body.apply
            for e, p in enumerate(self._rows()[a]):
                s2 = apply(s, e)
                out[s2] = out.get(s2, 0.0) + p
            self._predicted[s, a] = out
        return out

    def samples(self, s: int, a: int) -> float:
        return self.hist.total(a)

    def evidence(self) -> float:
        return self.hist.evidence()


class WatchedAndOwnForwardModel:
    """The robot's forward model of section 4.3: P_h learned by watching the instructor and
    P_r from its own tries. For (s, a) it uses P_h while P_h has at least as many samples
    as P_r, and P_r after that. Probabilities are floored at exp(min_log_prob) (the
    paper clamps the log likelihood of reaching the goal at -4)."""

    def __init__(self, n_states: int, n_actions: int, alpha: float | None = None,
                 min_log_prob: float = -4.0):
        a = 1.0 / n_states if alpha is None else alpha
        self.human = TabularForwardModel(n_states, n_actions, a)
        self.robot = TabularForwardModel(n_states, n_actions, a)
        self.floor = float(np.exp(min_log_prob))

    def uses_human(self, s: int, a: int) -> bool:
        return self.human.samples(s, a) >= self.robot.samples(s, a)

    def prob(self, s: int, a: int, s_next: int) -> float:
        m = self.human if self.uses_human(s, a) else self.robot
        return max(m.prob(s, a, s_next), self.floor)

    def samples(self, s: int, a: int) -> float:
        return max(self.human.samples(s, a), self.robot.samples(s, a))

    def probs_to(self, s: int, s_next: int) -> list[float]:
        """P(s'|s,a) for every action a."""
        return [self.prob(s, a, s_next) for a in range(self.human.n_actions)]

    def evidence(self) -> float:
        return max(self.human.evidence(), self.robot.evidence())

    def predict(self, s: int, a: int) -> dict[int, float]:
        return (self.human if self.uses_human(s, a) else self.robot).predict(s, a)
