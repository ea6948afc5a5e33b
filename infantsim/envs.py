"""The PettingZoo loop every paradigm shares: an instructor and a learner (a dyad).

A paradigm's env writes only its world, as Minigrid's `MiniGridEnv` subclasses do:

    class MyEnv(DyadEnv):
        def __init__(self, ..., max_cycles=100, render_mode=None):
            super().__init__({"instructor": obs_space, "learner": obs_space},
                             {"instructor": act_space, "learner": act_space},
                             max_cycles, render_mode)
        def reset_world(self, options): ...      # self.np_random is already seeded
        def step_world(self, actions): ...       # -> (rewards, terminations) of the live agents
        def observe(self): ...                   # -> {agent: observation}
        def draw(self): ...                      # -> RGB image (uint8, H x W x 3)
        def describe(self): ...                  # -> one line of text

    parallel_env, raw_env, env = env_functions(MyEnv)

The base owns seeding, the check of each action against its space, the end guard,
truncation after `max_cycles` steps, and render dispatch (`human`, `rgb_array`, `ansi`).
An agent given no action (None, or left out) is the world's to handle: each world says
what "no action" means (stay put, hold still, keep the same frame).
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from .errors import InfantsimError

AGENTS = ("instructor", "learner")
RENDER_MODES = ["human", "rgb_array", "ansi"]


class DyadEnv(ParallelEnv):
    """Base of every paradigm's env (see the module docstring for what a world writes)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 4, "is_parallelizable": True}
    action_help: dict[str, str] = {}          # agent -> what its actions mean, for errors

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        # the PettingZoo name comes from the paradigm's package: paradigms/<name>/env.py
        package = cls.__module__.rpartition(".")[0].rpartition(".")[2]
        cls.metadata = {**DyadEnv.metadata, **cls.__dict__.get("metadata", {}),
                        "name": f"{package}_v0"}

    def __init__(self, observation_spaces: dict, action_spaces: dict, max_cycles: int,
                 render_mode: str | None = None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InfantsimError(f"render_mode must be one of {', '.join(self.metadata['render_modes'])}"
                                 f" or None, got {render_mode!r}")
        if int(max_cycles) < 1:
            raise InfantsimError(f"max_cycles must be at least 1, got {max_cycles}")
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.observation_spaces = dict(observation_spaces)
        self.action_spaces = dict(action_spaces)
        self.max_cycles, self.render_mode = int(max_cycles), render_mode
        self.np_random = np.random.default_rng()
        self.cycles = 0
        self._window = None

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    # ---- the world's part ----------------------------------------------------------
    def reset_world(self, options: dict) -> None:
        raise NotImplementedError

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        raise NotImplementedError

    def observe(self) -> dict:
        raise NotImplementedError

    def draw(self) -> np.ndarray:
        raise NotImplementedError

    def describe(self) -> str:
        raise NotImplementedError

    # ---- the loop --------------------------------------------------------------------
    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self.reset_world(dict(options or {}))
        self.agents, self.cycles = list(self.possible_agents), 0
        obs = self.observe()
        return {a: obs[a] for a in self.agents}, {a: {} for a in self.agents}

    def check_action(self, agent: str, action) -> None:
        """Refuse an action outside the agent's space, naming what is allowed."""
        if action is None:
            return
        space = self.action_spaces[agent]
        if isinstance(space, spaces.Discrete):
            if isinstance(action, (int, np.integer)) and 0 <= action < space.n:
                return
            hint = f"use 0..{space.n - 1}"
        elif (type(action) is tuple and space.shape == (len(action),)
              and all(type(v) is float and math.isfinite(v) for v in action)):
            return                              # the common case, checked without numpy
        else:
            try:
                a = np.asarray(action, dtype=float)
                if a.shape == space.shape and bool(np.all(np.isfinite(a))):
                    return
            except (TypeError, ValueError):
                pass
            hint = f"expected {space.shape[0]} finite numbers"
        more = self.action_help.get(agent)
        raise InfantsimError(f"invalid action {action!r} for {agent}; {hint}"
                             + (f" ({more})" if more else ""))

    def step(self, actions):
        live = self.agents
        rewards, done, trunc = self.advance(actions)
        obs = self.observe()
        return ({a: obs[a] for a in live}, {a: float(rewards.get(a, 0.0)) for a in live},
                done, dict.fromkeys(live, trunc), {a: {} for a in live})

    def advance(self, actions) -> tuple[dict, dict, bool]:
        """`step` without building the observations, for a protocol's own loops that read
        the world directly (their hot path): the same checks, world step and episode
        bookkeeping (`agents` is afterwards as after `step`). Returns the world's rewards,
        each live agent's termination, and whether the episode was truncated."""
        live = self.agents
        if not live:
            raise InfantsimError("a step after the episode has ended; call reset() first")
        actions = {a: actions.get(a) for a in live}
        for a, act in actions.items():
            if act is not None:
                self.check_action(a, act)
        self.cycles += 1
        rewards, terms = self.step_world(actions)
        trunc = self.cycles >= self.max_cycles
        done = {a: bool(terms.get(a, False)) for a in live}
        self.agents = [a for a in live if not (done[a] or trunc)]
        return rewards, done, trunc

    # ---- rendering -----------------------------------------------------------------
    def render(self):
        if self.render_mode == "ansi":
            return self.describe()
        if self.render_mode == "rgb_array":
            return self.draw()
        if self.render_mode == "human":
            self._show()
        return None

    def _show(self) -> None:
        """A window when matplotlib has an interactive backend; else the text, printed."""
        import matplotlib
        import matplotlib.pyplot as plt
        if matplotlib.get_backend().lower() in ("agg", "pdf", "ps", "svg", "cairo", "template"):
            print(self.describe())
            return
        if self._window is None:
            _, ax = plt.subplots()
            ax.axis("off")
            self._window = ax.imshow(self.draw())
        else:
            self._window.set_data(self.draw())
        plt.pause(1.0 / self.metadata["render_fps"])

    def close(self):
        if self._window is not None:
            import matplotlib.pyplot as plt
            plt.close(self._window.figure)
            self._window = None


def env_functions(cls):
    """The module functions PettingZoo expects of every env module:

        parallel_env, raw_env, env = env_functions(MyEnv)
    """
    def parallel_env(**kwargs):
        return cls(**kwargs)

    def raw_env(**kwargs):
        return parallel_to_aec(parallel_env(**kwargs))

    def env(**kwargs):
        return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))

    parallel_env.__doc__ = f"A {cls.__name__} (PettingZoo parallel API)."
    raw_env.__doc__ = f"A {cls.__name__} through parallel_to_aec (AEC API)."
    env.__doc__ = "raw_env wrapped in PettingZoo's OrderEnforcingWrapper."
    return parallel_env, raw_env, env
