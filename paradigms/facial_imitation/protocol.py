"""Neonatal facial imitation, Meltzoff & Moore's within-subject design: one learner, two
accounts of where its correspondence between seen and felt gestures comes from.

Each simulated infant sees the four gestures (tongue protrusion, mouth opening, lip
protrusion, sequential finger movement) in counterbalanced order (a Latin square over
subjects). Each gesture is modelled for `model_steps` steps and followed by a response
period of `response_steps` steps with a neutral face. A simulated coder, blind to the
modelled gesture, scores the frequency of each gesture the infant makes.

Before the test the infant lives its age of the shared experience schedule
(`infantsim.development`), from 6 months before birth:
* babbling: each episode is one motor command of its face or fingers; what its face made
  comes back by proprioception, which teaches the forward model P(felt s'|s, a). After
  birth, a finger movement it makes is seen as well (with probability `sees_own_hand`).
* watched actions: face-to-face play; the adult's expression is seen (rendered and read
  from the image), and with probability `imitated_share` it is an imitation of the
  gesture the infant has just made, otherwise another expression.

The correspondence is a histogram P(felt gesture | seen gesture) (the one representation
of a learned distribution). The two accounts differ only in where it comes from:
* `aim` (Meltzoff & Moore's active intermodal mapping): present at birth, as
  `innate_strength` observations on the diagonal (seen organ x transformation = felt).
* `associative` (associative sequence learning, Ray & Heyes 2011; `no_matching` is its
  old name): none at birth; it is learned only from the experience above, the pairs of a
  felt gesture and a seen one that co-occur when the infant sees its own hand or is
  imitated.
Both accounts learn from the same experience.

The test, the same for both: the modelled gesture is read from the images; the
correspondence maps it to a felt target (its MAP; ties broken at random). Watching the
model also trains the prior model P(a|s,g) where the paper puts it, from watching the
instructor (section 2.1): the instructor's step neutral -> target is watched with its
action unseen, and Eq. 5's posterior gives soft counts. Responses, step by step: with
probability `base_rate` a spontaneous gesture (a random command); otherwise, aroused by
the model, with probability `attempt_rate` an attempt at the target by Eq. 5,
argmax_a P(target | s, a) P(a | s, target). Proprioception reports the gesture the face
made; the transition updates the forward model, so a wrong command is corrected on the
next attempt. With no correspondence (associative at birth) the target is a guess, and
the attempts match at chance.

The coder (ours): scores a gesture with probability `coder_detection` (0.9) and labels it
right with probability `coder_accuracy` (0.85, else another gesture); it adds false
alarms at `coder_false_alarms` (0.01) per step.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from infantsim import agents, development
from infantsim.histogram import SparseHistogram
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.perception import GESTURES, find_face, recognise_gesture, supramodal
from infantsim.protocol import (Curve, Design, Measure, MetaAnalysis, Paradigm, Published,
                                Setting, Subject, SubjectResult, counterbalance_setting, counterbalanced,
                                parse_float, parse_int)

from .env import FacialImitationEnv

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder
MODELLED = GESTURES[1:]                       # the four gestures Meltzoff & Moore modelled
FINGERS = GESTURES.index("finger_movement")
CODES = {"tongue_protrusion": "tp", "mouth_opening": "mo", "lip_protrusion": "lp",
         "finger_movement": "fm"}
SPACE = [supramodal(g) for g in GESTURES]     # supramodal states, indexed like GESTURES
WEEK = 7.0 / development.DAYS_PER_MONTH       # months

SETTINGS = {
    "counterbalance": counterbalance_setting("the four modelled gestures", "latin_square"),
    "model_steps": Setting(6, parse_int(1, 1000), "steps each gesture is modelled"),
    "response_steps": Setting(20, parse_int(1, 10_000), "steps of each response period"),
    "attempt_rate": Setting(0.3, parse_float(0.0, 1.0), "P(gesture attempt) per response step"),
    "base_rate": Setting(0.05, parse_float(0.0, 1.0), "P(spontaneous gesture) per step"),
    "motor_precision": Setting(0.6, parse_float(0.0, 1.0), "P(a command makes its own gesture)"),
    "coder_detection": Setting(0.9, parse_float(0.0, 1.0), "P(the coder scores a gesture)"),
    "coder_accuracy": Setting(0.85, parse_float(0.0, 1.0), "P(the coder labels it right)"),
    "coder_false_alarms": Setting(0.01, parse_float(0.0, 1.0), "coder false alarms per step"),
    "innate_strength": Setting(10.0, parse_float(0.0, 1e6), "aim: observations' worth of the "
                               "supramodal map present at birth, per gesture"),
    "imitated_share": Setting(0.25, parse_float(0.0, 1.0), "share of the adult's expressions in "
                              "face-to-face play that imitate the infant's last gesture (ours)"),
    "sees_own_hand": Setting(0.5, parse_float(0.0, 1.0), "P(after birth, a finger movement of its "
                             "own is also seen) (ours)"),
    **development.SETTINGS,
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the neonate: bayesian (the toolkit's Learner) or another learner "
                       "(docs/learners.md), which lives the same schedule through the protocol "
                       "and makes every response-period gesture by its own policy"),
}

MEASURES = tuple(
    [Measure(f"freq_{CODES[g]}_after_{CODES[m]}", f"coded frequency of {g} after the {m} model",
             "count", 0)
     for m in MODELLED for g in MODELLED]
    + [Measure(f"contrast_{CODES[g]}", f"{g}: frequency after its own model minus the mean "
               "after the other models (within subject)", "contrast") for g in MODELLED]
    + [Measure("matching_contrast", "mean of the four matching contrasts", "contrast"),
       Measure("correspondence_diagonal", "mean P(felt g | seen g) over the four gestures at the "
               "test: how much of the seen-felt correspondence the infant has", "proportion")])

DESIGN = Design(
    measures=MEASURES,
    study="Meltzoff & Moore (1977, 1983): neonatal imitation, within subjects",
    published=(
        Published("matching_contrast", "d = 1.3 to 6.1 (Exp 1 n = 6, Exp 2 n = 12)", "E",
                  source="Meltzoff & Moore (1977), MetaLab", age_range=(0.39, 0.69)),
        Published("matching_contrast", "d = 0.71 and 1.05 (N = 40 newborns)", "E",
                  source="Meltzoff & Moore (1983)", age_range=(0.0, 0.1)),
        Published("matching_contrast", "mean d about 0.06-0.12 (no reliable imitation)", "E",
                  source="Oostenbroek et al. (2016), MetaLab", age_range=(0.23, 2.07)),
        Published("matching_contrast", 0.68, "E", source="Davis et al. (2021) pooled d [0.39, 0.96]",
                  scale="d", age_range=(0.0, 1.6), ci=(0.39, 0.96)),
    ),
    # chance: an attempt that makes one of the five face states at random matches one in five
    curves=(Curve("attempt", "attempt", "matched", chance=1 / len(GESTURES)),),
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


def read_gesture(img) -> int | None:
    """The adult's expression as the infant reads it from one image (an index into
    GESTURES; None: no face found)."""
    face = find_face(img)
    return None if face is None else GESTURES.index(recognise_gesture(img, face))


def perceive_model(images) -> int:
    """The modelled gesture as seen: the most frequent recognised gesture over frames."""
    seen = Counter(g for g in map(read_gesture, images) if g is not None)
    return seen.most_common(1)[0][0] if seen else 0


def correspondence(p: dict) -> SparseHistogram:
    """P(felt gesture | seen gesture): at birth the supramodal map (aim), or nothing."""
    c = SparseHistogram(len(GESTURES), alpha=1.0)
    if p["correspondence"] == "innate" and p["innate_strength"] > 0:
        for g in range(1, len(GESTURES)):
            c.add(g, g, p["innate_strength"])
    return c


def seen_gesture(env: FacialImitationEnv, gesture: int) -> int:
    """What the infant sees of one adult expression: the env draws it, the infant reads it."""
    obs, *_ = env.step({"instructor": gesture, "learner": None})
    g = read_gesture(obs["learner"]["image"])
    return 0 if g is None else g


def live(p: dict, age: float, env: FacialImitationEnv, learner: Learner,
         corr: SparseHistogram, rng, marks: development.Milestones | None = None) -> dict:
    """The infant's life before the test: babbling (and, after birth, its own hand seen)
    and face-to-face play in which it is sometimes imitated."""
    n = len(GESTURES)
    pairs = Counter()
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        born = month_end > 0.0
        k = got["babbling"]
        if k:
            # the env's face (`FacialImitationEnv.move`), a month of commands at once
            a = rng.integers(1, n, k)
            other = rng.integers(1, n - 1, k)
            felt = np.where(rng.random(k) < p["motor_precision"], a, other + (other >= a))
            learner.learn_forward(np.zeros(k, dtype=np.int64), a, felt, stream=False)
            if born:
                seen = int(((felt == FINGERS) & (rng.random(k) < p["sees_own_hand"])).sum())
                if seen:
                    corr.add(FINGERS, FINGERS, float(seen))
                    pairs["own hand"] += seen
        for _ in range(got["watched_actions"] if born else 0):
            felt = int(rng.integers(1, n))             # the gesture the infant has just made
            shown = felt if rng.random() < p["imitated_share"] else int(rng.integers(1, n))
            seen = seen_gesture(env, shown)
            if seen:
                corr.add(seen, felt)
                pairs["imitated" if shown == felt else "not imitated"] += 1
        if marks is not None:      # the age each term first counted as usable (draws nothing)
            marks.check(learner, month_end)
    return {f"pairs_{k.replace(' ', '_')}": float(v) for k, v in pairs.items()}


def felt_target(corr: SparseHistogram, seen: int, rng) -> int:
    """The felt gesture a seen one maps to: the MAP of P(felt | seen), ties at random."""
    if seen == 0:
        return 0
    post = corr.probs(seen)[1:]
    best = np.flatnonzero(post >= post.max() - 1e-12)
    return int(best[int(rng.integers(len(best)))]) + 1


def respond(env, learner: Learner, p: dict, target: int, seen: int, rng, record) -> list[int]:
    """A response period through the env, the adult holding a neutral face: spontaneous
    gestures at the base rate, attempts at the attempt rate (towards the felt target by
    Eq. 5, from the neutral face), rest otherwise. The gestures the face made, each step."""
    n = len(GESTURES)
    produced, attempt = [], 0
    for _ in range(p["response_steps"]):
        u = rng.random()
        if u < p["base_rate"]:
            a = int(rng.integers(1, n))
        elif u < p["base_rate"] + (1 - p["base_rate"]) * p["attempt_rate"]:
            if target:
                post = learner.action_posterior(0, target, target)     # Eq. 5, s = neutral
                post[0] = 0.0                                          # an attempt moves something
                a = int(np.argmax(post))
            else:
                a = int(rng.integers(1, n))
            attempt += 1
        else:
            a = 0
        obs, *_ = env.step({"instructor": None, "learner": a})    # she holds a neutral face
        made = int(obs["learner"]["proprioception"])
        produced.append(made)
        if a:
            learner.learn_forward([0], [a], [made])            # proprioceptive feedback
            if u >= p["base_rate"]:
                record({"phase": "attempt", "attempt": attempt,
                        "matched": SPACE[made] == SPACE[seen] and seen != 0,
                        "target_seen": GESTURES[seen], "felt_target": GESTURES[target]})
    return produced


def new_agent(p: dict, subject: Subject, env: FacialImitationEnv):
    """Another learner, named by `learner`. Its observations are (the adult's expression
    as read from the image, its own face as felt), gestures indexed like `GESTURES` (0
    neutral); its actions the env's `Discrete(5)` commands."""
    from gymnasium import spaces as gym
    n = len(GESTURES)
    return agents.new(p["learner"], NAME, {"observation": gym.MultiDiscrete([n, n]),
                                           "action": env.action_space("learner"),
                                           "n_goals": 0, "n_states": n * n}, subject.seed)


