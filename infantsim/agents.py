"""Any agent as the learner (issue 28): the protocol a learner implements, how one is
named and loaded, and the learners that ship.

A paradigm that takes a learner (a `learner` setting: all six) lives the experience
schedule and sits the test session *through* this protocol: the toolkit's own Bayesian
learner (`BayesianLearner`, the default) goes through the same calls as any
other, so the interface cannot change what the default does. A learner sees what an
infant would, in the terms of the paradigm's env (`infantsim list learners` and
docs/learners.md give each paradigm's observations and actions), and everything scored
is what it did; the toolkit never reads its internals.

The calls, in the order a subject's life makes them (observations and actions are the
env's: in the maze an observation is a cell index, an action one of the env's
`Discrete(5)` moves):

    begin(paradigm, spaces, rng)     born: the env's spaces and its own numpy Generator
    babble(observation) -> action    body babbling: a command of its own ...
    felt(observations, actions)      ... and, after a bout, what its commands did
    watch(observations, actions, goal)   a watched action: an adult's trajectory (actions
                                     None when they are not seen) and the goal it was seen
                                     to reach (None: none)
    see_goal(goal)                   a watched goal choice
    begin_trial(goal)                the test: a new trial towards a goal (None: a goal it
                                     is not told, to infer from what it watched) ...
    act(observation) -> action       ... one step of it
    intent(observation, action, next_observation) -> P(goal) (optional)
                                     where a paradigm scores intent: its belief about the
                                     goal of the trajectory it is watching now, after this
                                     step (`begin_trial(None)` starts a watched one)

A learner is named by a built-in name (`LEARNERS`), by `package.module:Class`, by
`FILE.py:Class` (a file anywhere), or by an entry point of the group `infantsim.learners`. It is constructed with no arguments; it
has `name` and `version` (recorded in the run's manifest).
"""

from __future__ import annotations

import importlib
import math
import signal
import time
from importlib import metadata
from typing import Any, Protocol, runtime_checkable

import numpy as np

from .errors import InfantsimError

ENTRY_POINTS = "infantsim.learners"


def Discrete(n: int):
    """A gymnasium Discrete space (the envs' own kind), for a paradigm whose learner acts
    at the level of its repertoire (the object-lift robot's library of actions)."""
    from gymnasium import spaces
    return spaces.Discrete(n)


@runtime_checkable
class InfantLearner(Protocol):
    """What a learner implements (see the module docstring for when each call comes)."""

    name: str
    version: str

    def begin(self, paradigm: str, spaces: dict, rng: np.random.Generator) -> None: ...
    def babble(self, observation: Any) -> Any: ...
    def felt(self, observations: list, actions: list) -> None: ...
    def watch(self, observations: list, actions: list | None, goal: int | None) -> None: ...
    def see_goal(self, goal: int) -> None: ...
    def begin_trial(self, goal: int | None) -> None: ...
    def act(self, observation: Any) -> Any: ...


class NotApplicable(InfantsimError):
    """A learner that cannot be this paradigm's infant (raised in `begin`)."""


class RandomLearner:
    """A reference: every command drawn uniformly from the action space (where the
    paradigm's repertoire is learned by watching, `spaces["repertoire"] == "watched"`,
    from the actions it has seen); it learns nothing and has no belief about goals."""

    name, version = "random", "1"
    about = "a reference: every command uniformly at random; it learns nothing"

    def begin(self, paradigm, spaces, rng):
        self.space, self.rng = spaces["action"], rng
        self.n_states = int(spaces.get("n_states") or 1)
        self.seen = 0 if spaces.get("repertoire") == "watched" else None

    def n_actions(self) -> int:
        """The actions it may take: the space's, or those it has seen done."""
        return self.space.n if self.seen is None else max(self.seen, 1)

    def babble(self, observation):
        return int(self.rng.integers(self.space.n))

    def felt(self, observations, actions):
        pass

    def watch(self, observations, actions, goal):
        if self.seen is not None and actions:
            self.seen = max(self.seen, max(int(a) for a in actions) + 1)

    def see_goal(self, goal):
        pass

    def begin_trial(self, goal):
        pass

    def act(self, observation):
        return int(self.rng.integers(self.n_actions()))

    def predict(self, observation, action):
        """Where a paradigm scores predictions (body babbling): a state at random, chance."""
        return int(self.rng.integers(self.n_states))


