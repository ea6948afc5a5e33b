"""Neonatal facial imitation, Meltzoff & Moore's within-subject design.

Each simulated neonate sees the four gestures (tongue protrusion, mouth opening, lip
protrusion, sequential finger movement) in counterbalanced order (a Latin square over
subjects). Each gesture is modelled for `model_steps` steps and followed by a response
period of `response_steps` steps with a neutral face. A simulated coder, blind to the
modelled gesture, scores the frequency of each gesture the neonate makes.

The neonate first babbles with its face (`babbling_steps` random commands, prenatal and
early): its forward model P(s'|s,a) maps motor commands to face configurations.

Responses, step by step: with probability `base_rate` a spontaneous gesture (a random
command); otherwise, aroused by the model, with probability `attempt_rate` an attempt.
* condition `aim` (AIM): the learner recognises the modelled gesture in the images, maps
  it into the supramodal space (organ x transformation) and picks the command that best
  reaches it, by Eq. 5: argmax_a P(target | s, a) P(a | s). Its proprioception reports the
  gesture its face made, in the same space; the transition updates its forward model, so
  a wrong command is corrected on the next attempt.
* condition `no_matching`: no supramodal mapping. Arousal alone raises the rate of
  random gestures (the account behind Oostenbroek et al. 2016).

The coder (ours): scores a gesture with probability `coder_detection` (0.9) and labels it
right with probability `coder_accuracy` (0.85, else another gesture); it adds false
alarms at `coder_false_alarms` (0.01) per step.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.perception import GESTURES, find_face, recognise_gesture, supramodal
from infantsim.protocol import (Curve, Design, Measure, MetaAnalysis, Paradigm, Published,
                                Setting, Subject, SubjectResult, parse_float, parse_int)

from .env import FacialImitationEnv

NAME = "facial_imitation"
MODELLED = GESTURES[1:]                       # the four gestures Meltzoff & Moore modelled
CODES = {"tongue_protrusion": "tp", "mouth_opening": "mo", "lip_protrusion": "lp",
         "finger_movement": "fm"}
SPACE = [supramodal(g) for g in GESTURES]     # supramodal states, indexed like GESTURES

SETTINGS = {
    "babbling_steps": Setting(6, parse_int(0), "face babbling commands before testing"),
    "model_steps": Setting(6, parse_int(1), "steps each gesture is modelled"),
    "response_steps": Setting(20, parse_int(1), "steps of each response period"),
    "attempt_rate": Setting(0.3, parse_float(0.0, 1.0), "P(gesture attempt) per response step"),
    "base_rate": Setting(0.05, parse_float(0.0, 1.0), "P(spontaneous gesture) per step"),
    "motor_precision": Setting(0.6, parse_float(0.0, 1.0), "P(a command makes its own gesture)"),
    "coder_detection": Setting(0.9, parse_float(0.0, 1.0), "P(the coder scores a gesture)"),
    "coder_accuracy": Setting(0.85, parse_float(0.0, 1.0), "P(the coder labels it right)"),
    "coder_false_alarms": Setting(0.01, parse_float(0.0, 1.0), "coder false alarms per step"),
}

MEASURES = tuple(
    [Measure(f"freq_{CODES[g]}_after_{CODES[m]}", f"coded frequency of {g} after the {m} model")
     for m in MODELLED for g in MODELLED]
    + [Measure(f"contrast_{CODES[g]}", f"{g}: frequency after its own model minus the mean "
               "after the other models (within subject)", "contrast") for g in MODELLED]
    + [Measure("matching_contrast", "mean of the four matching contrasts", "contrast")])

DESIGN = Design(
    measures=MEASURES,
    study="Meltzoff & Moore (1977, 1983): neonatal imitation, within subjects",
    published=(
        Published("matching_contrast", "d = 1.3 to 6.1 (Exp 1 n = 6, Exp 2 n = 12)", "E",
                  source="Meltzoff & Moore (1977), MetaLab"),
        Published("matching_contrast", "d = 0.71 and 1.05 (N = 40 newborns)", "E",
                  source="Meltzoff & Moore (1983)"),
        Published("matching_contrast", "mean d about 0.06-0.12 (no reliable imitation)", "E",
                  source="Oostenbroek et al. (2016), MetaLab"),
        Published("matching_contrast", 0.68, "E", source="Davis et al. (2021) pooled d [0.39, 0.96]"),
    ),
    curves=(Curve("attempt", "attempt", "matched"),),
    meta=MetaAnalysis("neonatal_imitation", "matching_contrast",
                      "MetaLab neonatal imitation (Davis et al. 2021), 336 effect sizes", "study_ID"),
)


class Coder:
    """A blind coder with documented reliability noise."""

    def __init__(self, p: dict, rng: np.random.Generator):
        self.p, self.rng = p, rng

    def score(self, produced: list[int]) -> Counter:
        """Coded counts per gesture index (1..4) from the face states of one period."""
        p, rng, counts = self.p, self.rng, Counter()
        for g in produced:
            if g and rng.random() < p["coder_detection"]:
                if rng.random() >= p["coder_accuracy"]:
                    g = [x for x in range(1, len(GESTURES)) if x != g][int(rng.integers(3))]
                counts[g] += 1
            if rng.random() < p["coder_false_alarms"]:
                counts[int(rng.integers(1, len(GESTURES)))] += 1
        return counts


def perceive_model(images) -> int:
    """The modelled gesture as seen: the most frequent recognised gesture over frames."""
    seen = Counter()
    for img in images:
        face = find_face(img)
        if face is not None:
            seen[recognise_gesture(img, face)] += 1
    if not seen:
        return 0
    g = seen.most_common(1)[0][0]
    return GESTURES.index(g)


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    n = len(GESTURES)
    env = FacialImitationEnv(motor_precision=p["motor_precision"], max_cycles=10**9)
    learner = Learner(n, n, 1, TabularForwardModel(n, n, alpha=0.5), subject.stage)
    obs, _ = env.reset(seed=int(rng.integers(2**63)))
    for _ in range(p["babbling_steps"]):                 # the face babbles: s = neutral
        a = int(rng.integers(1, n))
        obs, *_ = env.step({"learner": a})
        learner.learn_forward([0], [a], [int(obs["learner"]["proprioception"])])
    coder = Coder(p, rng)
    order = [MODELLED[(subject.subject + k) % 4] for k in range(4)]   # Latin square
    freq, trials = {}, []
    for period, model in enumerate(order):
        images = []
        for _ in range(p["model_steps"]):
            obs, *_ = env.step({"instructor": GESTURES.index(model), "learner": 0})
            images.append(obs["learner"]["image"])
        target = perceive_model(images)             # a supramodal state, never the label
        env.step({"instructor": 0, "learner": 0})
        produced, attempt = [], 0
        for _ in range(p["response_steps"]):
            u = rng.random()
            if u < p["base_rate"]:
                a = int(rng.integers(1, n))
            elif u < p["base_rate"] + (1 - p["base_rate"]) * p["attempt_rate"]:
                if p["supramodal"] and target != 0 and learner.uses_prior_model:
                    post = learner.action_posterior(0, target, 0)     # Eq. 5, s = neutral
                    post[0] = 0.0                                     # an attempt moves something
                    a = int(np.argmax(post))
                else:
                    a = int(rng.integers(1, n))
                attempt += 1
            else:
                a = 0
            obs, *_ = env.step({"instructor": 0, "learner": a})
            made = int(obs["learner"]["proprioception"])
            produced.append(made)
            if a:
                learner.learn_forward([0], [a], [made])            # proprioceptive feedback
                if u >= p["base_rate"]:
                    trials.append({"phase": "attempt", "period": period + 1, "model": CODES[model],
                                   "attempt": attempt, "matched": SPACE[made] == SPACE[target]
                                   and target != 0, "target_seen": GESTURES[target]})
        coded = coder.score(produced)
        for g in MODELLED:
            freq[f"freq_{CODES[g]}_after_{CODES[model]}"] = float(coded[GESTURES.index(g)])
        trials.append({"phase": "period", "period": period + 1, "model": CODES[model],
                       "target_seen": GESTURES[target], "gestures_made": sum(1 for g in produced if g)})
    m = dict(freq)
    for g in MODELLED:
        c = CODES[g]
        own = freq[f"freq_{c}_after_{c}"]
        others = [freq[f"freq_{c}_after_{CODES[o]}"] for o in MODELLED if o != g]
        m[f"contrast_{c}"] = own - float(np.mean(others))
    m["matching_contrast"] = float(np.mean([m[f"contrast_{CODES[g]}"] for g in MODELLED]))
    return SubjectResult(m, trials)


def _demo(out, seed: int = 0) -> None:
    """A GIF of the modelled gestures and the response periods, as the neonate sees them."""
    import cv2
    from PIL import Image

    from infantsim.records import write_gif
    env = FacialImitationEnv(max_cycles=10**9)
    env.reset(seed=seed)
    frames = []
    for model in MODELLED:
        for k in range(8):
            obs, *_ = env.step({"instructor": GESTURES.index(model) if k < 5 else 0, "learner": 0})
            img = cv2.resize(obs["learner"]["image"], (240, 240), interpolation=cv2.INTER_NEAREST)
            cv2.putText(img, model.replace("_", " ") if k < 5 else "response period", (6, 16),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
            frames.append(Image.fromarray(img[..., ::-1]))
    write_gif(out, frames, 250)


PARADIGM = Paradigm(
    name=NAME,
    title="Facial imitation: neonates match modelled gestures (AIM) or not",
    reference="Meltzoff & Moore (1977, 1983); Oostenbroek et al. (2016); Shon et al. (2007), section 2.1",
    env_id="infantsim/facial_imitation-v0",
    conditions={"aim": {"supramodal": True}, "no_matching": {"supramodal": False}},
    default_conditions=("aim", "no_matching"),
    default_ages=(0.5,),
    default_n=40,
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    demo=_demo,
)
