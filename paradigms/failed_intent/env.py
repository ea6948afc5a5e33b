"""# Failed intent

Meltzoff (1995): an instructor acts on a toy (completes the act, fails at it, handles it,
or a device traces the failed movement); then the infant acts on its own copy of the toy.

| Import             | `from infantsim.paradigms.failed_intent import env, parallel_env` |
|--------------------|----------------------------------------------------------|
| Registered as      | `infantsim/failed_intent-v0` (parallel and AEC)            |
| Agents             | `instructor`, `learner`, each with its own copy of the toy |
| Action space       | `Box([-0.5, 0, 0], [0.5, 0.5, 1], (3,))`: hand target x, y (m) and grip (>= 0.5 holds); `None` keeps the hand where it is, holding or not |
| Observation space  | `Box(11,)`: what an onlooker sees of its own scene (hand x, y, the moved part's x, y, held) and of the other's (5 more), and the other's body (0 a hand, 1 a device) |
| Render modes       | `human`, `rgb_array`, `ansi`                                 |

Each step is one control frame (1/40 s, 6 physics steps). The reward is 1 on the step at
which an agent's toy first reaches its target state. A copy of the toy that no one acts
on (action `None`) and whose parts are all still and free is not simulated for that
step, as a physics engine lets resting bodies sleep.

### Arguments
| argument | default | meaning |
|---|---|---|
| `max_cycles` | 200 | control frames before truncation |
| `render_mode` | None | `human`, `rgb_array` or `ansi` |

Reset options: `toy` (one of `toys.TOYS`, or a `FamiliarToy`; default drawn at random),
`demonstrator` (`hand` or `device`), `instructor_grip` / `learner_grip` (grip force in N,
default 20), `instructor_hand` / `learner_hand` (the hand's start, x and y in m).

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import cv2
import numpy as np
import pymunk
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.errors import InfantsimError
from infantsim.physics import position

from .toys import FPS, TOYS, FamiliarToy, Scene

GRIP_FORCE = 20.0


class FailedIntentEnv(DyadEnv):
    metadata = {"render_fps": 40}
    action_help = {a: "hand target x, y in metres and grip" for a in AGENTS}

    def __init__(self, max_cycles: int = 200, render_mode: str | None = None):
        super().__init__(dict.fromkeys(AGENTS, spaces.Box(-10.0, 10.0, (11,), dtype=np.float64)),
                         dict.fromkeys(AGENTS, spaces.Box(np.array([-0.5, 0.0, 0.0]),
                                                          np.array([0.5, 0.5, 1.0]), dtype=np.float64)),
                         max_cycles, render_mode)
        self.scenes: dict[str, Scene] = {}
        self.demonstrator, self.done_act, self.grip_force = "hand", {}, {}

    def observe(self) -> dict:
        seen = {a: np.array(self.scenes[a].view(), dtype=np.float64) for a in AGENTS}
        body = 0.0 if self.demonstrator == "hand" else 1.0
        return {"instructor": np.concatenate([seen["instructor"], seen["learner"], [0.0]]),
                "learner": np.concatenate([seen["learner"], seen["instructor"], [body]])}

    def step_learner(self, action) -> tuple[np.ndarray, float]:
        """`step({"learner": action, "instructor": None})` for the infant's own commands
        (their hot path): the same world step (`advance`), returning the learner's view, its
        observation's first five numbers (hand x, y, part x, y, held), and its reward,
        without the observations of both agents."""
        rewards, _, _ = self.advance({"learner": action, "instructor": None})
        return np.array(self.scenes["learner"].view(), dtype=np.float64), float(rewards.get("learner", 0.0))

    def reset_world(self, options: dict) -> None:
        toy = options.get("toy") or TOYS[int(self.np_random.integers(len(TOYS)))]
        if not isinstance(toy, FamiliarToy) and toy not in TOYS:
            raise InfantsimError(f"unknown toy {toy!r}; use one of {', '.join(TOYS)}")
        self.demonstrator = options.get("demonstrator", "hand")
        if self.demonstrator not in ("hand", "device"):
            raise InfantsimError(f"demonstrator must be hand or device, got {self.demonstrator!r}")
        self.scenes = {a: Scene(toy) for a in AGENTS}
        self.grip_force = {a: float(options.get(f"{a}_grip", GRIP_FORCE)) for a in AGENTS}
        for a in AGENTS:
            if options.get(f"{a}_hand") is not None:
                self.scenes[a].hand.position = tuple(map(float, options[f"{a}_hand"]))
        self.done_act = dict.fromkeys(AGENTS, False)

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        rewards = {}
        for a, act in actions.items():
            sc = self.scenes[a]
            if act is None:                   # no command: the hand stays, holding or not
                if not sc.at_rest():          # (left alone and still: nothing to simulate)
                    sc.step_frame(position(sc.hand), sc.grip is not None, self.grip_force[a])
            else:
                x, y = min(max(float(act[0]), -0.5), 0.5), min(max(float(act[1]), 0.0), 0.5)
                sc.step_frame((x, y), act[2] >= 0.5, self.grip_force[a])
            done = sc.target_act()
            rewards[a] = float(done and not self.done_act[a])
            self.done_act[a] = self.done_act[a] or done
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


SETTLE = 1.0          # s the toy is left to settle after an act, the hand withdrawn
REST = (-0.3, 0.35)   # where a withdrawn hand waits


def perform(env: FailedIntentEnv, agent: str, toy, keyframes, grip_force: float,
            demonstrator: str = "hand", film: list | None = None) -> tuple[bool, list[tuple]]:
    """One act through the env: `agent` plays a motor program on its copy of `toy`, one
    step per control frame (the other agent does nothing), then lets go and withdraws
    its hand, up and away, while the toy settles. Returns whether the toy is in its
    target state once settled, and what the other agent saw of the act, frame by frame:
    (hand x, y, the moved part's x, y, held). `film`, if given, gets every other frame
    of the agent's scene as an image."""
    other = "learner" if agent == "instructor" else "instructor"
    obs, _ = env.reset(options={"toy": toy, "demonstrator": demonstrator,
                                f"{agent}_grip": grip_force,
                                f"{agent}_hand": (keyframes[0].x, keyframes[0].y)})
    seen = []
    for (x, y), grip in env.scenes[agent].hand_path(keyframes):
        obs, *_ = env.step({agent: (x, y, float(grip)), other: None})
        seen.append(tuple(obs[other][5:10]))
        if film is not None and len(seen) % 2 == 1:
            film.append(draw_scene(env.scenes[agent]))
    scene = env.scenes[agent]
    x = scene.hand.position.x
    for k in range(int(SETTLE * FPS)):
        if k >= 2 and scene.at_rest():      # the hand is away and the toy still: it stays so
            break
        env.step({agent: (x, REST[1], 0.0) if k == 0 else (*REST, 0.0), other: None})
    return scene.target_act(), seen


parallel_env, raw_env, env = env_functions(FailedIntentEnv)