def _gesture(env: FacialImitationEnv, agent, command) -> int:
    """A command of the learner's through the env (the adult holding still): what its face made."""
    a = agents.check_action(agent.spec, command, env.action_space("learner"))
    obs, *_ = env.step({"instructor": None, "learner": a})
    return int(obs["learner"]["proprioception"])


def live_agent(p: dict, age: float, env: FacialImitationEnv, agent, rng) -> dict:
    """Another learner's life, the schedule of `live` through the protocol: each babble is
    one command from a neutral face, `felt([(0, 0), (seen, made)], [a])` (seen: its own
    finger movement, after birth with probability `sees_own_hand`); each face-to-face
    exchange is a babble, felt, then the adult's expression seen right after it
    (`watch([(0, made), (seen, 0)], None, None)`: her commands are not seen), an imitation
    of what its face made with probability `imitated_share`."""
    n, pairs = len(GESTURES), Counter()
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        born = month_end > 0.0
        for _ in range(got["babbling"]):
            a = agent.babble((0, 0))
            made = _gesture(env, agent, a)
            seen = FINGERS if born and made == FINGERS and rng.random() < p["sees_own_hand"] else 0
            agent.felt([(0, 0), (seen, made)], [int(a)])
            _gesture(env, agent, 0)                                  # the face relaxes
        for _ in range(got["watched_actions"] if born else 0):
            a = agent.babble((0, 0))
            made = _gesture(env, agent, a)
            agent.felt([(0, 0), (0, made)], [int(a)])
            shown = made if made and rng.random() < p["imitated_share"] else int(rng.integers(1, n))
            seen = seen_gesture(env, shown)
            agent.watch([(0, made), (seen, 0)], None, None)
            pairs["imitated" if shown == made else "not imitated"] += 1
    return {f"pairs_{k.replace(' ', '_')}": float(v) for k, v in pairs.items()}