class CloningLearner(RandomLearner):
    """Behavioural cloning of the instructor: counts of the actions it saw adults take in
    each observation towards each goal, P(a | s, g) (a pseudocount of 0.1 per action,
    ours), and at the test the most frequent one (ties at random). A trajectory watched
    with no goal seen counts under "no goal" (None), which is what it copies at a test
    that names no goal (`begin_trial(None)`: the failed-intent demonstrations). No
    forward model, so it cannot use what its own babbling did; no goal inference; where
    the adult's actions are not seen it learns nothing."""

    name, version = "cloning", "1"
    about = ("behavioural cloning: the adults' most frequent action per observation and goal; "
             "no forward model, no intent")
    ALPHA = 0.1          # ours, set before any result (the maze Learner's alpha_prior)

    def begin(self, paradigm, spaces, rng):
        super().begin(paradigm, spaces, rng)
        self.counts: dict[tuple, np.ndarray] = {}
        self.goal = None

    def watch(self, observations, actions, goal):
        super().watch(observations, actions, goal)
        if actions is None:
            return
        for s, a in zip(observations, actions):
            c = self.counts.setdefault((s, goal), np.zeros(self.space.n))
            c[int(a)] += 1.0

    def begin_trial(self, goal):
        self.goal = goal

    def act(self, observation):
        c = self.counts.get((observation, self.goal))
        if c is None:
            return int(self.rng.integers(self.n_actions()))
        p = c + self.ALPHA
        best = np.flatnonzero(p >= p.max() - 1e-12)
        return int(best[0]) if len(best) == 1 else int(self.rng.choice(best))


class BayesianLearner:
    """The toolkit's own learner (`infantsim.learner.Learner`, Eq. 1-8) behind the
    protocol. A paradigm builds its Learner (its state and action spaces are the
    paradigm's) and hands it over with `attach`; each call is the Learner's own, with the
    subject's generator, so a run through the protocol is the run without it."""

    name, version = "bayesian", "1"
    about = "the toolkit's Learner (Eq. 1-8), the default"

    def attach(self, learner, observed: bool = True) -> "BayesianLearner":
        self.learner, self.observed = learner, observed
        return self

    def begin(self, paradigm, spaces, rng):
        self.rng, self.goal, self.tracker = rng, None, None

    def babble(self, observation):
        return self.learner.babble(self.rng)

    def felt(self, observations, actions):
        self.learner.learn_forward(observations[:-1], actions, observations[1:])

    def watch(self, observations, actions, goal):
        if goal is not None:
            self.learner.watch(observations, actions, goal)

    def see_goal(self, goal):
        self.learner.observe_goal(goal)

    def begin_trial(self, goal):
        self.goal = goal
        if goal is None:
            self.tracker = self.learner.intent_tracker()
        else:
            self.learner.begin_episode()

    def act(self, observation):
        return self.learner.act(observation, self.goal, self.rng)

    def intent(self, observation, action, next_observation):
        return self.learner.intent(observation, action, next_observation)

    def intent_accumulated(self, observation, action, next_observation):
        """Our variant beside Eq. 8 (`IntentTracker`): only the built-in learner has it."""
        return self.tracker.update(observation, action, next_observation)


class QLearner(RandomLearner):
    """Tabular Q-learning from the paradigm's reward (Watkins 1989): Q(s, g, a), updated
    after each of its own steps at the test (`reward`), epsilon-greedy. Its constants are
    ours, set before any result: learning rate 0.5, discount 0.95, epsilon 0.1, Q = 0 at
    the start. It learns nothing from watching: only what its own acts earned counts."""

    name, version = "qlearning", "1"
    about = "tabular Q-learning from the paradigm's reward at the test; learns nothing by watching"
    RATE, DISCOUNT, EPSILON = 0.5, 0.95, 0.1      # ours, set before any result (docstring)

    def begin(self, paradigm, spaces, rng):
        super().begin(paradigm, spaces, rng)
        self.q: dict[tuple, np.ndarray] = {}
        self.goal = None

    def begin_trial(self, goal):
        self.goal = goal

    def _row(self, s) -> np.ndarray:
        return self.q.setdefault((s, self.goal), np.zeros(self.space.n))

    def act(self, observation):
        row = self._row(observation)[:self.n_actions()]
        if self.rng.random() < self.EPSILON:
            return int(self.rng.integers(self.n_actions()))
        best = np.flatnonzero(row >= row.max() - 1e-12)
        return int(best[0]) if len(best) == 1 else int(self.rng.choice(best))

    def reward(self, observation, action, reward, next_observation, done):
        row = self._row(observation)
        target = reward + (0.0 if done else self.DISCOUNT * self._row(next_observation).max())
        row[action] += self.RATE * (target - row[action])


