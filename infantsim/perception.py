"""Perception from images, as in the paper's architecture (Fig. 2b): feature detectors
on the rendered stimuli. Nothing here receives the generator's parameters.

* `find_face`: a skin-colour detector (HSV thresholds, largest blob).
* `pose_likelihood`: a likelihood surface over head pan and tilt (Fig. 7b), from where
  the nose sits in the face, under the head model below, with Gaussian pixel noise.
* `eyes_open`: white sclera pixels in the eye band.
* `recognise_gesture`: colour classes in the mouth region, and a hand beside the face.
* `supramodal`: a gesture as (organ, transformation), the AIM representation that the
  learner's own proprioception also produces.

Head model (shared with the renderer in stimuli/faces.py): features on a unit sphere at
(azimuth, elevation, radius), turned by pan about the vertical axis, then by tilt.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import cv2
import numpy as np

GESTURES = ("neutral", "tongue_protrusion", "mouth_opening", "lip_protrusion", "finger_movement")
SUPRAMODAL = {"neutral": ("none", "rest"), "tongue_protrusion": ("tongue", "protrude"),
              "mouth_opening": ("mouth", "open"), "lip_protrusion": ("lips", "protrude"),
              "finger_movement": ("fingers", "sequence")}
# (azimuth, elevation) in radians, radius in head radii: the face sits on a sphere a
# little smaller than the head's outline, so no feature leaves the outline at +-60 deg pan
HEAD_FEATURES = {"nose": (0.0, -0.05, 0.8), "mouth": (0.0, -0.5, 0.8),
                 "left_eye": (-0.42, 0.22, 0.8), "right_eye": (0.42, 0.22, 0.8),
                 "left_brow": (-0.42, 0.42, 0.8), "right_brow": (0.42, 0.42, 0.8)}


def supramodal(gesture: str) -> tuple[str, str]:
    return SUPRAMODAL[gesture]


def project(pan: float, tilt: float, az: float, el: float, r: float = 1.0):
    """Image offset (dx right, dy up, in head radii) and depth z of a head feature."""
    x, y, z = r * math.sin(az) * math.cos(el), r * math.sin(el), r * math.cos(az) * math.cos(el)
    x, z = x * math.cos(pan) + z * math.sin(pan), -x * math.sin(pan) + z * math.cos(pan)
    y, z = y * math.cos(tilt) + z * math.sin(tilt), -y * math.sin(tilt) + z * math.cos(tilt)
    return x, y, z


@dataclass(frozen=True)
class Face:
    cx: float
    cy: float
    radius: float
    skin: tuple[float, float, float]     # median HSV of the skin
    mask: np.ndarray                     # the filled face disc
    hand: bool                           # a second skin blob beside the face


def _skin_mask(hsv: np.ndarray) -> np.ndarray:
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    return ((h >= 2) & (h <= 24) & (s >= 45) & (s <= 175) & (v >= 120)).astype(np.uint8)


def find_face(img: np.ndarray) -> Face | None:
    """The largest skin-coloured blob, its enclosing circle and median skin colour."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    mask = cv2.morphologyEx(_skin_mask(hsv), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    n, labels, stats, cents = cv2.connectedComponentsWithStats(mask)
    if n < 2:
        return None
    order = np.argsort(stats[1:, cv2.CC_STAT_AREA])[::-1] + 1
    main = order[0]
    blob = (labels == main).astype(np.uint8)
    # a band across the face (an occluder) splits its skin: the skin just above and below
    # the main blob, within the same columns, belongs to the same face
    bridged = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((17, 3), np.uint8))
    n2, labels2 = cv2.connectedComponents(bridged)
    if n2 > 1:
        ids = labels2[blob > 0]
        if ids.size:
            blob = (labels2 == np.bincount(ids).argmax()).astype(np.uint8) & (mask > 0).astype(np.uint8) | blob
    cnts, _ = cv2.findContours(blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    hull = cv2.convexHull(max(cnts, key=cv2.contourArea))
    (cx, cy), r = cv2.minEnclosingCircle(hull)
    disc = np.zeros(mask.shape, np.uint8)
    cv2.circle(disc, (int(round(cx)), int(round(cy))), int(round(r)), 1, -1)
    skin = tuple(float(np.median(hsv[..., c][blob > 0])) for c in range(3))
    hand = False        # a sizeable skin blob outside the face's circle: a hand
    for k in order[1:]:
        if stats[k, cv2.CC_STAT_AREA] < 0.04 * stats[main, cv2.CC_STAT_AREA]:
            break
        x, y = cents[k]
        hand = hand or math.hypot(x - cx, y - cy) > 1.15 * r
    return Face(cx, cy, r, skin, disc, bool(hand))


def find_nose(img: np.ndarray, face: Face):
    """Centroid of nose pixels, (x, y, area), or None: skin hue, darker than the skin (62%
    of its value)."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV).astype(float)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    sv = face.skin[2]
    inner = cv2.erode(face.mask, np.ones((7, 7), np.uint8))     # not the blurred rim
    m = ((np.abs(h - face.skin[0]) <= 6) & (v > 0.45 * sv) & (v < 0.78 * sv) & (s > 30)
         & (inner > 0)).astype(np.uint8)
    n, labels, stats, cents = cv2.connectedComponentsWithStats(m)
    if n < 2:
        return None
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))       # the nose is the largest patch
    if stats[k, cv2.CC_STAT_AREA] < 4:
        return None
    return float(cents[k][0]), float(cents[k][1]), int(stats[k, cv2.CC_STAT_AREA])


PAN_GRID = np.arange(-90.0, 90.5, 1.0)
TILT_GRID = np.arange(-45.0, 45.5, 1.0)


def _nose_surface(pans, tilts) -> tuple[np.ndarray, np.ndarray]:
    """Where the nose appears (x, y in face radii) at each (tilt, pan) of the grid."""
    if pans is PAN_GRID and tilts is TILT_GRID:
        return _default_nose_surface()
    az, el, r = HEAD_FEATURES["nose"]
    P, T = np.meshgrid(np.radians(pans), np.radians(tilts))
    x, y, z = r * math.sin(az) * math.cos(el), r * math.sin(el), r * math.cos(az) * math.cos(el)
    x1, z1 = x * np.cos(P) + z * np.sin(P), -x * np.sin(P) + z * np.cos(P)
    return x1, y * np.cos(T) + z1 * np.sin(T)


@functools.cache
def _default_nose_surface() -> tuple[np.ndarray, np.ndarray]:
    """The default grid's surface, computed once (read-only)."""
    out = _nose_surface(PAN_GRID.copy(), TILT_GRID.copy())
    for a in out:
        a.flags.writeable = False
    return out


def pose_likelihood(img: np.ndarray, face: Face | None = None, sigma_px: float = 1.0,
                    pans=PAN_GRID, tilts=TILT_GRID, jitter=(0.0, 0.0), nose=None):
    """Likelihood over (tilt, pan) of the nose position (Fig. 7b); None if no face/nose.

    sigma_px is the observer's positional noise; `jitter` (px) shifts the measured nose,
    for an observer whose reading of the face is itself noisy. `nose`, from `find_nose`,
    saves finding it again in the same image."""
    face = face or find_face(img)
    if face is None:
        return None
    nose = find_nose(img, face) if nose is None else nose
    if nose is None:
        return None
    ox = (nose[0] + jitter[0] - face.cx) / face.radius
    oy = -(nose[1] + jitter[1] - face.cy) / face.radius
    x1, y2 = _nose_surface(pans, tilts)
    s = sigma_px / face.radius
    ll = -((x1 - ox) ** 2 + (y2 - oy) ** 2) / (2 * s * s)
    L = np.exp(ll - ll.max())
    return L / L.sum()


def likelihood_at(L: np.ndarray, pan: float, tilt: float, pans=PAN_GRID, tilts=TILT_GRID) -> float:
    """The surface at one (pan, tilt), bilinearly interpolated."""
    x = np.interp(pan, pans, np.arange(len(pans)))
    y = np.interp(tilt, tilts, np.arange(len(tilts)))
    i0, j0 = int(min(y, len(tilts) - 2)), int(min(x, len(pans) - 2))
    fy, fx = y - i0, x - j0
    return float((1 - fy) * ((1 - fx) * L[i0, j0] + fx * L[i0, j0 + 1])
                 + fy * ((1 - fx) * L[i0 + 1, j0] + fx * L[i0 + 1, j0 + 1]))


def estimate_pose(L: np.ndarray, pans=PAN_GRID, tilts=TILT_GRID) -> tuple[float, float]:
    """The peak of the likelihood surface, refined by a parabola through its neighbours."""
    i, j = np.unravel_index(np.argmax(L), L.shape)
    def refine(a, b, c):
        d = a - 2 * b + c
        return 0.0 if d >= 0 else 0.5 * (a - c) / d
    lg = np.log(L + 1e-300)
    dj = refine(lg[i, j - 1], lg[i, j], lg[i, j + 1]) if 0 < j < L.shape[1] - 1 else 0.0
    di = refine(lg[i - 1, j], lg[i, j], lg[i + 1, j]) if 0 < i < L.shape[0] - 1 else 0.0
    step_p, step_t = pans[1] - pans[0], tilts[1] - tilts[0]
    return float(pans[j] + dj * step_p), float(tilts[i] + di * step_t)


def eyes_open(img: np.ndarray, face: Face) -> bool:
    """Open eyes show white sclera: bright, unsaturated pixels inside the face."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    white = (hsv[..., 1] < 45) & (hsv[..., 2] > 215) & (face.mask > 0)
    return int(white.sum()) >= max(4, int(0.004 * math.pi * face.radius ** 2))


EYE_CUES = ("open", "closed", "covered")


def eye_cue(img: np.ndarray, face: Face) -> str:
    """What the eyes show: open (sclera seen), covered (no sclera, and a dark unsaturated-
    to-blue cloth over the upper face, where the eyes are) or closed."""
    if eyes_open(img, face):
        return "open"
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    rows = np.arange(img.shape[0])[:, None]
    upper = (rows > face.cy - 0.8 * face.radius) & (rows < face.cy + 0.1 * face.radius)
    cloth = (hsv[..., 0] >= 95) & (hsv[..., 0] <= 130) & (hsv[..., 1] > 90) & (hsv[..., 2] < 130)
    area = int((cloth & upper & (face.mask > 0)).sum())
    return "covered" if area >= 0.03 * math.pi * face.radius ** 2 else "closed"


def recognise_gesture(img: np.ndarray, face: Face) -> str:
    """Which gesture the face shows, from colour classes in its lower half."""
    if face.hand:
        return "finger_movement"
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV).astype(float)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    lower = np.zeros_like(face.mask)
    y0 = int(face.cy)
    lower[y0:, :] = face.mask[y0:, :]
    area = math.pi * face.radius ** 2
    lower = lower | _below(face)
    inside = lower > 0
    # colour classes of the mouth region: dark open mouth, pink tongue, red pursed lips
    dark = (v < 90) & (s > 60) & (h > 150) & inside
    pink = ((h > 150) & (h < 175)) & (s > 60) & (s < 170) & (v > 200) & inside
    red = ((h > 172) | (h < 3)) & (s > 170) & (v > 150) & inside
    counts = {"mouth_opening": dark.sum() / area, "tongue_protrusion": pink.sum() / area,
              "lip_protrusion": red.sum() / area}
    best = max(counts, key=counts.get)
    return best if counts[best] > 0.004 else "neutral"


def _below(face: Face) -> np.ndarray:
    """A band just under the chin, where a protruded tongue can show."""
    m = np.zeros_like(face.mask)
    cv2.ellipse(m, (int(face.cx), int(face.cy + face.radius)), (int(face.radius * 0.6),
                int(face.radius * 0.3)), 0, 0, 360, 1, -1)
    return m


@dataclass(frozen=True)
class SeenObject:
    x: float
    y: float
    area: float
    hue: float


def find_objects(img: np.ndarray, below: int = 150) -> list[SeenObject]:
    """Saturated blobs on the table (image rows >= below), left to right."""
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    m = (hsv[..., 1] > 150) & (hsv[..., 2] > 120)
    m[:below] = False
    n, labels, stats, cents = cv2.connectedComponentsWithStats(m.astype(np.uint8))
    out = []
    for k in range(1, n):
        if stats[k, cv2.CC_STAT_AREA] >= 40:
            hue = float(np.median(hsv[..., 0][labels == k]))
            out.append(SeenObject(float(cents[k][0]), float(cents[k][1]), float(stats[k, cv2.CC_STAT_AREA]), hue))
    return sorted(out, key=lambda o: o.x)


# ---- the infant's visual acuity: the one function of age in the gaze paradigm --------
NEWBORN_CPD = 0.69          # Brown & Yamamoto (1986): acuity cards at 39-40 weeks' gestation
CPD_PER_MONTH = 0.47        # Gilmore et al. (2025): Teller Acuity Card studies pooled, binocular
ADULT_CPD = 30.0
VIEWING_DISTANCE_CM = 100.0   # ours: the adult sits across a table (Brooks & Meltzoff 2002)
FACE_RADIUS_CM = 9.0          # ours: an adult head's half-width


def acuity_cpd(age_months: float) -> float:
    """Grating acuity (cycles per degree) at an age after birth: linear growth from the
    newborn value at the pooled rate of Teller Acuity Card studies, up to adult acuity."""
    return min(ADULT_CPD, NEWBORN_CPD + CPD_PER_MONTH * max(0.0, float(age_months)))


def acuity_sigma_px(age_months: float, face_radius_px: float = 34.0) -> float:
    """The acuity limit as positional noise in our images: half a cycle at the infant's
    acuity (the finest detail it resolves), in pixels of a face of the given radius seen at
    VIEWING_DISTANCE_CM; at least 1 px (the renderer's own noise)."""
    deg_per_px = math.degrees(math.atan(FACE_RADIUS_CM / VIEWING_DISTANCE_CM)) / face_radius_px
    return max(1.0, 0.5 / acuity_cpd(age_months) / deg_per_px)
