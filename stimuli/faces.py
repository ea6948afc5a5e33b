"""Instructor faces and gaze scenes, drawn with opencv, deterministic from a seed.

A face is a head sphere of radius r pixels seen from the front, turned by `pan` (degrees,
positive = the face turns to the image's right) and `tilt` (positive = up). Its features
sit on the sphere at fixed azimuth/elevation (`infantsim.perception.HEAD_FEATURES`) and
are projected orthographically. Ranges: pan -60..60, tilt -30..30 degrees, radius 30..44 px,
skin hue 5..20 (opencv's 0..180 scale), saturation 60..150, value 140..230.

Gestures (Meltzoff & Moore 1977): neutral, tongue_protrusion, mouth_opening,
lip_protrusion, finger_movement (a hand beside the face, fingers extended in turn).

Occluders (Brooks & Meltzoff 2002, Exp. 2): a dark band around the head, over the eyes
(`blindfold`) or over the forehead, above the brows (`headband`); the same cloth, so
the two differ only in where it sits.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from infantsim.errors import InfantsimError
from infantsim.perception import GESTURES, HEAD_FEATURES, project

PAN_RANGE, TILT_RANGE = (-60.0, 60.0), (-30.0, 30.0)
RADIUS_RANGE = (30, 44)
FACE_SIZE = 160
COLOURS = {"red": 0, "yellow": 28, "green": 60, "blue": 110, "purple": 140}   # opencv hues
OCCLUDERS = ("none", "blindfold", "headband")
CLOTH = (70, 40, 25)                 # BGR: a dark navy cloth, neither skin nor sclera
# (elevation of the band's centre, half-height) in head radii on the face sphere
BAND = {"blindfold": (0.22, 0.16), "headband": (0.66, 0.13)}


@dataclass(frozen=True)
class FaceParams:
    pan: float = 0.0
    tilt: float = 0.0
    eyes_open: bool = True
    gesture: str = "neutral"
    radius: int = 38
    cx: int = FACE_SIZE // 2
    cy: int = FACE_SIZE // 2
    skin: tuple[int, int, int] = (12, 110, 190)      # HSV
    background: int = 120
    finger_phase: int = 0
    occluder: str = "none"

    def __post_init__(self):
        if not PAN_RANGE[0] <= self.pan <= PAN_RANGE[1]:
            raise InfantsimError(f"pan {self.pan:g} is outside {PAN_RANGE[0]:g}..{PAN_RANGE[1]:g} degrees; give a pan in that range")
        if not TILT_RANGE[0] <= self.tilt <= TILT_RANGE[1]:
            raise InfantsimError(f"tilt {self.tilt:g} is outside {TILT_RANGE[0]:g}..{TILT_RANGE[1]:g} degrees; give a tilt in that range")
        if self.gesture not in GESTURES:
            raise InfantsimError(f"unknown gesture {self.gesture!r}; use one of {', '.join(GESTURES)}")
        if self.occluder not in OCCLUDERS:
            raise InfantsimError(f"unknown occluder {self.occluder!r}; use one of {', '.join(OCCLUDERS)}")
        if not RADIUS_RANGE[0] <= self.radius <= RADIUS_RANGE[1]:
            raise InfantsimError(f"face radius {self.radius} is outside {RADIUS_RANGE[0]}..{RADIUS_RANGE[1]} px")

    def to_row(self) -> dict:
        d = asdict(self)
        d["skin"] = "/".join(str(v) for v in self.skin)
        return d


def sample_face(rng: np.random.Generator, **fixed) -> FaceParams:
    """Random face parameters (pose, eyes, gesture, skin, size, position), some fixed."""
    r = int(rng.integers(RADIUS_RANGE[0], RADIUS_RANGE[1] + 1))
    m = r + 14
    p = dict(pan=float(rng.uniform(*PAN_RANGE)), tilt=float(rng.uniform(*TILT_RANGE)),
             eyes_open=bool(rng.random() < 0.5), gesture=str(rng.choice(GESTURES)), radius=r,
             cx=int(rng.integers(m, FACE_SIZE - m + 1)), cy=int(rng.integers(m, FACE_SIZE - m + 1)),
             skin=(int(rng.integers(5, 21)), int(rng.integers(60, 151)), int(rng.integers(140, 231))),
             background=int(rng.integers(90, 171)), finger_phase=int(rng.integers(5)))
    p.update(fixed)
    return FaceParams(**p)


def _hsv(h, s, v) -> tuple[int, int, int]:
    px = cv2.cvtColor(np.uint8([[[h, s, v]]]), cv2.COLOR_HSV2BGR)[0, 0]
    return int(px[0]), int(px[1]), int(px[2])


def draw_face(img: np.ndarray, f: FaceParams, rng: np.random.Generator | None = None) -> None:
    """Draw the face into img (BGR) in place."""
    skin = _hsv(*f.skin)
    cv2.circle(img, (f.cx, f.cy), f.radius, skin, -1, cv2.LINE_AA)
    pan, tilt = math.radians(f.pan), math.radians(f.tilt)
    def at(name):
        az, el, rr = HEAD_FEATURES[name]
        dx, dy, z = project(pan, tilt, az, el, rr)
        return (int(round(f.cx + f.radius * dx)), int(round(f.cy - f.radius * dy))), z
    r = f.radius
    for side in ("left", "right"):
        (u, v), z = at(f"{side}_brow")
        if z > 0.15:
            cv2.ellipse(img, (u, v - 1), (max(2, int(r * 0.16 * z)), 2), 0, 180, 360, (30, 30, 40), 2)
        (u, v), z = at(f"{side}_eye")
        if z > 0.15:
            w = max(3, int(r * 0.17 * z))
            if f.eyes_open:
                cv2.ellipse(img, (u, v), (w, max(3, int(r * 0.11))), 0, 0, 360, (250, 250, 250), -1)
                cv2.circle(img, (u, v), max(1, int(r * 0.045)), (20, 20, 20), -1)
            else:
                cv2.line(img, (u - w, v), (u + w, v), (40, 40, 50), 2)
    if f.occluder != "none":
        _band(img, f, pan, tilt)
    (u, v), z = at("nose")
    nose = tuple(int(c * 0.62) for c in skin)
    cv2.ellipse(img, (u, v), (max(2, int(r * 0.09)), max(3, int(r * 0.12))), 0, 0, 360, nose, -1)
    (u, v), z = at("mouth")
    w = max(3, int(r * 0.25 * max(z, 0.3)))
    g = f.gesture
    if g == "mouth_opening":
        cv2.ellipse(img, (u, v), (int(w * 0.7), int(r * 0.22)), 0, 0, 360, (40, 20, 70), -1)
    elif g == "lip_protrusion":
        cv2.ellipse(img, (u, v), (int(w * 0.7), int(r * 0.17)), 0, 0, 360, (30, 30, 225), -1)
    else:
        cv2.line(img, (u - w, v), (u + w, v), (60, 40, 120), 2)
        if g == "tongue_protrusion":
            cv2.ellipse(img, (u, v + int(r * 0.15)), (int(w * 0.6), int(r * 0.2)), 0, 0, 360,
                        (190, 130, 255), -1)
    if g == "finger_movement":
        hx, hy = f.cx + int(r * 1.45) * (1 if f.cx < FACE_SIZE // 2 else -1), min(FACE_SIZE - 12, f.cy + r)
        cv2.ellipse(img, (hx, hy), (int(r * 0.3), int(r * 0.22)), 0, 0, 360, skin, -1)
        for k in range(5):
            length = int(r * (0.45 if k == f.finger_phase else 0.2))
            x = hx - int(r * 0.24) + k * int(r * 0.12)
            cv2.line(img, (x, hy), (x, hy - int(r * 0.2) - length), skin, max(2, int(r * 0.07)))


def _band(img: np.ndarray, f: FaceParams, pan: float, tilt: float) -> None:
    """A cloth band around the head at the occluder's height, clipped to the head's disc:
    the visible part of a ring of the sphere between two elevations."""
    el, half = BAND[f.occluder]
    pts = []
    for e, azs in ((el + half, np.linspace(-1.6, 1.6, 33)), (el - half, np.linspace(1.6, -1.6, 33))):
        for az in azs:
            dx, dy, z = project(pan, tilt, float(az), e, 0.8)
            if z > -0.05:
                pts.append((int(round(f.cx + f.radius * dx)), int(round(f.cy - f.radius * dy))))
    if len(pts) < 3:
        return
    band = np.zeros(img.shape[:2], np.uint8)
    cv2.fillPoly(band, [np.array(pts, np.int32)], 1)
    disc = np.zeros(img.shape[:2], np.uint8)
    cv2.circle(disc, (f.cx, f.cy), f.radius, 1, -1)
    img[(band & disc) > 0] = CLOTH


def render_face(f: FaceParams, rng: np.random.Generator) -> np.ndarray:
    """A FACE_SIZE x FACE_SIZE BGR image of the face, with pixel noise and a little blur."""
    img = np.full((FACE_SIZE, FACE_SIZE, 3), f.background, dtype=np.uint8)
    draw_face(img, f, rng)
    return _finish(img, rng)


def _finish(img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    img = cv2.GaussianBlur(img, (3, 3), 0.6)
    noise = rng.standard_normal(img.shape, dtype=np.float32)     # SD 4 grey levels
    noise *= 4.0
    noise += img
    return np.clip(noise, 0, 255, out=noise).astype(np.uint8)


# ---- gaze scenes -----------------------------------------------------------------------
SCENE_W, SCENE_H = 320, 220
SCENE_FACE_XY = (SCENE_W // 2, 70)      # where the instructor's face sits in a gaze scene
DEPTH = 220.0              # virtual distance (px) from the face to the objects' plane


@dataclass(frozen=True)
class SceneObject:
    x: int
    y: int
    size: int
    colour: str


def gaze_angles(face_xy, obj: SceneObject) -> tuple[float, float]:
    """Head pan and tilt (degrees) of a face at face_xy looking at obj."""
    pan = math.degrees(math.atan2(obj.x - face_xy[0], DEPTH))
    tilt = -math.degrees(math.atan2(obj.y - face_xy[1], DEPTH))
    return pan, tilt


def sample_objects(rng: np.random.Generator, n: int) -> list[SceneObject]:
    """n objects on the table, spread left to right, of random size and colour."""
    if not 2 <= n <= 5:
        raise InfantsimError(f"a gaze scene needs 2 to 5 objects, got {n}")
    xs = np.linspace(55, SCENE_W - 55, n) + rng.uniform(-12, 12, n)
    colours = list(COLOURS)
    return [SceneObject(int(x), int(rng.integers(170, 186)), int(rng.integers(10, 19)),
                        colours[int(rng.integers(len(colours)))]) for x in xs]


def render_scene(face: FaceParams, objects: list[SceneObject], rng: np.random.Generator) -> np.ndarray:
    """The instructor's face (top centre) above a table with objects."""
    img = np.full((SCENE_H, SCENE_W, 3), face.background, dtype=np.uint8)
    cv2.rectangle(img, (0, 150), (SCENE_W, SCENE_H), (135, 115, 95), -1)   # a bluish table, not skin-coloured
    draw_face(img, face, rng)
    for o in objects:
        cv2.circle(img, (o.x, o.y), o.size, _hsv(COLOURS[o.colour], 220, 220), -1, cv2.LINE_AA)
    return _finish(img, rng)
