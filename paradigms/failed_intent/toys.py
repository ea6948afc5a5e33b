"""The five toys of Meltzoff (1995) in pymunk, each with its target act and a detector
that scores the act from the physics state.

Side view with gravity, metres; the table top is y = 0. A hand (a kinematic disc) moves
through keyframes and can grip a toy part with a spring whose force is limited by the
actor's grip strength: a grip that is too weak slips off.

| toy | target act | detector |
| --- | --- | --- |
| dumbbell | pull the two halves apart | the halves end more than 0.10 m apart |
| box | push the recessed button with a stick | the button goes down more than 1.5 cm |
| prong | hang the loop on the prong | the loop rests above 0.15 m, on the prong |
| cylinder | drop the beads into the cylinder | every bead ends inside the cylinder |
| square | place the square over the post | the square ends around the post, on the table |
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk

from infantsim.physics import advance, distance, position, set_velocity, stretch
from infantsim.physics import speed as body_speed, spin as body_spin

G = 9.81
FPS, SUBSTEPS = 40, 6
DT = 1.0 / (FPS * SUBSTEPS)       # s, one physics step
TOYS = ("dumbbell", "box", "prong", "cylinder", "square")
# familiarisation toys, never the test toys: a block to put on a platform, a block to drop
# into a cup; their geometry is drawn anew for every episode (`FamiliarToy`)
FAMILIAR = ("platform", "cup")
# the part an act moves, and where that part is when the act is done (m)
PART = {"dumbbell": "right", "box": "button", "prong": "loop", "cylinder": "bead0",
        "square": "square", "platform": "block", "cup": "block"}
PART_SITE = {"dumbbell": (0.2, 0.02), "box": (0.0, 0.065), "prong": (0.07, 0.2),
             "cylinder": (0.1, 0.02), "square": (0.1, 0.0075)}


@dataclass(frozen=True)
class FamiliarToy:
    """A familiarisation toy: a block at `block_x` on the table and a site at
    (`site_x`, `site_y`): the top of a platform, or the floor of a cup."""

    kind: str
    block_x: float
    site_x: float
    site_y: float

    @classmethod
    def draw(cls, kind: str, rng) -> FamiliarToy:
        return cls(kind, float(rng.uniform(-0.22, -0.12)), float(rng.uniform(0.06, 0.2)),
                   float(rng.uniform(0.03, 0.12)) if kind == "platform" else 0.0)


@dataclass(frozen=True)
class Keyframe:
    t: float                  # seconds from the start
    x: float
    y: float
    grip: bool                # hold a grip from this keyframe on


class Scene:
    """A table, one toy, one hand. `run(keyframes, grip_force)` plays a motor program."""

    def __init__(self, toy: str | FamiliarToy, size: float = 1.0):
        self.familiar = toy if isinstance(toy, FamiliarToy) else None
        if self.familiar is not None:
            toy = self.familiar.kind
        elif toy not in TOYS:
            raise ValueError(f"unknown toy {toy!r}")
        self.toy, self.size = toy, size
        sp = self.space = pymunk.Space()
        sp.gravity = (0, -G)
        table = pymunk.Segment(sp.static_body, (-1, 0), (1, 0), 0.005)
        table.friction = 0.9
        sp.add(table)
        self.hand = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.hand.position = (-0.25, 0.3)
        tip = pymunk.Circle(self.hand, 0.006)          # the stick's tip; a hand only grips
        tip.friction = 0.5
        tip.sensor = toy != "box"
        sp.add(self.hand, tip)
        self.grip = None
        self.parts: dict[str, pymunk.Body] = {}
        self.joints: dict[str, pymunk.Constraint] = {}
        self.record = {"button_depth": 0.0}
        self._join, self.frames = None, 0          # frames: control frames simulated
        getattr(self, f"_build_{toy}")()
        self.part_site = PART_SITE.get(toy, getattr(self, "goal_site", None))

    # ---- toys -------------------------------------------------------------------------
    def _box(self, body, w, h, offset=(0, 0), friction=0.8):
        s = pymunk.Poly.create_box(body, (w, h))
        if offset != (0, 0):
            s = pymunk.Poly(body, [(x + offset[0], y + offset[1]) for x, y in s.get_vertices()])
        s.friction = friction
        self.space.add(s)
        return s

    def _dynamic(self, name, mass, w, h, pos):
        b = pymunk.Body(mass, pymunk.moment_for_box(mass, (w, h)))
        b.position = pos
        self.space.add(b)
        self._box(b, w, h)
        self.parts[name] = b
        return b

    def _build_dumbbell(self):
        left = self._dynamic("left", 0.2, 0.05, 0.04, (-0.03, 0.02))
        right = self._dynamic("right", 0.2, 0.05, 0.04, (0.03, 0.02))
        hold = pymunk.PivotJoint(self.space.static_body, left, (-0.03, 0.02))   # the other hand holds it
        self.space.add(hold, pymunk.GearJoint(self.space.static_body, left, 0.0, 1.0))
        # the halves snap together: a stiff spring that lets go above 6 N
        join = pymunk.DampedSpring(left, right, (0.025, 0.0), (-0.025, 0.0), 0.0, 2000.0, 5.0)
        self.space.add(join)
        self.joints.update(join=join)
        self._join = (join, stretch(left, tuple(join.anchor_a), right, tuple(join.anchor_b)),
                      join.stiffness)
        self.break_force = 6.0
        self.goal_site = (0.2, 0.02)

    def _build_box(self):
        s = self.space.static_body
        for x0, x1 in ((-0.12, -0.015), (0.015, 0.12)):            # the box, with a recess
            seg = pymunk.Poly(s, [(x0, 0), (x1, 0), (x1, 0.1), (x0, 0.1)])
            seg.friction = 0.8
            self.space.add(seg)
        floor = pymunk.Poly(s, [(-0.015, 0), (0.015, 0), (0.015, 0.04), (-0.015, 0.04)])
        self.space.add(floor)
        button = self._dynamic("button", 0.05, 0.022, 0.02, (0.0, 0.085))
        groove = pymunk.GrooveJoint(s, button, (0.0, 0.05), (0.0, 0.09), (0, 0))
        spring = pymunk.DampedSpring(s, button, (0.0, 0.12), (0, 0), 0.035, 60.0, 1.0)
        self.space.add(groove, spring, pymunk.GearJoint(s, button, 0.0, 1.0))
        self.rest_button = 0.085
        self.goal_site = (0.0, 0.09)

    def _build_prong(self):
        s = self.space.static_body
        for a, b in (((0.12, 0.0), (0.12, 0.2)), ((0.12, 0.2), (0.03, 0.2)), ((0.03, 0.2), (0.03, 0.215))):
            seg = pymunk.Segment(s, a, b, 0.004)
            seg.friction = 0.9
            self.space.add(seg)
        loop = pymunk.Body(0.05, pymunk.moment_for_box(0.05, (0.036, 0.03)))
        loop.position = (-0.15, 0.02)
        self.space.add(loop)
        for a, b in (((-0.018, 0.015), (0.018, 0.015)), ((-0.018, 0.015), (-0.018, -0.015)),
                     ((0.018, 0.015), (0.018, -0.015))):
            seg = pymunk.Segment(loop, a, b, 0.003)
            seg.friction = 0.9
            self.space.add(seg)
        self.parts["loop"] = loop
        self.goal_site = (0.07, 0.2)

    def _build_cylinder(self):
        s = self.space.static_body
        for a, b in (((0.07, 0.0), (0.07, 0.07)), ((0.13, 0.0), (0.13, 0.07))):
            seg = pymunk.Segment(s, a, b, 0.004)
            seg.friction = 0.5
            self.space.add(seg)
        prev = None
        for k in range(3):
            b = pymunk.Body(0.01, pymunk.moment_for_circle(0.01, 0, 0.008))
            b.position = (-0.15 + 0.018 * k, 0.008)
            c = pymunk.Circle(b, 0.008)
            c.friction = 0.6
            self.space.add(b, c)
            if prev is not None:
                self.space.add(pymunk.SlideJoint(prev, b, (0, 0), (0, 0), 0.0, 0.02))
            self.parts[f"bead{k}"] = b
            prev = b
        self.goal_site = (0.1, 0.1)

    def _build_square(self):
        s = self.space.static_body
        post = pymunk.Segment(s, (0.1, 0.0), (0.1, 0.06), 0.004)
        post.friction = 0.3
        self.space.add(post)
        sq = pymunk.Body(0.1, pymunk.moment_for_box(0.1, (0.06, 0.015)))
        sq.position = (-0.15, 0.0075)
        self.space.add(sq)
        for dx in (-0.02, 0.02):                          # two bars, a hole between them
            self._box(sq, 0.02, 0.015, (dx, 0.0), friction=0.3)
        self.parts["square"] = sq
        self.goal_site = (0.1, 0.08)

    def _build_platform(self):
        f = self.familiar
        top = f.site_y
        plat = pymunk.Poly(self.space.static_body, [(f.site_x - 0.04, 0), (f.site_x + 0.04, 0),
                                                    (f.site_x + 0.04, top), (f.site_x - 0.04, top)])
        plat.friction = 0.9
        self.space.add(plat)
        self._dynamic("block", 0.1, 0.03, 0.03, (f.block_x, 0.015))
        self.goal_site = (f.site_x, top + 0.015)

    def _build_cup(self):
        f = self.familiar
        for x in (f.site_x - 0.035, f.site_x + 0.035):
            seg = pymunk.Segment(self.space.static_body, (x, 0.0), (x, 0.07), 0.004)
            seg.friction = 0.5
            self.space.add(seg)
        self._dynamic("block", 0.1, 0.03, 0.03, (f.block_x, 0.015))
        self.goal_site = (f.site_x, 0.015)

    # ---- the hand -----------------------------------------------------------------------
    def grip_point(self) -> tuple[str, tuple[float, float]]:
        """The part a hand grips and where (the stick needs no grip)."""
        if self.familiar is not None:
            return "block", (self.familiar.block_x, 0.015)
        return {"dumbbell": ("right", (0.045, 0.02)), "box": ("", (0.0, 0.0)),
                "prong": ("loop", (-0.15, 0.035)), "cylinder": ("bead0", (-0.15, 0.008)),
                "square": ("square", (-0.15, 0.0075))}[self.toy]

    def _try_grip(self, force: float) -> None:
        if self.grip is not None:
            return
        name, _ = self.grip_point()
        if not name:
            return
        body = self.parts[name]
        if distance(position(body), position(self.hand)) > 0.03:
            return
        k = 400.0
        anchor = body.world_to_local(self.hand.position)
        spring = pymunk.DampedSpring(self.hand, body, (0, 0), anchor, 0.0, k, 0.5)
        self.space.add(spring)
        self.grip = (spring, force, stretch(self.hand, None, body, tuple(spring.anchor_b)), k)

    def _release(self) -> None:
        if self.grip is not None:
            self.space.remove(self.grip[0])
            self.grip = None

    def _check(self) -> None:
        """After every physics step: a grip too weak slips, the dumbbell's halves come
        apart above their break force, the box's button records its depth."""
        if self.grip is not None:
            _, force, length, k = self.grip
            if k * length() > force:
                self._release()                            # the hand slips off
        if self._join is not None:
            j, length, k = self._join
            if k * length() > self.break_force:
                self.space.remove(j)
                del self.joints["join"]
                self._join = None
        if self.toy == "box":
            depth = self.rest_button - position(self.parts["button"])[1]
            self.record["button_depth"] = max(self.record["button_depth"], depth)

    def _checks(self):
        """`_check`, or None when it has nothing to do (no grip, no joint, no button)."""
        if self._join is None and self.toy != "box":
            if self.grip is None:
                return None
            grip = self.grip                # a grip alone, the common case: its test only
            _, force, length, k = grip

            def slip() -> None:
                if self.grip is grip and k * length() > force:
                    self._release()
            return slip
        return self._check

    def step_frame(self, target, grip: bool, grip_force: float) -> None:
        """One control frame (1/FPS s): move the hand towards target, grip or let go."""
        if grip:
            self._try_grip(grip_force)
        else:
            self._release()
        x, y = position(self.hand)
        set_velocity(self.hand, ((target[0] - x) * FPS, (target[1] - y) * FPS))
        advance(self.space, DT, SUBSTEPS, self._checks())
        self.frames += 1

    def hand_path(self, keyframes: list[Keyframe]):
        """(frame targets, grips) of a motor program, one per control frame."""
        kf = sorted(keyframes, key=lambda k: k.t)
        ts, xs, ys = [k.t for k in kf], [k.x for k in kf], [k.y for k in kf]
        t = np.array([(i + 1) / FPS for i in range(int(kf[-1].t * FPS))])   # vectorised
        j = np.maximum(0, np.searchsorted(ts, t, side="right") - 1)
        x, y = np.interp(t, ts, xs).tolist(), np.interp(t, ts, ys).tolist()
        return [((a, b), kf[k].grip) for a, b, k in zip(x, y, j.tolist())]

    def run(self, keyframes: list[Keyframe], grip_force: float, settle: float = 1.0) -> list:
        """Play the motor program, then let things settle; returns the hand's positions.
        `self.seen` holds, per control frame, (hand x, y, moved part x, y, held)."""
        self.hand.position = (keyframes[0].x, keyframes[0].y)
        seen, self.seen = [], []
        for target, grip in self.hand_path(keyframes):
            self.step_frame(target, grip, grip_force)
            view = self.view()
            seen.append(view[:2])
            self.seen.append(view)
        self._release()
        self.hand.velocity = (0, 0)
        self.hand.position = (-0.3, 0.35)
        for _ in range(int(settle * FPS)):       # until still (it then stays so), at most `settle`
            if self.at_rest():
                break
            advance(self.space, DT, SUBSTEPS, self._checks())
        return seen

    def at_rest(self, speed: float = 1e-4) -> bool:
        """Nothing holds or pulls a part and every part is still (below `speed` m/s, or
        rad/s): left alone, the scene stays as it is."""
        if self.grip is not None or self._join is not None or not self.frames:
            return False                # (a new scene must first settle under gravity)
        return all(body_speed(b) < speed and abs(body_spin(b)) < speed for b in self.parts.values())

    # ---- the detector -------------------------------------------------------------------
    def target_act(self) -> bool:
        """Whether the target act happened, read from the physics state."""
        p = self.parts
        if self.toy == "dumbbell":
            return distance(position(p["right"]), position(p["left"])) > 0.10
        if self.toy == "box":
            return self.record["button_depth"] > 0.015
        if self.toy == "prong":
            x, y = position(p["loop"])
            return y > 0.15 and 0.03 < x < 0.12 and body_speed(p["loop"]) < 0.05
        if self.toy == "cylinder":
            return all(0.07 < x < 0.13 and y < 0.07
                       for x, y in (position(b) for k, b in p.items() if k.startswith("bead")))
        if self.familiar is not None:
            (x, y), (sx, sy) = position(p["block"]), self.goal_site
            wide = 0.04 if self.toy == "platform" else 0.03
            return abs(x - sx) < wide and abs(y - sy) < 0.01 and body_speed(p["block"]) < 0.05
        x, y = position(p["square"])
        return abs(x - 0.1) < 0.012 and y < 0.02

    def view(self) -> tuple:
        """What an onlooker sees of the scene: (hand x, y, the moved part's x, y, whether
        the hand holds it); the box's button counts as held while the hand is on it."""
        return (*position(self.hand), *position(self.parts[PART[self.toy]]),
                self.grip is not None or self.toy == "box")

    def state(self) -> np.ndarray:
        """Positions of every toy part and the hand (for observations)."""
        parts = [b.position for _, b in sorted(self.parts.items())][:3]
        while len(parts) < 3:
            parts.append(pymunk.Vec2d(0, 0))
        return np.array([c for v in parts for c in (v.x, v.y)] + [self.hand.position.x, self.hand.position.y])