def respond_agent(env, agent, p: dict, frames: list[int]) -> list[int]:
    """Another learner's response period: it has watched the model (`watch` of the
    expressions read frame by frame, her commands unseen), and then, the adult holding a
    neutral face, makes every step's command itself (`begin_trial(None)`: it is not told
    what to do; `act((0, its face))`). The gestures its face made, each step."""
    agent.watch([(g, 0) for g in frames], None, None)
    agent.begin_trial(None)
    produced, made = [], 0
    for _ in range(p["response_steps"]):
        a = agent.act((0, made))
        made = _gesture(env, agent, a)
        produced.append(made)
    return produced


def run_agent(subject: Subject) -> SubjectResult:
    """The within-subject test with another learner as the neonate (`new_agent`): the same
    schedule, gestures, order and coder; what it does in each response period is its own."""
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    env = FacialImitationEnv(motor_precision=p["motor_precision"], max_cycles=10**9)
    agent = new_agent(p, subject, env)
    env.reset(seed=int(rng.integers(2**63)))
    lived = live_agent(p, subject.age_months, env, agent, rng)
    env.reset(seed=int(rng.integers(2**63)))
    coder = Coder(p, rng)
    freq, trials = {}, [{"phase": "life", **lived}]
    for period, model in enumerate(counterbalanced(MODELLED, p["counterbalance"], subject.position)):
        frames = []
        for _ in range(p["model_steps"]):
            obs, *_ = env.step({"instructor": GESTURES.index(model), "learner": 0})
            g = read_gesture(obs["learner"]["image"])
            frames.append(0 if g is None else g)
        env.step({"instructor": 0, "learner": 0})
        produced = respond_agent(env, agent, p, frames)
        coded = coder.score(produced)
        for g in MODELLED:
            freq[f"freq_{CODES[g]}_after_{CODES[model]}"] = float(coded[GESTURES.index(g)])
        trials.append({"phase": "period", "period": period + 1, "model": CODES[model],
                       "target_seen": GESTURES[Counter(frames).most_common(1)[0][0]],
                       "gestures_made": sum(1 for g in produced if g)})
    # the correspondence is the Bayesian Learner's own: another learner's is not read
    return SubjectResult({**contrasts(freq), "correspondence_diagonal": float("nan")}, trials)


