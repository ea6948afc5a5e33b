"""Gaze following (Brooks & Meltzoff 2002, 2005): one simulated infant, 4 trials.

On each trial the instructor turns to the target, one of `n_objects` objects, with her
eyes open or closed (the condition). The infant reads everything from the image:
1. the face (skin detector) and a likelihood over head pan and tilt (Fig. 7b), with its
   age's visual acuity (`stages.visual_acuity_px`) as noise on where it sees the nose;
2. the objects on the table (saturated blobs) and the pan/tilt that would point at each;
3. the head cue: the surface's value at each object's direction, used if the infant can
   follow a head turn, and, if it can use the eyes (from about 10 months, the capability
   timeline), only when it sees the eyes open;
4. a prior over objects: bottom-up salience (blob area) times a prior over object
   features (colour x size bins) that it learns for this instructor across trials (a
   SparseHistogram, updated with the features of the object it took the instructor to be
   looking at).
It looks at the MAP object; its first look is scored +1 (target) or -1.
"""

from __future__ import annotations

import math

import numpy as np

from infantsim.histogram import SparseHistogram
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.perception import (estimate_pose, eyes_open, find_face, find_objects,
                                  likelihood_at, pose_likelihood)
from infantsim.protocol import (Design, Measure, Paradigm, Pattern, Published, Setting,
                                Subject, SubjectResult, parse_int)
from infantsim.stages import visual_acuity_px
from stimuli.faces import DEPTH

from .env import GazeFollowingEnv

NAME = "gaze_following"
HUE_BINS, SIZE_BINS = 6, 3
N_FEATURES = HUE_BINS * SIZE_BINS

SETTINGS = {
    "trials": Setting(4, parse_int(1, 100), "trials per infant"),
    "n_objects": Setting(2, parse_int(2, 5), "objects on the table"),
}

MEASURES = (
    Measure("looking_score", "sum over trials of +1 (first look to the target) or -1"),
    Measure("prop_correct", "share of trials whose first look goes to the target"),
    Measure("pose_error_deg", "median head-pose estimation error (degrees, larger of pan and tilt)"),
)

B02 = "Brooks & Meltzoff (2002)"
B05 = "Brooks & Meltzoff (2005)"
DESIGN = Design(
    measures=MEASURES,
    study="Brooks & Meltzoff (2002, 2005): gaze following with eyes open or closed",
    published=(
        Published("prop_correct", 0.90, "S", condition="eyes_open", source=f"{B02} (press figure)",
                  age_range=(12.0, 18.0)),
        Published("prop_correct", 0.46, "S", condition="eyes_closed", source=f"{B02} (press figure)",
                  age_range=(12.0, 18.0)),
    ),
    patterns=(
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "none", {"age_months": 9.0},
                f"{B05}: 9-month-olds follow the head turn whether the eyes are open or not", "E"),
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 10.0},
                f"{B05}: 10-month-olds follow more with eyes open", "E"),
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 11.0},
                f"{B05}: 11-month-olds follow more with eyes open", "E"),
        Pattern("prop_correct", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 12.0},
                f"{B02}: eyes open 90% vs closed 46% correct (12-18 months)", "S"),
    ),
)


def object_direction(face, obj) -> tuple[float, float]:
    """Pan and tilt (degrees) from the seen face to a seen object (objects lie DEPTH px away)."""
    return (math.degrees(math.atan2(obj.x - face.cx, DEPTH)),
            -math.degrees(math.atan2(obj.y - face.cy, DEPTH)))


def feature(obj) -> int:
    """An object's (colour, size) feature as seen: hue bin x area bin."""
    size = min(SIZE_BINS - 1, int((math.sqrt(obj.area / math.pi) - 9.0) / 3.5))
    return (int(obj.hue / 180.0 * HUE_BINS) % HUE_BINS) * SIZE_BINS + max(0, size)


def perceive_and_look(img, learner: Learner, colour_prior: SparseHistogram, rng):
    """One first look from one image; returns (look, head cue used, pose estimate, objects)."""
    face = find_face(img)
    objects = find_objects(img)
    if face is None or not objects:
        return int(rng.integers(max(1, len(objects)))), False, None, objects
    sigma = visual_acuity_px(learner.age_months)
    L = pose_likelihood(img, face, sigma_px=sigma, jitter=tuple(rng.normal(0.0, sigma, 2)))
    exact = pose_likelihood(img, face)
    pose = estimate_pose(exact) if exact is not None else None
    use_head = (L is not None and learner.can("head_following")
                and (not learner.can("eye_cue") or eyes_open(img, face)))
    area = np.array([o.area for o in objects])
    post = area / area.sum()
    post = post * np.array([colour_prior.prob(0, feature(o)) for o in objects])
    head = None
    if use_head:
        head = np.array([likelihood_at(L, *object_direction(face, o)) for o in objects]) + 1e-300
        post = post * head
    look = int(np.argmax(post))
    if head is not None:                       # learn what this instructor attends to
        colour_prior.add(0, feature(objects[int(np.argmax(head))]))
    return look, use_head, pose, objects


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    env = GazeFollowingEnv(n_objects=p["n_objects"])
    learner = Learner(1, 1, 1, TabularForwardModel(1, 1), subject.stage, age_months=subject.age_months)
    colour_prior = SparseHistogram(N_FEATURES, alpha=1.0)
    eyes = p["eyes_open"]
    targets = [(subject.subject + k) % p["n_objects"] for k in range(p["trials"])]   # counterbalanced
    face = None
    trials, score, errors = [], 0, []
    for k, target in enumerate(targets):
        obs, _ = env.reset(seed=int(rng.integers(2**63)), options={"eyes_open": eyes, "face": face})
        face = env.base_face                      # the same instructor on every trial
        obs, *_ = env.step({"instructor": target})
        look, used, pose, objects = perceive_and_look(obs["learner"], learner, colour_prior, rng)
        # map the look (an index into the objects it saw, left to right) onto the scene's
        order = np.argsort([o.x for o in env.objects])
        scene_look = int(order[look]) if look < len(order) else -1
        env.step({"learner": max(scene_look, 0)})
        hit = scene_look == target
        score += 1 if hit else -1
        if pose is not None:
            errors.append(max(abs(pose[0] - env.face.pan), abs(pose[1] - env.face.tilt)))
        trials.append({"trial": k + 1, "target": target + 1, "look": scene_look + 1, "correct": hit,
                       "head_cue_used": used, "objects_seen": len(objects),
                       "pan_true": env.face.pan, "pan_estimated": pose[0] if pose else np.nan})
    return SubjectResult({"looking_score": float(score), "prop_correct": float(np.mean([t["correct"] for t in trials])),
                          "pose_error_deg": float(np.median(errors)) if errors else np.nan}, trials)



PARADIGM = Paradigm(
    name=NAME,
    title="Gaze following: the first look after an eyes-open or eyes-closed head turn",
    reference="Brooks & Meltzoff (2002, 2005); Shon et al. (2007), section 4.2, Fig. 7",
    env_id="infantsim/gaze_following-v0",
    conditions={"eyes_open": {"eyes_open": True}, "eyes_closed": {"eyes_open": False}},
    default_conditions=("eyes_open", "eyes_closed"),
    default_ages=(9.0, 10.0, 11.0, 12.0, 14.0, 18.0),
    default_n=32,
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    age_range=(6.0, 24.0),
    replicate="paradigms.gaze_following.replicate:replicate",
    demo="paradigms.gaze_following.replicate:demo",
)
