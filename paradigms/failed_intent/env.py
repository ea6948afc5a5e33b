"""# Failed intent

Meltzoff (1995): an instructor acts on a toy (completes the act, fails at it, handles it,
or a device traces the failed movement); then the infant acts on the same toy.

| Import             | `from infantsim.paradigms.failed_intent import env, parallel_env` |
|--------------------|----------------------------------------------------------|
| Registered as      | `infantsim/failed_intent-v0` (parallel)                    |
| Agents             | `instructor`, `learner`, each with its own copy of the toy |
| Action space       | `Box([-0.5, 0, 0], [0.5, 0.5, 1], (3,))`: hand target x, y (m) and grip (>= 0.5 holds) |
| Observation space  | `Box(17,)`: own toy parts and hand (8), the other's (8), the other's body (0 hand, 1 device) |
| Render modes       | `rgb_array`, `ansi`                                         |

Each step is one control frame (1/40 s, 6 physics steps). Reset options: `toy` (one of
`toys.TOYS`; default drawn at random), `demonstrator` ("hand" or "device"). The reward
is 1 on the step at which an agent's toy first reaches its target state.
"""

from __future__ import annotations

import cv2
import numpy as np
import pymunk
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.errors import InfantsimError

from .toys import TOYS, Scene

GRIP_FORCE = 20.0


class FailedIntentEnv(DyadEnv):
    metadata = {"render_fps": 40}
    action_help = {a: "hand target x, y in metres and grip" for a in AGENTS}

    def __init__(self, max_cycles: int = 200, render_mode: str | None = None):
        super().__init__(dict.fromkeys(AGENTS, spaces.Box(-10.0, 10.0, (17,), dtype=np.float64)),
                         dict.fromkeys(AGENTS, spaces.Box(np.array([-0.5, 0.0, 0.0]),
                                                          np.array([0.5, 0.5, 1.0]), dtype=np.float64)),
                         max_cycles, render_mode)
        self.scenes: dict[str, Scene] = {}
        self.demonstrator, self.done_act = "hand", {}

    def observe(self) -> dict:
        st = {a: self.scenes[a].state() for a in AGENTS}
        body = 0.0 if self.demonstrator == "hand" else 1.0
        return {"instructor": np.concatenate([st["instructor"], st["learner"], [0.0]]),
                "learner": np.concatenate([st["learner"], st["instructor"], [body]])}

    def reset_world(self, options: dict) -> None:
        toy = options.get("toy") or TOYS[int(self.np_random.integers(len(TOYS)))]
        if toy not in TOYS:
            raise InfantsimError(f"unknown toy {toy!r}; use one of {', '.join(TOYS)}")
        self.demonstrator = options.get("demonstrator", "hand")
        self.scenes = {a: Scene(toy) for a in AGENTS}
        self.done_act = dict.fromkeys(AGENTS, False)

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        rewards = {}
        for a, act in actions.items():
            sc = self.scenes[a]
            if act is None:                   # no command: the hand stays, holding or not
                sc.step_frame((sc.hand.position.x, sc.hand.position.y), sc.grip is not None, GRIP_FORCE)
            else:
                x, y = float(np.clip(act[0], -0.5, 0.5)), float(np.clip(act[1], 0.0, 0.5))
                sc.step_frame((x, y), act[2] >= 0.5, GRIP_FORCE)
            first = sc.target_act() and not self.done_act[a]
            self.done_act[a] = self.done_act[a] or sc.target_act()
            rewards[a] = float(first)
        return rewards, {}

    def draw(self) -> np.ndarray:
        return np.concatenate([draw_scene(self.scenes[a]) for a in AGENTS], axis=1)

    def describe(self) -> str:
        return "; ".join(f"{a}: {self.scenes[a].toy}, target act {'done' if self.done_act[a] else 'not done'}"
                         for a in AGENTS)


def draw_scene(scene: Scene, w: int = 240, h: int = 160) -> np.ndarray:
    """Every shape of the scene (segments, polygons, discs), drawn with opencv, in RGB."""
    img = np.full((h, w, 3), 245, dtype=np.uint8)
    s = w / 0.7
    def px(p):
        return int(w / 2 + p[0] * s), int(h - 12 - p[1] * s)
    for shape in scene.space.shapes:
        body = shape.body
        colour = (90, 60, 30) if body.body_type == pymunk.Body.STATIC else (40, 110, 210)
        if body is scene.hand:
            colour = (200, 60, 40) if scene.grip is not None else (230, 150, 120)
        if isinstance(shape, pymunk.Segment):
            a, b = body.local_to_world(shape.a), body.local_to_world(shape.b)
            cv2.line(img, px(a), px(b), colour, max(1, int(shape.radius * s * 2)))
        elif isinstance(shape, pymunk.Poly):
            pts = np.array([px(body.local_to_world(v)) for v in shape.get_vertices()], dtype=np.int32)
            cv2.fillPoly(img, [pts], colour)
        elif isinstance(shape, pymunk.Circle):
            c = body.local_to_world(shape.offset)
            cv2.circle(img, px(c), max(2, int(shape.radius * s)), colour, -1)
    return img


parallel_env, raw_env, env = env_functions(FailedIntentEnv)
