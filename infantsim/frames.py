"""Coordinate frames O = {offset, rotation, scale} (the paper's O_v, O_h, O_r, section 4.3).

A frame maps an actor's local coordinates into the motion-capture world O_v:
world = offset + R(rotation) @ (scale * local). States observed in the instructor's frame
are taken back to local (actor-centric) coordinates with `to_local` and then into the
learner's frame, so both update the same models: the intermodal space of AIM.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Frame:
    offset: tuple[float, float] = (0.0, 0.0)
    rotation: float = 0.0                    # radians
    scale: tuple[float, float] = (1.0, 1.0)  # sigma_x, sigma_y

    def __post_init__(self):
        if not all(math.isfinite(s) and s > 0 for s in self.scale):
            raise ValueError(f"frame scales must be positive, got {self.scale}")

    def _r(self) -> np.ndarray:
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        return np.array([[c, -s], [s, c]])

    def to_world(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        return (p * np.asarray(self.scale)) @ self._r().T + np.asarray(self.offset)

    def to_local(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        return ((p - np.asarray(self.offset)) @ self._r()) / np.asarray(self.scale)

    def pose_to_local(self, pose) -> np.ndarray:
        """(x, y, theta) in the world -> the same pose in this frame's local coordinates."""
        x, y, th = pose
        lx, ly = self.to_local([x, y])
        return np.array([lx, ly, th - self.rotation])

    def pose_to_world(self, pose) -> np.ndarray:
        x, y, th = pose
        wx, wy = self.to_world([x, y])
        return np.array([wx, wy, th + self.rotation])

    def map_to(self, other: Frame, points) -> np.ndarray:
        """Points in this frame's local coordinates -> the other frame's local coordinates."""
        return other.to_local(self.to_world(points))


IDENTITY = Frame()