def contrasts(freq: dict) -> dict:
    """The coded frequencies with each gesture's matching contrast and their mean."""
    m = dict(freq)
    for g in MODELLED:
        c = CODES[g]
        own = freq[f"freq_{c}_after_{c}"]
        others = [freq[f"freq_{c}_after_{CODES[o]}"] for o in MODELLED if o != g]
        m[f"contrast_{c}"] = own - float(np.mean(others))
    m["matching_contrast"] = float(np.mean([m[f"contrast_{CODES[g]}"] for g in MODELLED]))
    return m


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    if p["learner"] != agents.DEFAULT:
        return run_agent(subject)
    rng = np.random.default_rng(subject.seed)
    n = len(GESTURES)
    env = FacialImitationEnv(motor_precision=p["motor_precision"], max_cycles=10**9)
    learner = Learner(n, n, n, TabularForwardModel(n, n, alpha=0.5), subject.stage,
                      **development.learner_options(p))
    env.reset(seed=int(rng.integers(2**63)))
    corr = correspondence(p)
    marks = development.Milestones()
    lived = live(p, subject.age_months, env, learner, corr, rng, marks)
    env.reset(seed=int(rng.integers(2**63)))           # the test session begins
    coder = Coder(p, rng)
    order = counterbalanced(MODELLED, p["counterbalance"], subject.position)
    freq, trials = {}, [{"phase": "life", **lived}]
    for period, model in enumerate(order):
        images = []
        for _ in range(p["model_steps"]):
            obs, *_ = env.step({"instructor": GESTURES.index(model), "learner": 0})
            images.append(obs["learner"]["image"])
        seen = perceive_model(images)               # what it saw, never the label
        target = felt_target(corr, seen, rng)
        if target:                                  # watching the instructor: the prior model
            for _ in images:
                learner.watch([0, target], None, target)
        env.step({"instructor": 0, "learner": 0})
        produced = respond(env, learner, p, target, seen, rng,
                           lambda row: trials.append({"period": period + 1, "model": CODES[model], **row}))
        coded = coder.score(produced)
        for g in MODELLED:
            freq[f"freq_{CODES[g]}_after_{CODES[model]}"] = float(coded[GESTURES.index(g)])
        trials.append({"phase": "period", "period": period + 1, "model": CODES[model],
                       "target_seen": GESTURES[seen], "felt_target": GESTURES[target],
                       "gestures_made": sum(1 for g in produced if g)})
    m = contrasts(freq)
    m["correspondence_diagonal"] = float(np.mean([corr.prob(g, g) for g in range(1, n)]))
    if development.is_experience(p):
        m.update(marks.record(learner))
    return SubjectResult(m, trials)


