"""Stepping a pymunk space many times at the cost of the physics, not of the wrapper.

`pymunk.Space.step` does per-call bookkeeping in Python (the mass check of new bodies,
queued adds and removes, post-step callbacks) that costs more than the C step itself for
our few-body scenes. Our scenes register no collision handlers or post-step callbacks,
so after one full `step` has flushed that bookkeeping, calling Chipmunk's `cpSpaceStep`
directly does exactly the same computation: the same bytes, about 3 times faster. The
same holds for reading a point: `position` and `world_point` return the floats that
`Body.position` and `Body.local_to_world` would, without building a Vec2d. `speed` and
`spin` return what `Body.velocity.length` and `Body.angular_velocity` would, and
`set_velocity` sets what `Body.velocity = v` would.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pymunk

try:                                    # pymunk's cffi binding; absent, use the public API
    from pymunk._chipmunk import lib as _lib
    _raw_step, _get_position, _to_world, _set_velocity, _get_angle = (
        _lib.cpSpaceStep, _lib.cpBodyGetPosition, _lib.cpBodyLocalToWorld, _lib.cpBodySetVelocity,
        _lib.cpBodyGetAngle)
    _get_velocity, _get_spin = _lib.cpBodyGetVelocity, _lib.cpBodyGetAngularVelocity
except (ImportError, AttributeError):   # pragma: no cover - another pymunk layout
    _raw_step = None


def position(body: pymunk.Body) -> tuple[float, float]:
    """`body.position` as a tuple."""
    if _raw_step is None:               # pragma: no cover
        return tuple(body.position)
    v = _get_position(body._body)
    return v.x, v.y


def speed(body: pymunk.Body) -> float:
    """`body.velocity.length`, computed as pymunk's `Vec2d.length` is."""
    if _raw_step is None:               # pragma: no cover
        return body.velocity.length
    v = _get_velocity(body._body)
    return math.sqrt(v.x**2 + v.y**2)


def spin(body: pymunk.Body) -> float:
    """`body.angular_velocity`."""
    return body.angular_velocity if _raw_step is None else _get_spin(body._body)


def set_velocity(body: pymunk.Body, v: tuple[float, float]) -> None:
    """`body.velocity = v` (pymunk's setter is this call behind two Python layers)."""
    if _raw_step is None:               # pragma: no cover
        body.velocity = v
    else:
        _set_velocity(body._body, v)


def world_point(body: pymunk.Body, local: tuple[float, float]) -> tuple[float, float]:
    """`body.local_to_world(local)` as a tuple."""
    if _raw_step is None:               # pragma: no cover
        return tuple(body.local_to_world(local))
    v = _to_world(body._body, local)
    return v.x, v.y


def angle(body: pymunk.Body) -> float:
    """`body.angle`."""
    return body.angle if _raw_step is None else _get_angle(body._body)


def stretch(a: pymunk.Body, anchor_a: tuple[float, float] | None,
            b: pymunk.Body, anchor_b: tuple[float, float]) -> Callable[[], float]:
    """A function returning the distance between a point fixed on `a` (its position when
    `anchor_a` is None) and one fixed on `b`, now: `distance(world_point(a, anchor_a),
    world_point(b, anchor_b))` without its calls, for checks run after every step."""
    if _raw_step is None:               # pragma: no cover
        pa = (lambda: position(a)) if anchor_a is None else (lambda: world_point(a, anchor_a))
        return lambda: distance(pa(), world_point(b, anchor_b))
    ra, rb, sqrt = a._body, b._body, math.sqrt
    if anchor_a is None:
        def f() -> float:
            p, q = _get_position(ra), _to_world(rb, anchor_b)
            return sqrt((p.x - q.x) ** 2 + (p.y - q.y) ** 2)
    else:
        def f() -> float:
            p, q = _to_world(ra, anchor_a), _to_world(rb, anchor_b)
            return sqrt((p.x - q.x) ** 2 + (p.y - q.y) ** 2)
    return f


def distance(p: tuple[float, float], q: tuple[float, float]) -> float:
    """|p - q|, computed as pymunk's `(p - q).length` is."""
    return math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2)


def _queued(space: pymunk.Space) -> bool:
    return bool(getattr(space, "_add_later", None) or getattr(space, "_remove_later", None)
                or getattr(space, "_post_step_callbacks", None)
                or getattr(space, "_bodies_to_check", None))


def advance(space: pymunk.Space, dt: float, n: int,
            after: Callable[[], None] | None = None) -> None:
    """`n` steps of `dt`, calling `after()` (if given) after each, as
    `for _ in range(n): space.step(dt); after()` would. `after` may remove things from
    the space (removal outside a step is immediate), not add bodies."""
    if n <= 0:
        return
    raw = getattr(space, "_space", None) if _raw_step is not None else None
    if raw is None or _queued(space):
        space.step(dt)                  # flushes the bookkeeping
        if after is not None:
            after()
        n -= 1
        if raw is None:
            for _ in range(n):
                space.step(dt)
                if after is not None:
                    after()
            return
    if after is None:
        for _ in range(n):
            _raw_step(raw, dt)
    else:
        for _ in range(n):
            _raw_step(raw, dt)
            after()
