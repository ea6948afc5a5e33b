"""# Object lift

The humanoid experiment of the paper (section 4.3, Figs. 8-10) in pymunk: a human
instructor and a robot learner, each with two arms, each at its own table with its own box.
The two workspaces differ: each is placed in the world by its `Frame` (offset and scale).

| Import             | `from infantsim.paradigms.object_lift import env, parallel_env` |
|--------------------|--------------------------------------------------------|
| Registered as      | `infantsim/object_lift-v0` (parallel and AEC)                 |
| Agents             | `instructor` (human), `learner` (robot)                  |
| Action space       | `Box(-pi, pi, (4,))`: joint-angle targets, left shoulder, left elbow, right shoulder, right elbow |
| Observation space  | `Box(14,)`: own joint angles (with sensor noise), own box pose (x, y, theta) in the world, the other's joint angles (with sensor noise), the other's box pose |
| Render modes       | `human`, `rgb_array`, `ansi`                                       |

Each step is one control frame of 1/40 s (4 physics steps). A hand grips the box when it
comes to rest at a side of the box (see physics.py); an episode is one attempt and ends
by truncation after `max_cycles` frames, when each agent's reward is 1 if its box is in
the goal state (lifted to chest height, level), else 0. A workspace that no one acts on
(action `None`: the arms hold their pose), with no grip and its box still, is not simulated
for that step, as a physics engine lets resting bodies sleep.

### Arguments
| argument | default | meaning |
|---|---|---|
| `human_frame`, `robot_frame` | identity; offset (2.0, 0.3), scale 0.6 | `infantsim.frames.Frame` of each workspace |
| `human_grip`, `human_torque` | 3.0, 3.0 | grip force per hand (box weights) and grip torque (box weight x half width) |
| `robot_grip`, `robot_torque` | 0.8, 0.5 | the same for the robot |
| `sensor_noise` | 0.02 | SD (rad) of the joint-angle readings in observations |
| `max_cycles` | 72 | frames per attempt (one lift) |

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.frames import Frame

from .motions import BOX_H, BOX_W, CHEST, FRAMES, SHOULDERS, fk
from .physics import LiftScene

HUMAN_FRAME = Frame()
ROBOT_FRAME = Frame((2.0, 0.3), 0.0, (0.6, 0.6))
# Box states (x, y, theta) in the workspace frame, cut into bins centred on the resting
# box (y = BOX_H / 2) and on the goal (x = 0, y = CHEST, level): 11 x 13 x 18 states.
X_BIN, Y_BIN, THETA_BIN = 0.1, (CHEST - BOX_H / 2) / 4, math.radians(20)
NX, NY, NTHETA = 11, 13, 18
N_BOX_STATES = NX * NY * NTHETA


def discretise(local_pose) -> int:
    x, y, th = local_pose
    bx = min(NX - 1, max(0, math.floor(x / X_BIN + 0.5) + NX // 2))
    by = min(NY - 1, max(0, math.floor((y - BOX_H / 2) / Y_BIN + 0.5) + 1))
    bt = math.floor(th / THETA_BIN + 0.5) % NTHETA
    return (bx * NY + by) * NTHETA + bt


GOAL_STATE = discretise((0.0, CHEST, 0.0))
REST_STATE = discretise((0.0, BOX_H / 2, 0.0))


def in_goal(local_pose) -> bool:
    return discretise(local_pose) == GOAL_STATE


class ObjectLiftEnv(DyadEnv):
    metadata = {"render_fps": 40}

    def __init__(self, human_frame: Frame = HUMAN_FRAME, robot_frame: Frame = ROBOT_FRAME,
                 human_grip: float = 3.0, human_torque: float = 3.0, robot_grip: float = 0.8,
                 robot_torque: float = 0.5, sensor_noise: float = 0.02, max_cycles: int = FRAMES,
                 render_mode: str | None = None):
        super().__init__(dict.fromkeys(AGENTS, spaces.Box(-1e3, 1e3, (14,), dtype=np.float64)),  # m, rad
                         dict.fromkeys(AGENTS, spaces.Box(-math.pi, math.pi, (4,), dtype=np.float64)),
                         max_cycles, render_mode)
        self.frames = {"instructor": human_frame, "learner": robot_frame}
        self.scenes = {"instructor": LiftScene(human_frame, human_grip, human_torque),
                       "learner": LiftScene(robot_frame, robot_grip, robot_torque)}
        self.sensor_noise = float(sensor_noise)

    def observe(self) -> dict:
        noise = self.np_random.normal(0.0, self.sensor_noise, (2, 4))
        parts = {a: (self.scenes[a].angles + noise[i], self.scenes[a].box_pose())
                 for i, a in enumerate(AGENTS)}
        out = {}
        for a in AGENTS:
            other = "learner" if a == "instructor" else "instructor"
            out[a] = np.concatenate([parts[a][0], parts[a][1], parts[other][0], parts[other][1]])
        return out

    def reset_world(self, options: dict) -> None:
        for a in AGENTS:
            sc = self.scenes[a]
            sc.reset()
            start = options.get(f"{a}_start")
            sc.set_pose(np.zeros(4) if start is None else np.asarray(start, dtype=float))

    def local_box_pose(self, agent: str) -> np.ndarray:
        """The agent's box pose in its own workspace frame."""
        return self.frames[agent].pose_to_local(self.scenes[agent].box_pose())

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        for a in AGENTS:
            act, sc = actions.get(a), self.scenes[a]
            if act is not None:
                sc.step(np.asarray(act, dtype=float))
            elif not sc.at_rest():      # None: hold the pose (left alone and still: nothing to simulate)
                sc.step(sc.angles)
        done = self.cycles >= self.max_cycles
        return {a: float(done and in_goal(self.local_box_pose(a))) for a in actions}, {}

    def draw(self) -> np.ndarray:
        return np.concatenate([render_scene(self.scenes[a], self.frames[a]) for a in AGENTS], axis=1)

    def describe(self) -> str:
        return "\n".join(f"{a}: box at x={p[0]:+.3f} y={p[1]:+.3f} theta={p[2]:+.2f} (local), "
                         f"grips {[g is not None for g in self.scenes[a].grips]}"
                         for a in AGENTS for p in [self.local_box_pose(a)])


