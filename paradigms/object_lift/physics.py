"""pymunk scenes for the object-lift paradigm.

`LiftScene`: a frontal view with gravity. A box rests on a table, and two hands follow
an actor's joint-angle program through forward kinematics. A hand that comes within
`GRASP_DISTANCE` of a grasp point (a side of the box, at mid-height) grips it: a stiff
spring (DampedSpring) and a rotary spring join the hand to the box. A grip holds only
while its spring force stays under the hand's grip force and its torque under the
grip torque. Otherwise the grip slips and is lost for the rest of the attempt. A hand
grips only once it has nearly stopped (`GRASP_SPEED`), as a reaching hand does.

Strength is in units of the box's weight W (ours; the paper gives none). The human grips
with 3 W per hand and a torque of 3 W·(w/2), so one hand can lift and level the box. The
robot grips with 0.75 W per hand and 0.5 W·(w/2), so one hand cannot lift the box. Two
hands lift it, but a lifting acceleration of about 3 m/s² leaves a small margin: when
one arm runs ahead of the other, that hand takes more of the load and slips. Success and
failure come from these forces, not from a coin flip.

The scene is built in world coordinates: the actor's local layout (motions.py) is mapped
through its `Frame` (offset and a uniform scale; rotation must be 0 so that gravity points
down the table's normal).
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from infantsim.frames import Frame
from infantsim.physics import advance, angle, distance, position, set_velocity, stretch, world_point

from .motions import BOX_H, BOX_W, FPS, SHOULDERS, fk

G = 9.81
BOX_MASS = 2.0
SUBSTEPS = 4
GRASP_DISTANCE = 0.03          # local metres: a hand this close to a grasp point ...
GRASP_SPEED = 0.1              # ... and this slow (local m/s) grips it
STRETCH_PER_WEIGHT = 0.02      # local metres of spring stretch under the box's weight


class LiftScene:
    def __init__(self, frame: Frame, grip: float = 3.0, torque: float = 3.0):
        if frame.rotation != 0.0 or frame.scale[0] != frame.scale[1]:
            raise ValueError("a physics frame needs rotation 0 and a uniform scale")
        self.frame, self.scale = frame, frame.scale[0]
        self._origin = tuple(map(float, frame.offset))
        self.weight = BOX_MASS * G
        self.grip_force = grip * self.weight
        self.grip_torque = torque * self.weight * self.scale * BOX_W / 2
        self.reset()

    def reset(self) -> None:
        sc = self.scale
        sp = self.space = pymunk.Space()
        sp.gravity = (0, -G)
        ox, oy = self.frame.offset
        table = pymunk.Segment(sp.static_body, (ox - 1.5 * sc, oy), (ox + 1.5 * sc, oy), 0.005)
        table.friction = 0.8
        w, h = BOX_W * sc, BOX_H * sc
        self.box = pymunk.Body(BOX_MASS, pymunk.moment_for_box(BOX_MASS, (w, h)))
        self.box.position = tuple(self.frame.to_world([0.0, BOX_H / 2]))
        shape = pymunk.Poly.create_box(self.box, (w, h))
        shape.friction = 0.8
        sp.add(table, self.box, shape)
        self.hands = []
        for k in range(2):
            hb = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            sp.add(hb)
            self.hands.append(hb)
        self.grips: list[tuple | None] = [None, None]
        self.spent = [False, False]
        self.speed = [0.0, 0.0]
        self.angles = np.zeros(4)
        self.frames = 0
        self._place([0.0] * 4, first=True)

    def hand_world(self, k: int, angles) -> tuple[float, float]:
        lx, ly = fk(float(angles[2 * k]), float(angles[2 * k + 1]), SHOULDERS[k])
        # Frame.to_world with rotation 0 (checked in __init__), without numpy: the same floats
        return lx * self.scale + self._origin[0], ly * self.scale + self._origin[1]

    def _place(self, angles, first: bool = False) -> None:
        for k, hb in enumerate(self.hands):
            target = self.hand_world(k, angles)
            if first:
                hb.position = target
                self.speed[k] = 0.0
            else:
                x, y = position(hb)
                v = ((target[0] - x) * FPS, (target[1] - y) * FPS)
                set_velocity(hb, v)
                self.speed[k] = distance(v, (0.0, 0.0)) / self.scale

    def set_pose(self, angles) -> None:
        """Put the hands at a program's first frame without moving anything else."""
        self.angles = np.asarray(angles, dtype=float)
        self._place(self.angles, first=True)

    def grasp_point(self, k: int) -> tuple[float, float]:
        side = -1 if k == 0 else 1
        return world_point(self.box, (side * BOX_W * self.scale / 2, 0.0))

    def at_rest(self, speed: float = 1e-4) -> bool:
        """No grip holds the box, the hands have stopped and the box is still (below `speed`
        m/s and rad/s): with the hands held where they are, the scene stays as it is."""
        if not self.frames or self.grips != [None, None] or max(self.speed) >= speed:
            return False                # (a new scene must first settle under gravity)
        return self.box.velocity.length < speed and abs(self.box.angular_velocity) < speed

    def step(self, angles) -> None:
        """One control frame (1/FPS s): move the hands towards the joint angles."""
        self.frames += 1
        self.angles = np.asarray(angles, dtype=float)
        self._place(self.angles)
        advance(self.space, 1.0 / (FPS * SUBSTEPS), SUBSTEPS,
                self._check_grips if self.grips != [None, None] else None)
        for hb in self.hands:
            set_velocity(hb, (0, 0))
        self._try_grasp()

    def _try_grasp(self) -> None:
        for k, hb in enumerate(self.hands):
            if self.grips[k] is not None or self.spent[k]:
                continue
            gp = self.grasp_point(k)
            if (math.dist(gp, position(hb)) < GRASP_DISTANCE * self.scale
                    and self.speed[k] < GRASP_SPEED):
                k_lin = self.weight / (STRETCH_PER_WEIGHT * self.scale)
                spring = pymunk.DampedSpring(hb, self.box, (0, 0), self.box.world_to_local(hb.position),
                                             0.0, k_lin, 2.0 * math.sqrt(k_lin * BOX_MASS))
                k_rot = 20.0 * self.grip_torque
                rot = pymunk.DampedRotarySpring(hb, self.box, self.box.angle, k_rot,
                                                0.1 * k_rot)
                self.space.add(spring, rot)
                self.grips[k] = (spring, rot, stretch(hb, tuple(spring.anchor_a), self.box,
                                                      tuple(spring.anchor_b)),
                                 spring.stiffness, rot.stiffness, rot.rest_angle)

    def _check_grips(self) -> None:
        for k, g in enumerate(self.grips):
            if g is None:
                continue
            spring, rot, length, k_lin, k_rot, rest = g
            force = k_lin * length()
            torque = abs(k_rot * (angle(self.box) - rest))
            if force > self.grip_force or torque > self.grip_torque:
                self.space.remove(spring, rot)
                self.grips[k] = None
                self.spent[k] = True

    def box_pose(self) -> np.ndarray:
        """(x, y, theta) of the box in world coordinates."""
        x, y = position(self.box)
        return np.array([x, y, self.box.angle])

    def run(self, program: np.ndarray) -> np.ndarray:
        """Execute a whole program; returns the final box pose (world)."""
        self.reset()
        self.set_pose(program[0])
        for row in program:
            self.step(row)
        return self.box_pose()