def _demo(out, seed: int = 0):
    """A GIF of the modelled gestures and the response periods, as the neonate sees them."""
    import cv2
    from PIL import Image

    from infantsim.records import DemoTrial, write_gif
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
    return DemoTrial(write_gif(out, frames, 250,
              caption="Neonatal facial imitation (Meltzoff & Moore 1977), as the newborn sees "
              "it: the adult models each gesture for 5 frames, then holds a neutral face during "
              "the response period.",
              legend="Top-left text: the gesture being modelled (tongue protrusion, mouth "
              "opening, lip protrusion, finger movement) or the response period."))


TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`)
    "phase": ("text", "", "life (its experience before the test), period (one modelled gesture "
              "and its response period) or attempt (one attempt at the target)"),
    "period": ("integer", "", "the response period, 1 to 4, in the order the gestures were modelled"),
    "model": ("text", "", "the modelled gesture: tp, mo, lp or fm"),
    "attempt": ("integer", "", "the attempt's number within the period"),
    "matched": ("boolean", "", "the attempt made the modelled gesture (as seen)"),
    "target_seen": ("text", "", "the modelled gesture as the infant read it from the images"),
    "felt_target": ("text", "", "the felt gesture its correspondence mapped the seen one to"),
    "gestures_made": ("integer", "", "steps of the period in which its face made a gesture"),
    "pairs_own_hand": ("number", "", "life: seen-felt pairs from seeing its own finger movements"),
    "pairs_imitated": ("number", "", "life: pairs from being imitated in face-to-face play"),
    "pairs_not_imitated": ("number", "", "life: pairs in which the adult showed another expression"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Facial imitation: neonates match modelled gestures, by AIM or by association",
    reference="Meltzoff & Moore (1977, 1983); Oostenbroek et al. (2016); Shon et al. (2007), section 2.1",
    conditions={"aim": {"correspondence": "innate"}, "associative": {"correspondence": "learned"},
                "no_matching": {"correspondence": "learned"}},      # the old name of associative
    default_conditions=("aim", "associative"),
    default_ages=(0.0, round(3 * WEEK, 2), round(6 * WEEK, 2)),      # 0, 3 and 6 weeks
    age_range=(0.0, 3.0),
    default_n=40,
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    demo=_demo,
    internal_measures=("correspondence_diagonal",),     # the Bayesian Learner's correspondence
    trial_columns=TRIAL_COLUMNS,
)