class InversePlanningLearner(RandomLearner):
    """Bayesian inverse planning (Baker, Saxe & Tenenbaum 2009; `infantsim.inverse_planning`)
    as a learner, where the paradigm is a grid world it can see (spaces["grid"]: the
    maze). Unlike the maze's `observer=bip`, which is given the true dynamics, it learns
    what its commands do from its own babbling (counts of each command's effect, 0.1 per
    effect to start), where each goal lies from the watched trajectories' ends, and P(g)
    from watched goal choices (1 per goal to start). At the test it plans by value
    iteration and takes the best move; it reads intent as BST's M1 (one goal per
    trajectory, beta = 2, their best fit)."""

    name, version = "inverse_planning", "1"
    about = "Bayesian inverse planning (BST 2009) on what it learned; grid worlds (the maze)"
    ALPHA, BETA = 0.1, 2.0     # ours (the maze's alpha_forward) and BST 2009's best fit

    def begin(self, paradigm, spaces, rng):
        super().begin(paradigm, spaces, rng)
        grid = spaces.get("grid")
        if grid is None:
            raise NotApplicable(f"learner inverse_planning: {paradigm} is not a grid world it "
                                "can plan in (it applies to maze_world)")
        self.w, self.h = grid["width"], grid["height"]
        self.free, self.effects = np.asarray(grid["free"], bool).ravel(), list(grid["effects"])
        n_e = len(self.effects)
        self.counts = np.full((self.space.n, n_e), self.ALPHA)
        self.goal_cell: dict[int, int] = {}
        self.goal_seen = np.ones(spaces["n_goals"])
        self.planner, self.goal, self.log_post = None, None, None

    def felt(self, observations, actions):
        for s, a, t in zip(observations[:-1], actions, observations[1:]):
            d = (((t % self.w) - (s % self.w) + 1) % self.w - 1, ((t // self.w) - (s // self.w) + 1) % self.h - 1)
            if d in self.effects:
                self.counts[a, self.effects.index(d)] += 1.0

    def watch(self, observations, actions, goal):
        if goal is not None:
            self.goal_cell[goal] = int(observations[-1])

    def see_goal(self, goal):
        self.goal_seen[goal] += 1.0

    def _plan(self):
        from .inverse_planning import InversePlanner
        if self.planner is None:
            n = self.w * self.h
            nxt = np.empty((n, len(self.effects)), dtype=np.intp)
            for s in range(n):
                x, y = s % self.w, s // self.w
                for e, (dx, dy) in enumerate(self.effects):
                    t = (y + dy) * self.w + (x + dx)
                    ok = 0 <= x + dx < self.w and 0 <= y + dy < self.h and self.free[t] and self.free[s]
                    nxt[s, e] = t if ok else s
            self.known = sorted(self.goal_cell)
            self.nxt = nxt
            self.effect_probs = self.counts / self.counts.sum(axis=1, keepdims=True)
            if self.known:
                cells = [self.goal_cell[g] for g in self.known]
                self.planner = InversePlanner(nxt, self.effect_probs, cells,
                                              np.stack([self._reaching(nxt, c) for c in cells]),
                                              beta=self.BETA, goal_prior=self.goal_seen[self.known])
        return self.planner

    @staticmethod
    def _reaching(nxt: np.ndarray, goal: int) -> np.ndarray:
        """The cells from which `goal` can be reached (value iteration holds the rest)."""
        into: dict[int, set] = {}
        for s, row in enumerate(nxt):
            for t in row:
                into.setdefault(int(t), set()).add(s)
        seen, todo = {goal}, [goal]
        while todo:
            for s in into.get(todo.pop(), ()):
                if s not in seen:
                    seen.add(s)
                    todo.append(s)
        out = np.zeros(len(nxt), bool)
        out[list(seen)] = True
        return out

    def begin_trial(self, goal):
        self.goal = goal
        self.log_post = None

    def act(self, observation):
        plan = self._plan()
        if plan is None or self.goal not in self.known:
            return int(self.rng.integers(self.space.n))
        q = plan.q[self.known.index(self.goal), observation]
        best = np.flatnonzero(q >= q.max() - 1e-12)
        return int(best[0]) if len(best) == 1 else int(self.rng.choice(best))

    def intent(self, observation, action, next_observation):
        plan, k = self._plan(), len(self.goal_seen)
        if plan is None:
            return np.full(k, 1.0 / k)
        if self.log_post is None:
            self.log_post = np.log(self.goal_seen[self.known] / self.goal_seen[self.known].sum())
        if action is not None:
            self.log_post = self.log_post + plan.log_policy[:, observation, action]
        else:       # P(s'|s,g) = sum_a P(s'|s,a) P(a|s,g)
            move = self.effect_probs[:, self.nxt[observation] == next_observation].sum(axis=1)
            pa = np.exp(plan.log_policy[:, observation, :])
            self.log_post = self.log_post + np.log(pa @ move + 1e-300)
        post = np.exp(self.log_post - self.log_post.max())
        out = np.zeros(k)
        out[self.known] = post / post.sum()
        return out


LEARNERS = {c.name: c for c in (BayesianLearner, RandomLearner, CloningLearner, QLearner,
                                InversePlanningLearner)}
DEFAULT = "bayesian"


def _installed() -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINTS)}


def load(spec: str) -> type:
    """The learner class a name gives: built in, an entry point, or module:Class."""
    if spec in LEARNERS:
        return LEARNERS[spec]
    eps = _installed()
    if spec in eps:
        try:
            return eps[spec].load()
        except Exception as e:      # a plugin's own failure: said in one line
            raise InfantsimError(f"learner {spec!r}: its entry point failed to load "
                                 f"({type(e).__name__}: {e})") from None
    module, sep, attr = spec.rpartition(":")
    if module.endswith(".py"):
        return _checked_class(spec, _from_file(spec, module, attr))
    if not sep or not module or not attr:
        raise InfantsimError(f"unknown learner {spec!r}; give one of {', '.join(LEARNERS)}, "
                             f"an installed one (`infantsim list learners`) or package.module:Class")
    try:
        cls = getattr(importlib.import_module(module), attr)
    except ModuleNotFoundError as e:
        raise InfantsimError(f"learner {spec!r}: no module {e.name!r} (is its folder on "
                             "PYTHONPATH, or the package installed?)") from None
    except AttributeError:
        raise InfantsimError(f"learner {spec!r}: module {module!r} has no {attr!r}") from None
    except Exception as e:
        raise InfantsimError(f"learner {spec!r}: importing {module!r} failed "
                             f"({type(e).__name__}: {e})") from None
    return _checked_class(spec, cls)


def _from_file(spec: str, path: str, attr: str) -> type:
    """A class from a Python file (FILE.py:Class), imported under a name of its own."""
    import importlib.util
    import sys
    from pathlib import Path
    f = Path(path).resolve()
    if not f.is_file():
        raise InfantsimError(f"learner {spec!r}: no file {path}")
    name = "infantsim_learner_" + f.stem
    mod = sys.modules.get(name)
    if mod is None or getattr(mod, "__file__", None) != str(f):
        try:
            loader_spec = importlib.util.spec_from_file_location(name, f)
            mod = importlib.util.module_from_spec(loader_spec)
            sys.modules[name] = mod
            loader_spec.loader.exec_module(mod)
        except Exception as e:
            sys.modules.pop(name, None)
            raise InfantsimError(f"learner {spec!r}: importing {path} failed "
                                 f"({type(e).__name__}: {e})") from None
    if not hasattr(mod, attr):
        raise InfantsimError(f"learner {spec!r}: {path} has no {attr!r}")
    return getattr(mod, attr)


def _checked_class(spec: str, cls) -> type:
    missing = [m for m in ("begin", "babble", "felt", "watch", "see_goal", "begin_trial", "act")
               if not callable(getattr(cls, m, None))]
    if missing:
        raise InfantsimError(f"learner {spec!r} lacks {', '.join(missing)}; see "
                             "docs/learners.md for the protocol")
    return cls


def parse_learner(key: str, text: str) -> str:
    """A paradigm's `learner` setting: a learner's name, checked by loading it."""
    load(str(text))
    return str(text)


parse_learner.accepts = "bayesian, random, cloning, qlearning, inverse_planning, an installed learner, FILE.py:Class or package.module:Class"


def describe(spec: str) -> dict:
    """What the manifest records of a learner: its name, version and where it came from."""
    cls = load(spec)
    return {"spec": spec, "name": str(getattr(cls, "name", spec)),
            "version": str(getattr(cls, "version", "unknown")),
            "source": "built in" if spec in LEARNERS else f"{cls.__module__}:{cls.__qualname__}"}


def listing() -> list[str]:
    """`infantsim list learners`: the built-in learners, then the installed ones."""
    lines = [f"{n}: built in, {c.about}" for n, c in LEARNERS.items()]
    lines += [f"{n}: installed, {ep.value}" for n, ep in sorted(_installed().items())]
    return lines


def check_action(spec: str, action, space) -> int:
    """An action inside the env's action space, as an int; a one-line error otherwise."""
    ok = isinstance(action, (int, np.integer)) and not isinstance(action, (bool, np.bool_))
    a = int(action) if ok else None
    ok = ok and space.contains(a)
    if not ok:
        raise InfantsimError(f"learner {spec!r} returned {action!r}, outside the action space "
                             f"{space}")
    return a


def check_belief(spec: str, p, n_goals: int) -> np.ndarray:
    """A goal belief as n_goals probabilities summing to 1; a one-line error otherwise."""
    try:
        q = np.asarray(p, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        q = np.array([])
    if q.shape != (n_goals,) or not np.all(np.isfinite(q)) or (q < 0).any() \
            or not math.isclose(float(q.sum()), 1.0, abs_tol=1e-6):
        raise InfantsimError(f"learner {spec!r}: intent must return {n_goals} probabilities "
                             f"summing to 1, got {p!r}")
    return q


# ---- a learner that raises, hangs or answers outside its space: one line, by name
CALL_SECONDS = 10.0     # ours: a per-call limit far above any shipped learner's (< 10 ms)


class _Hung(BaseException):      # not an Exception: a learner's own `except` cannot eat it
    pass


# The alarm's handler is installed when a learner is guarded (and again if something has
# replaced it), not around every call: that took most of a guarded call's time. An alarm
# that comes outside a guarded call goes to the handler that was there before, and a
# timer another user had set is set again, less the time the call took.
_ARMED = [False]
_PREVIOUS: list = [None]


def _alarm(signum, frame):
    if _ARMED[0]:
        _ARMED[0] = False
        raise _Hung()
    if callable(_PREVIOUS[0]) and _PREVIOUS[0] is not _alarm:
        _PREVIOUS[0](signum, frame)


def _install_alarm() -> None:
    if signal.getsignal(signal.SIGALRM) is not _alarm:
        _PREVIOUS[0] = signal.signal(signal.SIGALRM, _alarm)


class Guarded:
    """A learner whose every call is watched: an exception it raises, or a call that runs
    past CALL_SECONDS, becomes one line naming the learner and the call (an
    `InfantsimError`). The time limit needs a timer the process can set (Unix, the main
    thread: the local backend's workers, not dask's threads) and Python code to interrupt
    (a long call inside C code ends when it returns)."""

    def __init__(self, learner, spec: str):
        import threading
        self._learner, self.spec = learner, spec
        self.name = str(getattr(learner, "name", spec))
        self._timed = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()

    def __getattr__(self, attr):
        got = getattr(self._learner, attr)
        if not callable(got):
            return got
        timed, spec = self._timed, self.spec

        def call(*args, **kwargs):
            if timed:
                _install_alarm()
                _ARMED[0] = True
                start = time.perf_counter()
                before = signal.setitimer(signal.ITIMER_REAL, CALL_SECONDS)
            try:
                try:
                    return got(*args, **kwargs)
                finally:                # disarmed before anything else can run
                    if timed:
                        _ARMED[0] = False
                        left = before[0] - (time.perf_counter() - start)
                        signal.setitimer(signal.ITIMER_REAL, max(left, 1e-6) if before[0] else 0.0,
                                         before[1])
            except _Hung:
                raise InfantsimError(f"learner {spec!r}: {attr}() ran past the "
                                     f"{CALL_SECONDS:g} s limit of one call") from None
            except InfantsimError:
                raise
            except Exception as e:
                raise InfantsimError(f"learner {spec!r}: {attr}() raised "
                                     f"{type(e).__name__}: {e}") from None
        if attr not in vars(self._learner):      # a method of its class, not one it may reassign
            self.__dict__[attr] = call          # found without __getattr__ from now on
        return call


def new(spec: str, paradigm: str, spaces: dict, seed: int) -> Guarded:
    """A learner built from its name, guarded, and born into a paradigm with its own
    generator, a child of the subject's seed (so its draws leave the world's alone)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(28,)))
    cls = load(spec)
    try:
        learner = cls()
    except Exception as e:
        raise InfantsimError(f"learner {spec!r}: constructing it raised {type(e).__name__}: {e}") from None
    g = Guarded(learner, spec)
    g.begin(paradigm, spaces, rng)
    return g
