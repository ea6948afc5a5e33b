"""# Gaze following

Brooks & Meltzoff (2002, 2005): an instructor turns her head (eyes open or closed) to one
of two or more objects on a table; the infant's first look is scored.

| Import             | `from infantsim.paradigms.gaze_following import env, parallel_env` |
|--------------------|-----------------------------------------------------------|
| Registered as      | `infantsim/gaze_following-v0` (parallel and AEC)                 |
| Agents             | `instructor`, `learner`                                     |
| Action space       | instructor `Discrete(n_objects + 1)`: look at object k, or at the infant (n); learner `Discrete(n_objects)`: look at object k |
| Observation space  | learner: `Box(0, 255, (220, 320, 3), uint8)`, the rendered scene; instructor: `Discrete`-coded last look of the learner (`MultiDiscrete([n + 1])`) |
| Render modes       | `human`, `rgb_array`, `ansi`                                          |

One episode is one trial: the instructor turns (step 1), then the learner looks (step 2);
the learner's reward is 1 if it looks at the instructor's object. Reset options:
`eyes_open` (bool), `occluder` (none, blindfold or headband), `objects` (list of `SceneObject`), `face` (a `FaceParams` for the
instructor's appearance); otherwise they are drawn from the env's generator.

### Arguments
| argument | default | meaning |
|---|---|---|
| `n_objects` | 2 | objects on the table (2 to 5) |
| `max_cycles` | 2 | steps per episode (one trial: the turn, then the look) |
| `render_mode` | None | `human`, `rgb_array` or `ansi` |

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
from gymnasium import spaces

from infantsim.envs import DyadEnv, env_functions
from infantsim.errors import InfantsimError
from infantsim.stimuli.faces import (SCENE_FACE_XY, SCENE_H, SCENE_W, gaze_angles, render_scene,
                           sample_face, sample_objects)

FACE_XY = SCENE_FACE_XY


class GazeFollowingEnv(DyadEnv):
    metadata = {"render_fps": 2}
    action_help = {"instructor": "object k, or the infant (n_objects)", "learner": "object k"}

    def __init__(self, n_objects: int = 2, render_mode: str | None = None, max_cycles: int = 2):
        if not 2 <= n_objects <= 5:
            raise InfantsimError(f"n_objects must be 2 to 5, got {n_objects}")
        super().__init__({"learner": spaces.Box(0, 255, (SCENE_H, SCENE_W, 3), dtype=np.uint8),
                          "instructor": spaces.MultiDiscrete([n_objects + 1])},
                         {"instructor": spaces.Discrete(n_objects + 1), "learner": spaces.Discrete(n_objects)},
                         max_cycles, render_mode)
        self.n_objects = n_objects
        self.image = np.zeros((SCENE_H, SCENE_W, 3), np.uint8)
        self.target, self.look = n_objects, n_objects
        self.eyes_open, self.occluder = True, "none"

    def _draw_scene(self) -> None:
        if self.target < self.n_objects:
            pan, tilt = gaze_angles(FACE_XY, self.objects[self.target])
        else:
            pan, tilt = 0.0, 0.0
        self.face = dataclasses.replace(self.base_face, pan=pan, tilt=tilt, eyes_open=self.eyes_open,
                                        occluder=self.occluder)
        self.image = render_scene(self.face, self.objects, self.np_random)

    def observe(self) -> dict:
        return {"learner": self.image.copy(), "instructor": np.array([self.look], dtype=np.int64)}

    def reset_world(self, options: dict) -> None:
        rng = self.np_random
        self.eyes_open = bool(options.get("eyes_open", True))
        self.occluder = str(options.get("occluder", "none"))
        self.objects = list(options.get("objects") or sample_objects(rng, self.n_objects))
        face = options.get("face") or sample_face(rng, pan=0.0, tilt=0.0, gesture="neutral", radius=34)
        self.base_face = dataclasses.replace(face, cx=FACE_XY[0], cy=FACE_XY[1])
        self.target, self.look = self.n_objects, self.n_objects
        self._draw_scene()

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        if actions["instructor"] is not None:
            self.target = int(actions["instructor"])
            self._draw_scene()
        reward = 0.0
        if actions["learner"] is not None:
            self.look = int(actions["learner"])
            reward = float(self.look == self.target)
        return {"learner": reward}, {}

    def draw(self) -> np.ndarray:
        img = self.image.copy()
        if self.look < self.n_objects:
            o = self.objects[self.look]
            cv2.circle(img, (o.x, o.y), o.size + 5, (0, 200, 0), 2)
        return img[..., ::-1].copy()       # RGB

    def describe(self) -> str:
        return (f"instructor looks at {self.target} (eyes {'open' if self.eyes_open else 'closed'}, "
                f"occluder {self.occluder}), learner looks at {self.look}")


parallel_env, raw_env, env = env_functions(GazeFollowingEnv)
