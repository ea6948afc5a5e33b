"""# Gaze following

Brooks & Meltzoff (2002, 2005): an instructor turns her head (eyes open or closed) to one
of two or more objects on a table; the infant's first look is scored.

| Import             | `from paradigms.gaze_following import env, parallel_env` |
|--------------------|-----------------------------------------------------------|
| Registered as      | `infantsim/gaze_following-v0` (parallel)                    |
| Agents             | `instructor`, `learner`                                     |
| Action space       | instructor `Discrete(n_objects + 1)`: look at object k, or at the infant (n); learner `Discrete(n_objects)`: look at object k |
| Observation space  | learner: `Box(0, 255, (220, 320, 3), uint8)`, the rendered scene; instructor: `Discrete`-coded last look of the learner (`MultiDiscrete([n + 1])`) |
| Render modes       | `rgb_array`, `ansi`                                          |

One episode is one trial: the instructor turns (step 1), then the learner looks (step 2);
the learner's reward is 1 if it looks at the instructor's object. Reset options:
`eyes_open` (bool), `occluder` (none, blindfold or headband), `objects` (list of `SceneObject`), `face` (a `FaceParams` for the
instructor's appearance); otherwise they are drawn from the env's generator.
"""

from __future__ import annotations

import dataclasses
import functools

import cv2
import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from infantsim.envs import env_functions
from infantsim.errors import InfantsimError
from stimuli.faces import (SCENE_FACE_XY, SCENE_H, SCENE_W, gaze_angles, render_scene,
                           sample_face, sample_objects)

AGENTS = ("instructor", "learner")
FACE_XY = SCENE_FACE_XY


class GazeFollowingEnv(ParallelEnv):
    metadata = {"name": "gaze_following_v0", "render_modes": ["rgb_array", "ansi"],
                "render_fps": 2, "is_parallelizable": True}

    def __init__(self, n_objects: int = 2, render_mode: str | None = None, max_cycles: int = 2):
        if not 2 <= n_objects <= 5:
            raise InfantsimError(f"n_objects must be 2 to 5, got {n_objects}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InfantsimError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.n_objects, self.render_mode, self.max_cycles = n_objects, render_mode, max_cycles
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self._spaces = {"learner": spaces.Box(0, 255, (SCENE_H, SCENE_W, 3), dtype=np.uint8),
                        "instructor": spaces.MultiDiscrete([n_objects + 1])}
        self._acts = {"instructor": spaces.Discrete(n_objects + 1), "learner": spaces.Discrete(n_objects)}
        self.np_random = np.random.default_rng()
        self.image = np.zeros((SCENE_H, SCENE_W, 3), np.uint8)
        self.target, self.look, self.cycles = n_objects, n_objects, 0
        self.eyes_open, self.occluder = True, "none"

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent):
        return self._spaces[agent]

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent):
        return self._acts[agent]

    def _draw(self) -> None:
        if self.target < self.n_objects:
            pan, tilt = gaze_angles(FACE_XY, self.objects[self.target])
        else:
            pan, tilt = 0.0, 0.0
        self.face = dataclasses.replace(self.base_face, pan=pan, tilt=tilt, eyes_open=self.eyes_open,
                                        occluder=self.occluder)
        self.image = render_scene(self.face, self.objects, self.np_random)

    def _obs(self) -> dict:
        return {"learner": self.image.copy(), "instructor": np.array([self.look], dtype=np.int64)}

    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        o = options or {}
        rng = self.np_random
        self.eyes_open = bool(o.get("eyes_open", True))
        self.occluder = str(o.get("occluder", "none"))
        self.objects = list(o.get("objects") or sample_objects(rng, self.n_objects))
        face = o.get("face") or sample_face(rng, pan=0.0, tilt=0.0, gesture="neutral", radius=34)
        self.base_face = dataclasses.replace(face, cx=FACE_XY[0], cy=FACE_XY[1])
        self.target, self.look, self.cycles = self.n_objects, self.n_objects, 0
        self.agents = list(AGENTS)
        self._draw()
        obs = self._obs()
        return {a: obs[a] for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        if not self.agents:
            raise InfantsimError("step() after the episode has ended; call reset() first")
        for agent, a in actions.items():
            if a is None:
                continue
            if not (isinstance(a, (int, np.integer)) and 0 <= a < self._acts[agent].n):
                raise InfantsimError(f"invalid action {a!r} for {agent}; use 0..{self._acts[agent].n - 1}")
        if actions.get("instructor") is not None:
            self.target = int(actions["instructor"])
            self._draw()
        reward = 0.0
        if actions.get("learner") is not None:
            self.look = int(actions["learner"])
            reward = float(self.look == self.target)
        self.cycles += 1
        done = self.cycles >= self.max_cycles
        live = list(self.agents)
        obs = self._obs()
        self.agents = [] if done else live
        return ({a: obs[a] for a in live}, {a: reward if a == "learner" else 0.0 for a in live},
                {a: False for a in live}, {a: done for a in live}, {a: {} for a in live})

    def render(self):
        if self.render_mode == "rgb_array":
            img = self.image.copy()
            if self.look < self.n_objects:
                o = self.objects[self.look]
                cv2.circle(img, (o.x, o.y), o.size + 5, (0, 200, 0), 2)
            return img[..., ::-1].copy()       # RGB
        if self.render_mode == "ansi":
            return (f"instructor looks at {self.target} (eyes {'open' if self.eyes_open else 'closed'}, "
                    f"occluder {self.occluder}), "
                    f"learner looks at {self.look}")
        return None

    def close(self):
        pass


parallel_env, raw_env, env = env_functions(GazeFollowingEnv)
