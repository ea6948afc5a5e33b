"""# Body babbling

An infant's arm in pymunk (top view, no gravity): a shoulder and an elbow joint, each
driven by a motor, and a hand at the end of the forearm. The learner issues motor commands
and feels its own body: discretised joint angles and hand position. A caregiver
(`instructor`) is present and may stay idle.

| Import             | `from infantsim.paradigms.body_babbling import env, parallel_env` |
|--------------------|----------------------------------------------------------|
| Registered as      | `infantsim/body_babbling-v0` (parallel and AEC)                 |
| Agents             | `instructor` (caregiver), `learner` (infant)               |
| Action space       | learner `Discrete(9)`: (shoulder, elbow) motor commands in {-1, 0, +1}^2, index 3*(m1+1)+(m2+1); caregiver `Discrete(1)` (idle) |
| Observation space  | `MultiDiscrete([bins, bins, hand_bins, hand_bins])`: shoulder bin, elbow bin, hand x bin, hand y bin (both agents see the arm) |
| Render modes       | `human`, `rgb_array`, `ansi`                                         |

Physics (ours): upper arm 0.30 m and forearm 0.25 m, 0.5 kg each; motor speed 2 rad/s,
max torque 5 N m, with Gaussian command noise (SD `motor_noise` x speed); each command
is held for 0.15 s (6 physics steps of 25 ms); joint limits shoulder [-1.5, 1.5] rad,
elbow [0, 2.6] rad; each range is cut into `bins` (default 8) equal bins.

### Arguments
| argument | default | meaning |
|---|---|---|
| `bins` | 8 | bins of each joint's range (proprioceptive states: bins x bins) |
| `hand_bins` | 8 | bins of the hand's x and y |
| `motor_noise` | 0.3 | SD of the command noise, as a share of the motor speed |
| `max_cycles` | 1000 | steps before truncation |
| `render_mode` | None | `human`, `rgb_array` or `ansi` |

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pymunk
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.errors import InfantsimError
from infantsim.physics import advance, angle

LIMITS = ((-1.5, 1.5), (0.0, 2.6))
LENGTHS = (0.30, 0.25)
N_COMMANDS = 9
DT, SUBSTEPS = 0.025, 6


def command(action: int) -> tuple[int, int]:
    return action // 3 - 1, action % 3 - 1


class Arm:
    """The pymunk arm. `step(m1, m2, rng)` holds one motor command; `angles()` reads it."""

    def __init__(self, speed: float = 2.0, max_torque: float = 5.0, noise: float = 0.3):
        self.speed, self.noise = speed, noise
        sp = self.space = pymunk.Space()
        sp.gravity = (0, 0)
        sp.damping = 0.2                       # the arm loses momentum between commands
        l1, l2 = LENGTHS
        self.upper = pymunk.Body(0.5, pymunk.moment_for_segment(0.5, (0, 0), (l1, 0), 0.02))
        self.fore = pymunk.Body(0.5, pymunk.moment_for_segment(0.5, (0, 0), (l2, 0), 0.02))
        self.fore.position = (l1, 0)
        sp.add(self.upper, pymunk.Segment(self.upper, (0, 0), (l1, 0), 0.02),
               self.fore, pymunk.Segment(self.fore, (0, 0), (l2, 0), 0.02))
        for shape in list(sp.shapes):
            shape.filter = pymunk.ShapeFilter(group=1)    # the arm does not collide with itself
        s = sp.static_body
        self.motors = (pymunk.SimpleMotor(s, self.upper, 0.0), pymunk.SimpleMotor(self.upper, self.fore, 0.0))
        for m in self.motors:
            m.max_force = max_torque
        sp.add(pymunk.PivotJoint(s, self.upper, (0, 0)),
               pymunk.PivotJoint(self.upper, self.fore, (l1, 0)),
               pymunk.RotaryLimitJoint(s, self.upper, *LIMITS[0]),
               pymunk.RotaryLimitJoint(self.upper, self.fore, *LIMITS[1]), *self.motors)

    def set_angles(self, a1: float, a2: float) -> None:
        l1 = LENGTHS[0]
        self.upper.angle, self.upper.position = a1, (0, 0)
        self.fore.angle = a1 + a2
        self.fore.position = (l1 * math.cos(a1), l1 * math.sin(a1))
        for b in (self.upper, self.fore):
            b.velocity, b.angular_velocity = (0, 0), 0.0
        self.space.reindex_shapes_for_body(self.upper)
        self.space.reindex_shapes_for_body(self.fore)

    def angles(self) -> tuple[float, float]:
        a = angle(self.upper)
        return a, angle(self.fore) - a

    def hand(self) -> tuple[float, float]:
        p = self.fore.local_to_world((LENGTHS[1], 0))
        return p.x, p.y

    def step(self, m1: int, m2: int, rng: np.random.Generator) -> None:
        # SimpleMotor's rate is the relative angular velocity b - a, with sign reversed
        r = rng.normal(0.0, self.noise * self.speed, 2)
        self.motors[0].rate = -(m1 * self.speed + r[0])
        self.motors[1].rate = -(m2 * self.speed + r[1])
        advance(self.space, DT, SUBSTEPS)        # SUBSTEPS of Space.step(DT), the same floats


def bin_of(x: float, lo: float, hi: float, n: int) -> int:
    return min(n - 1, max(0, int((x - lo) / (hi - lo) * n)))


class BodyBabblingEnv(DyadEnv):
    metadata = {"render_fps": 10}
    action_help = {"learner": "motor commands", "instructor": "the caregiver has one action, 0 (idle)"}

    def __init__(self, bins: int = 8, hand_bins: int = 8, motor_noise: float = 0.3,
                 max_cycles: int = 1000, render_mode: str | None = None):
        if bins < 2 or hand_bins < 2:
            raise InfantsimError("bins and hand_bins must be at least 2")
        self.bins, self.hand_bins, self.motor_noise = int(bins), int(hand_bins), float(motor_noise)
        obs = spaces.MultiDiscrete([self.bins, self.bins, self.hand_bins, self.hand_bins])
        super().__init__(dict.fromkeys(AGENTS, obs),
                         {"learner": spaces.Discrete(N_COMMANDS), "instructor": spaces.Discrete(1)},
                         max_cycles, render_mode)
        self.arm = Arm(noise=self.motor_noise)
        self.n_states = self.bins * self.bins

    def body_state(self) -> int:
        """The learner's proprioceptive state code: shoulder bin x bins + elbow bin."""
        a1, a2 = self.arm.angles()
        return bin_of(a1, *LIMITS[0], self.bins) * self.bins + bin_of(a2, *LIMITS[1], self.bins)

    def observe(self) -> dict:
        a1, a2 = self.arm.angles()
        hx, hy = self.arm.hand()
        reach = sum(LENGTHS)
        o = np.array([bin_of(a1, *LIMITS[0], self.bins), bin_of(a2, *LIMITS[1], self.bins),
                      bin_of(hx, -reach, reach, self.hand_bins),
                      bin_of(hy, -reach, reach, self.hand_bins)], dtype=np.int64)
        return {ag: o.copy() for ag in AGENTS}

    def reset_world(self, options: dict) -> None:
        a = options.get("angles")
        if a is None:
            a = [self.np_random.uniform(*LIMITS[0]) * 0.8, self.np_random.uniform(*LIMITS[1])]
        self.arm.set_angles(float(a[0]), float(a[1]))

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        a = actions["learner"]
        self.arm.step(*command(4 if a is None else int(a)), self.np_random)   # 4: (0, 0), no command
        return {}, {}

    def draw(self) -> np.ndarray:
        return render_arm(self.arm)

    def describe(self) -> str:
        a1, a2 = self.arm.angles()
        hx, hy = self.arm.hand()
        return f"shoulder {a1:+.2f} rad, elbow {a2:+.2f} rad, hand ({hx:+.3f}, {hy:+.3f}) m"


def render_arm(arm: Arm, size: int = 240, trail: list | None = None) -> np.ndarray:
    img = np.full((size, size, 3), 245, dtype=np.uint8)
    scale = size / (2.4 * sum(LENGTHS))
    def px(p):
        return int(size / 2 + p[0] * scale), int(size / 2 - p[1] * scale)
    if trail:
        cv2.polylines(img, [np.array([px(p) for p in trail], dtype=np.int32)], False, (180, 180, 230), 1)
    elbow = arm.fore.position
    cv2.line(img, px((0, 0)), px(elbow), (60, 60, 60), 6)
    cv2.line(img, px(elbow), px(arm.hand()), (90, 90, 90), 5)
    cv2.circle(img, px((0, 0)), 7, (30, 30, 30), -1)
    cv2.circle(img, px(arm.hand()), 8, (40, 110, 230), -1)
    return img


parallel_env, raw_env, env = env_functions(BodyBabblingEnv)