def render_scene(scene: LiftScene, frame: Frame, size: int = 240) -> np.ndarray:
    """Draw one workspace in its local frame: table, box, arms."""
    img = np.full((size, size, 3), 245, dtype=np.uint8)
    s = size / 1.4
    def px(p):
        return int(size / 2 + p[0] * s), int(size - 20 - p[1] * s)
    cv2.line(img, px((-0.7, 0)), px((0.7, 0)), (90, 60, 30), 3)
    x, y, th = frame.pose_to_local(scene.box_pose())
    c, sn = math.cos(th), math.sin(th)
    corners = [(x + c * dx - sn * dy, y + sn * dx + c * dy)
               for dx, dy in ((-BOX_W / 2, -BOX_H / 2), (BOX_W / 2, -BOX_H / 2),
                              (BOX_W / 2, BOX_H / 2), (-BOX_W / 2, BOX_H / 2))]
    cv2.fillPoly(img, [np.array([px(p) for p in corners], dtype=np.int32)], (60, 140, 200))
    for k in range(2):
        t1, t2 = scene.angles[2 * k], scene.angles[2 * k + 1]
        sh = SHOULDERS[k]
        el = (sh[0] + 0.35 * math.cos(t1), sh[1] + 0.35 * math.sin(t1))
        hand = fk(t1, t2, sh)
        cv2.line(img, px(sh), px(el), (50, 50, 50), 4)
        cv2.line(img, px(el), px(hand), (80, 80, 80), 3)
        cv2.circle(img, px(hand), 5, (0, 160, 0) if scene.grips[k] is not None else (200, 40, 40), -1)
    cv2.circle(img, px((0.0, 0.85)), 14, (200, 170, 140), -1)
    return img


parallel_env, raw_env, env = env_functions(ObjectLiftEnv)
