"""# Facial imitation

Meltzoff & Moore (1977, 1983): an adult models facial gestures to a neonate, who watches
and then responds.

| Import             | `from paradigms.facial_imitation import env, parallel_env` |
|--------------------|-------------------------------------------------------------|
| Registered as      | `infantsim/facial_imitation-v0` (parallel)                    |
| Agents             | `instructor` (the adult model), `learner` (the neonate)       |
| Action space       | instructor `Discrete(5)`: show neutral, tongue protrusion, mouth opening, lip protrusion, finger movement; learner `Discrete(5)`: relax, or move the tongue, mouth, lips or fingers |
| Observation space  | learner: `Dict(image=Box(0, 255, (160, 160, 3), uint8), proprioception=Discrete(5))`: the adult's face as rendered (a new frame when she acts, the same while she holds still: instructor action `None`), and its own face's configuration; instructor: `MultiDiscrete([5])`, the neonate's face |
| Render modes       | `rgb_array`, `ansi`                                            |

The neonate's face (ours): a motor command for an organ produces that organ's gesture with
probability `motor_precision` (default 0.6), otherwise one of the other three gestures
(immature motor control); relaxing returns the face to neutral. Its proprioception
reports the gesture its face made, in the same terms as perception (`supramodal`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from infantsim.envs import env_functions
from infantsim.errors import InfantsimError
from infantsim.perception import GESTURES
from stimuli.faces import FACE_SIZE, render_face, sample_face

AGENTS = ("instructor", "learner")
N = len(GESTURES)


class FacialImitationEnv(ParallelEnv):
    metadata = {"name": "facial_imitation_v0", "render_modes": ["rgb_array", "ansi"],
                "render_fps": 4, "is_parallelizable": True}

    def __init__(self, motor_precision: float = 0.6, max_cycles: int = 200, render_mode: str | None = None):
        if not 0.0 <= motor_precision <= 1.0:
            raise InfantsimError(f"motor_precision must be in [0, 1], got {motor_precision}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InfantsimError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.motor_precision, self.max_cycles, self.render_mode = motor_precision, max_cycles, render_mode
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._obs = {"learner": spaces.Dict({"image": spaces.Box(0, 255, (FACE_SIZE, FACE_SIZE, 3), np.uint8),
                                             "proprioception": spaces.Discrete(N)}),
                     "instructor": spaces.MultiDiscrete([N])}
        self._act = spaces.Discrete(N)
        self.np_random = np.random.default_rng()
        self.shown, self.own, self.cycles, self.frame = 0, 0, 0, None

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._obs[agent]

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._act

    def _image(self) -> np.ndarray:
        rng = self.np_random
        f = dataclasses.replace(self.face, gesture=GESTURES[self.shown],
                                pan=float(np.clip(rng.normal(0, 8), -60, 60)),
                                tilt=float(np.clip(rng.normal(0, 4), -30, 30)),
                                finger_phase=int(rng.integers(5)))
        return render_face(f, rng)

    def _observe(self, new_frame: bool = True) -> dict:
        # the adult's face is drawn anew when she acts; while she holds still (no
        # instructor action this step) the neonate sees the same frame
        if new_frame or self.frame is None:
            self.frame = self._image()
        return {"learner": {"image": self.frame.copy(), "proprioception": self.own},
                "instructor": np.array([self.own], dtype=np.int64)}

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        o = options or {}
        self.face = o.get("face") or sample_face(self.np_random, pan=0.0, tilt=0.0, gesture="neutral")
        self.shown, self.own, self.cycles, self.frame = 0, 0, 0, None
        self.agents = list(AGENTS)
        obs = self._observe()
        return {a: obs[a] for a in self.agents}, {a: {} for a in self.agents}

    def move(self, command: int) -> int:
        """The neonate's face: the gesture a motor command produces."""
        if command == 0:
            return 0
        if self.np_random.random() < self.motor_precision:
            return command
        others = [g for g in range(1, N) if g != command]
        return others[int(self.np_random.integers(len(others)))]

    def step(self, actions):
        if not self.agents:
            raise InfantsimError("step() after the episode has ended; call reset() first")
        for agent, a in actions.items():
            if a is not None and not (isinstance(a, (int, np.integer)) and 0 <= a < N):
                raise InfantsimError(f"invalid action {a!r} for {agent}; use 0..{N - 1}")
        if actions.get("instructor") is not None:
            self.shown = int(actions["instructor"])
        self.own = self.move(int(actions.get("learner") or 0))
        self.cycles += 1
        done = self.cycles >= self.max_cycles
        live = list(self.agents)
        obs = self._observe(actions.get("instructor") is not None)
        self.agents = [] if done else live
        return ({a: obs[a] for a in live}, {a: 0.0 for a in live}, {a: False for a in live},
                {a: done for a in live}, {a: {} for a in live})

    def render(self):
        if self.render_mode == "rgb_array":
            return self._image()[..., ::-1].copy()
        if self.render_mode == "ansi":
            return f"adult shows {GESTURES[self.shown]}, neonate shows {GESTURES[self.own]}"
        return None

    def close(self):
        pass


parallel_env, raw_env, env = env_functions(FacialImitationEnv)