class PushScene:
    """Top view of the table: one hand (a disc) pushes the box; table friction is a
    pivot and a gear joint to the static body with forces limited to mu m g."""

    def __init__(self, mu: float = 0.6):
        sp = self.space = pymunk.Space()
        sp.gravity = (0, 0)
        w = 0.15
        self.box = pymunk.Body(1.0, pymunk.moment_for_box(1.0, (w, w)))
        shape = pymunk.Poly.create_box(self.box, (w, w))
        shape.friction = 0.5
        sp.add(self.box, shape)
        fr = pymunk.PivotJoint(sp.static_body, self.box, (0, 0), (0, 0))
        fr.max_bias, fr.max_force = 0, mu * 1.0 * G
        rf = pymunk.GearJoint(sp.static_body, self.box, 0.0, 1.0)
        rf.max_bias, rf.max_force = 0, mu * 1.0 * G * 0.05
        sp.add(fr, rf)
        self.hand = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        hs = pymunk.Circle(self.hand, 0.02)
        hs.friction = 0.5
        sp.add(self.hand, hs)

    def run(self, hand_positions: np.ndarray) -> np.ndarray:
        """Move the hand through the positions (one per frame); returns the box's (dx, dy)."""
        self.hand.position = tuple(hand_positions[0])
        dt = 1.0 / (FPS * SUBSTEPS)
        for p in hand_positions[1:]:
            x, y = position(self.hand)
            set_velocity(self.hand, ((p[0] - x) * FPS, (p[1] - y) * FPS))
            advance(self.space, dt, SUBSTEPS)
        self.hand.velocity = (0, 0)
        advance(self.space, dt, 40)
        return np.array([self.box.position.x, self.box.position.y])
