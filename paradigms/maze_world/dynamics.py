"""Maze dynamics and the instructor's policy, shared by the env and the protocol.

Dynamics (paper section 4.1; the success probabilities are ours, the paper gives none):
an action has its intended effect with probability p_success[a], otherwise one of the
other four effects happens, uniformly. Defaults N 0.9, S 0.9, E 0.7, W 0.7, X 0.9 ("E and
W significantly less reliable", Fig. 3c). A move into a wall or off the grid leaves the
agent where it is. With `wrap=True` the grid is a torus without walls: the open field in
which the body babbles (see the protocol).
"""

from __future__ import annotations

import functools

import numpy as np

from infantsim.models import GridBody
from infantsim.stimuli.mazes import Layout, distances_from

ACTIONS = ("N", "S", "E", "W", "X")
N_ACTIONS = 5
STAY = 4
DEFAULT_P_SUCCESS = (0.9, 0.9, 0.7, 0.7, 0.9)


def true_kernel(p_success) -> np.ndarray:
    """The true action -> effect matrix (Fig. 3c, left): rows a, columns N S E W X."""
    p = np.asarray(p_success, dtype=float)
    k = np.repeat(((1.0 - p) / 4.0)[:, None], N_ACTIONS, axis=1)
    k[np.arange(N_ACTIONS), np.arange(N_ACTIONS)] = p
    return k


@functools.lru_cache(maxsize=4)
def _next_cells(w: int, h: int, free: bytes, wrap: bool) -> tuple[int, ...]:
    """The cell each effect leads to from each cell (cached: a batch builds one maze's
    dynamics for every subject and stage)."""
    nxt = []
    for s in range(w * h):
        x, y = s % w, s // w
        for dx, dy in GridBody.EFFECTS:
            nx, ny = x + dx, y + dy
            if wrap:
                nx, ny = nx % w, ny % h
            t = ny * w + nx
            ok = 0 <= nx < w and 0 <= ny < h and free[t] and free[s]
            nxt.append(t if ok else s)
    return tuple(nxt)


class MazeDynamics:
    """Transition sampler: `step(cell, action, rng)` -> next cell (one uniform draw)."""

    def __init__(self, layout: Layout, p_success=DEFAULT_P_SUCCESS, wrap: bool = False):
        self.layout = layout
        self.p_success = tuple(float(p) for p in p_success)
        self.wrap = wrap
        self._next = _next_cells(layout.width, layout.height,
                                 np.ascontiguousarray(layout.free, dtype=bool).tobytes(), wrap)
        # the four "other" effects of each action, in order
        self._others = [[e for e in range(N_ACTIONS) if e != a] for a in range(N_ACTIONS)]

    def effect(self, action: int, u: float) -> int:
        """The effect that happens for a uniform draw u in [0, 1)."""
        p = self.p_success[action]
        if u < p:
            return action
        return self._others[action][min(int((u - p) / (1.0 - p) * 4.0), 3)]

    def step(self, cell: int, action: int, rng: np.random.Generator) -> int:
        return self._next[cell * N_ACTIONS + self.effect(action, rng.random())]


class ShortestPathInstructor:
    """The instructor's noisy shortest-path policy (ours; the paper does not specify it).

    With probability 1 - epsilon it takes a move along a shortest path to its goal (ties
    broken uniformly at random); with probability epsilon a uniformly random action
    (a lapse). Default epsilon = 0.1. At the goal it stays (X).
    """

    def __init__(self, layout: Layout, epsilon: float = 0.1):
        self.layout, self.epsilon = layout, float(epsilon)
        w = layout.width
        self._best: list[list[list[int]]] = []
        for g in layout.goals:
            dist = distances_from(layout.free, g).ravel()
            best = []
            for s in range(layout.n_states):
                d, x, y = dist[s], s % w, s // w
                moves = []
                if d > 0:
                    for a, (dx, dy) in enumerate(GridBody.EFFECTS[:4]):
                        nx, ny = x + dx, y + dy
                        if 0 <= nx < w and 0 <= ny < layout.height and dist[ny * w + nx] == d - 1:
                            moves.append(a)
                best.append(moves or [STAY])
            self._best.append(best)

    def act(self, cell: int, goal: int, rng: np.random.Generator) -> int:
        u = rng.random()
        if u < self.epsilon:
            return int(u / self.epsilon * N_ACTIONS) % N_ACTIONS
        moves = self._best[goal][cell]
        return moves[0] if len(moves) == 1 else moves[int(rng.integers(len(moves)))]


def inverse_planner(layout: Layout, p_success=DEFAULT_P_SUCCESS, beta: float = 2.0,
                    gamma: float = 0.25, goal_prior=None):
    """The BST (2009) observer of this maze: it knows the true dynamics and plans for each
    goal (value iteration over the cells that can reach it)."""
    from infantsim.inverse_planning import InversePlanner
    dyn = MazeDynamics(layout, p_success)
    next_state = np.asarray(dyn._next).reshape(layout.n_states, N_ACTIONS)
    active = np.stack([distances_from(layout.free, g).ravel() >= 0
                       for g in layout.goals])
    return InversePlanner(next_state, true_kernel(p_success), layout.goal_states, active,
                          beta=beta, gamma=gamma, goal_prior=goal_prior)
