"""# Facial imitation

Meltzoff & Moore (1977, 1983): an adult models facial gestures to a neonate, who watches
and then responds.

| Import             | `from infantsim.paradigms.facial_imitation import env, parallel_env` |
|--------------------|-------------------------------------------------------------|
| Registered as      | `infantsim/facial_imitation-v0` (parallel and AEC)                 |
| Agents             | `instructor` (the adult model), `learner` (the neonate)       |
| Action space       | instructor `Discrete(5)`: show neutral, tongue protrusion, mouth opening, lip protrusion, finger movement; learner `Discrete(5)`: relax, or move the tongue, mouth, lips or fingers |
| Observation space  | learner: `Dict(image=Box(0, 255, (160, 160, 3), uint8), proprioception=Discrete(5))`: the adult's face as rendered (a new frame when she acts, the same while she holds still: instructor action `None`), and its own face's configuration; instructor: `MultiDiscrete([5])`, the neonate's face |
| Render modes       | `human`, `rgb_array`, `ansi`                                            |

The neonate's face (ours): a motor command for an organ produces that organ's gesture with
probability `motor_precision` (default 0.6), otherwise one of the other three gestures
(immature motor control); relaxing returns the face to neutral. Its proprioception
reports the gesture its face made, in the same terms as perception (`supramodal`).

### Arguments
| argument | default | meaning |
|---|---|---|
| `motor_precision` | 0.6 | P(a motor command makes its own gesture) |
| `max_cycles` | 200 | steps before truncation |
| `render_mode` | None | `human`, `rgb_array` or `ansi` |

Reset options: `face` (a `FaceParams` for the adult; default drawn from the env's generator).

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.errors import InfantsimError
from infantsim.perception import GESTURES
from infantsim.stimuli.faces import FACE_SIZE, render_face, sample_face

N = len(GESTURES)


class FacialImitationEnv(DyadEnv):
    metadata = {"render_fps": 4}
    action_help = {"instructor": "neutral, then the four gestures; None holds still",
                   "learner": "relax, then tongue, mouth, lips, fingers"}

    def __init__(self, motor_precision: float = 0.6, max_cycles: int = 200, render_mode: str | None = None):
        if not 0.0 <= motor_precision <= 1.0:
            raise InfantsimError(f"motor_precision must be in [0, 1], got {motor_precision}")
        super().__init__({"learner": spaces.Dict({"image": spaces.Box(0, 255, (FACE_SIZE, FACE_SIZE, 3), np.uint8),
                                                  "proprioception": spaces.Discrete(N)}),
                          "instructor": spaces.MultiDiscrete([N])},
                         dict.fromkeys(AGENTS, spaces.Discrete(N)), max_cycles, render_mode)
        self.motor_precision = motor_precision
        self.shown, self.own, self.frame, self.new_frame = 0, 0, None, True

    def _image(self) -> np.ndarray:
        rng = self.np_random
        f = dataclasses.replace(self.face, gesture=GESTURES[self.shown],
                                pan=float(np.clip(rng.normal(0, 8), -60, 60)),
                                tilt=float(np.clip(rng.normal(0, 4), -30, 30)),
                                finger_phase=int(rng.integers(5)))
        return render_face(f, rng)

    def observe(self) -> dict:
        # the adult's face is drawn anew when she acts; while she holds still (no
        # instructor action this step) the neonate sees the same frame
        if self.new_frame or self.frame is None:
            self.frame = self._image()
        return {"learner": {"image": self.frame.copy(), "proprioception": self.own},
                "instructor": np.array([self.own], dtype=np.int64)}

    def reset_world(self, options: dict) -> None:
        self.face = options.get("face") or sample_face(self.np_random, pan=0.0, tilt=0.0, gesture="neutral")
        self.shown, self.own, self.frame, self.new_frame = 0, 0, None, True

    def move(self, command: int) -> int:
        """The neonate's face: the gesture a motor command produces."""
        if command == 0:
            return 0
        if self.np_random.random() < self.motor_precision:
            return command
        others = [g for g in range(1, N) if g != command]
        return others[int(self.np_random.integers(len(others)))]

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        self.new_frame = actions["instructor"] is not None
        if self.new_frame:
            self.shown = int(actions["instructor"])
        self.own = self.move(int(actions["learner"] or 0))
        return {}, {}

    def draw(self) -> np.ndarray:
        return self._image()[..., ::-1].copy()

    def describe(self) -> str:
        return f"adult shows {GESTURES[self.shown]}, neonate shows {GESTURES[self.own]}"


parallel_env, raw_env, env = env_functions(FacialImitationEnv)
