"""Gaze following (Brooks & Meltzoff 2002, 2005): one simulated infant, 4 trials.

On each trial the instructor turns to the target, one of `n_objects` objects, with her
eyes open, closed, under a blindfold or under a headband (the condition). Nothing about
the eyes is given to the infant: it reads the image, and what it makes of a head turn
comes from what it has learned.

Before the test, the infant lives its age of the shared experience schedule
(`infantsim.development`). Each watched goal choice is an everyday head turn: an adult
turns to one of the things around her, and then acts on one. Her eyes are open, or (a
share `closed_turn_share`) shut, or (a share `covered_turn_share`) covered; an adult who
sees acts on what she turned to, one who does not acts on any of them at random. The one
Learner holds what the infant has learned of this, as its prior model of others' actions:
P(she acts on the thing she turned to | what her eyes showed), with the states

    eyes seen open, eyes seen closed, eyes covered

(the three looks of the eyes the infant's perception tells apart, `perception.eye_cue`),
and the actions: she acts on the thing she turned to, or on another. The learner has that
term only (`terms=("prior",)`). The Learner's one rule decides whether the eyes matter
(`gate=bayes`): for the eyes it sees, the posterior probability that they have a rate of
their own, against the pooled rate of every head turn it has watched (Dirichlet-
multinomial model comparison at the shared `prior_odds`), weighs the two. With no turn of
that kind watched it expects what head turns in general have shown it; the eyes count
apart once what it has seen of them says they differ. Nothing says when the eyes matter;
it depends on how many closed-eye (or covered-eye) turns it has seen, and felt. Under
`development=maturation` the age timeline gates the term instead: from its onset the
prior model is used whole (each kind of eyes at its own rate), before it not at all.

Its own vision, the Like-Me route: in a share of its own object-play episodes of the
schedule (`self_closed_share`, `self_covered_share`) its eyes are shut, or something is
over them, and it notices that it sees nothing: it acts on the thing it turned to only by
chance. It maps that onto others who look as it would (eyes closed, eyes covered).
Object play begins at 3 months (`infantsim.development`), so this experience comes later
than watched head turns and grows fastest in the second half of the first year.

Extra self-experience, a training study (`--set self_experience=KIND:N`): N episodes before the
test in which the infant wears KIND and sees through it (`blindfold_see_through`,
`headband`) or does not (`blindfold_opaque`). What it learns of its own vision it maps
onto others who look as it looked: a blindfold, opaque or see-through, looks the same
from outside (eyes covered), and a headband leaves the eyes seen open.

At the test the infant reads from the image, through its acuity (`perception.acuity_*`,
from published norms: the only function of age here):
1. the face (skin detector) and a likelihood over head pan and tilt (Fig. 7b), with the
   acuity limit as noise on where it sees the nose;
2. the eyes: open (sclera seen), covered (a cloth over them) or closed;
3. the objects on the table (saturated blobs) and the pan/tilt that would point at each;
4. P(target = o) from w = P(acts on the turned-to object | eyes) (`Learner.action_prior`):
   w for the object the head points at, h(o), and (1 - w)/(n - 1) for each other;
   times bottom-up salience (blob area) and a prior over object features (colour x size)
   that it learns for this instructor across trials.

Where a head turn points, h(o), is given by default (`geometry=given`, the paper's
robot, section 4.2: the likelihood read at each object's exact direction). Beside it is
issue 27's variant `geometry=learned` (ours): each watched action of the schedule is an
adult who turns her head to a thing somewhere in front of her (pan uniform over
+-WHERE_RANGE degrees) and acts on it; the infant sees her pan through its acuity at that
age and counts, in one SparseHistogram, where the thing she acted on lay (WHERE_BIN_DEG
bins) given the pan it saw. At the test the pose likelihood (Fig. 7b), summed over the
same bins, is mapped through those counts: with no watched action every object is as
likely; with few, a turn says little more than "that side" (Butterworth & Jarrett 1991's
ecological stage, here from counts, not from an age); with many, it singles out the
object.

When it looks: by default at once (`response=immediate`; the paper's model has no
timing, so `latency_s` is empty). Beside it is issue 27's variant `response=hazard`
(ours, set before any result): the infant looks away from her face to a toy at a rate
(per second) of `shift_rate` (spontaneous) plus `cued_shift_rate` times how sure it is
where to look (the best object's P(target) above chance, as a share of the most it could
be above chance); the latency is that exponential waiting time, and a trial with no look
within `response_window_s` is a no-shift trial (scored 0). Its look is drawn from
P(target = o) (probability matching, Eq. 5's alternative to the MAP; `--set look=map`
takes the MAP) and scored +1 (target) or -1.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from infantsim import agents, development
from infantsim.errors import InfantsimError
from infantsim.histogram import SparseHistogram
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.perception import (PAN_GRID, acuity_sigma_px, estimate_pose, eye_cue, find_face,
                                  find_nose, find_objects, likelihood_at, pose_likelihood)
from infantsim.protocol import (Design, Measure, Paradigm, Pattern, Published, Setting,
                                Subject, SubjectResult, counterbalance_setting, counterbalanced,
                                parse_choice, parse_float, parse_int)
from infantsim.stimuli.faces import DEPTH

from .env import GazeFollowingEnv

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder
HUE_BINS, SIZE_BINS = 6, 3
N_FEATURES = HUE_BINS * SIZE_BINS
CUES = ("open", "closed", "covered")
OPEN, CLOSED, COVERED = range(len(CUES))
ON_TURNED, ELSEWHERE = 0, 1
# self-experience: the kind worn -> (how others wearing it look, whether it sees through it)
# where a head turn points (geometry=learned); ours, set before any result (issue 27): the
# things an adult turns to lie within +-45 degrees of her midline, counted in 10-degree bins
WHERE_RANGE, WHERE_BIN_DEG = 45.0, 10.0
N_WHERE = int(2 * WHERE_RANGE / WHERE_BIN_DEG)
SELF = {"blindfold_opaque": (COVERED, False), "blindfold_see_through": (COVERED, True),
        "headband": (OPEN, True)}


def parse_self_experience(key: str, text: str) -> str:
    kind, sep, n = str(text).partition(":")
    if text == "none":
        return text
    if not sep or kind not in SELF or not n.isdigit() or not 0 <= int(n) <= 10000:
        raise InfantsimError(f"--set {key}: expected KIND:N with KIND one of {', '.join(SELF)} and "
                             f"N a whole number 0-10000, or none; got {text!r}")
    return f"{kind}:{int(n)}"


parse_self_experience.accepts = "none, or KIND:N with KIND " + " | ".join(SELF) + " and N 0 to 10000"

SETTINGS = {
    "trials": Setting(4, parse_int(1, 100), "trials per infant"),
    "n_objects": Setting(2, parse_int(2, 5), "objects on the table"),
    "counterbalance": counterbalance_setting("the target objects, cycled over the trials",
                                             "latin_square"),
    "look": Setting("sample", parse_choice("sample", "map"),
                    "first look: sampled from P(target) (probability matching) or its MAP"),
    "closed_turn_share": Setting(0.005, parse_float(0.0, 1.0),
                                 "share of the everyday head turns an infant watches made with the "
                                 "eyes shut long enough to be seen (ours)"),
    "covered_turn_share": Setting(0.0025, parse_float(0.0, 1.0),
                                  "share made with something over the eyes (ours)"),
    "self_closed_share": Setting(0.3, parse_float(0.0, 1.0),
                                 "share of the infant's own object-play episodes in which its eyes "
                                 "are shut and it notices it sees nothing (ours)"),
    "self_covered_share": Setting(0.15, parse_float(0.0, 1.0),
                                  "share in which something covers its eyes (ours)"),
    "geometry": Setting("given", parse_choice("given", "learned"),
                        "where a head turn points: given (the paper's robot, section 4.2), or "
                        "learned from watched actions (issue 27's variant)"),
    "response": Setting("immediate", parse_choice("immediate", "hazard"),
                        "immediate: the first look follows the turn at once (the paper's "
                        "model has no timing); hazard: it looks away from her face at a "
                        "rate, within a response window, or not at all (issue 27's variant)"),
    "shift_rate": Setting(0.3, parse_float(0.0, 100.0),
                          "looks away from her face to a toy, spontaneously, at this rate per "
                          "second (ours)"),
    "cued_shift_rate": Setting(2.0, parse_float(0.0, 100.0),
                               "added to the rate (per second) when it is sure where she looks "
                               "(ours)"),
    "response_window_s": Setting(5.0, parse_float(0.1, 1e6),
                                 "seconds after the turn in which a look counts; none: a no-"
                                 "shift trial, scored 0 (ours)"),
    "self_experience": Setting("none", parse_self_experience,
                               "KIND:N: N episodes before the test wearing KIND (blindfold_opaque, "
                               "blindfold_see_through or headband), or none"),
    **development.SETTINGS,
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the infant: bayesian (the toolkit's Learner) or another learner "
                       "(docs/learners.md), which lives the same head turns and own play "
                       "through the protocol and makes each first look by its own policy "
                       "(with geometry=given, response=immediate and look=sample only)"),
}

MEASURES = (
    Measure("looking_score", "sum over trials of +1 (first look to the target), -1 (to another) "
            "or 0 (no shift)", "score", "-trials", "trials"),
    # chance: a first look to a toy at random lands on the target one time in n_objects
    Measure("prop_correct", "share of trials whose first look goes to the target", "proportion",
            chance="1/n_objects"),
    Measure("prop_shift", "share of trials with a look to a toy within the response window",
            "proportion"),
    Measure("latency_s", "mean seconds from the turn to the first look, over trials with one "
            "(response=hazard; empty otherwise)",
            "latency", unit="seconds"),
    Measure("pose_error_deg", "median head-pose estimation error (degrees, larger of pan and tilt)",
            "score", 0, 180, "degrees"),
    # chance: an infant who has learned nothing of the eyes expects each toy alike
    Measure("p_follow", "what the infant expects of the seen eyes: P(she acts on the object she "
            "turned to), as used at the test", "proportion", chance="1/n_objects"),
)

B02 = "Brooks & Meltzoff (2002)"
B05 = "Brooks & Meltzoff (2005)"
DESIGN = Design(
    measures=MEASURES,
    study="Brooks & Meltzoff (2002, 2005): gaze following with eyes open, closed or covered",
    # n: 32 infants per age at 12, 14 and 18 months (S, ../shared/reference/infant-studies.md),
    # half per condition (our reading, as default_n): 48 per condition over the three ages
    published=(
        Published("prop_correct", 0.90, "S", condition="eyes_open", source=f"{B02} (press figure)",
                  age_range=(12.0, 18.0), n=48),
        Published("prop_correct", 0.46, "S", condition="eyes_closed", source=f"{B02} (press figure)",
                  age_range=(12.0, 18.0), n=48),
    ),
    plot_by_age=("prop_correct", "p_follow"),
    patterns=(
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "none", {"age_months": 9.0},
                f"{B05}: 9-month-olds follow the head turn whether the eyes are open or not", "E"),
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 10.0},
                f"{B05}: 10-month-olds follow more with eyes open", "E"),
        Pattern("looking_score", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 11.0},
                f"{B05}: 11-month-olds follow more with eyes open", "E"),
        Pattern("prop_correct", "condition", ("eyes_open", "eyes_closed"), "greater", {"age_months": 12.0},
                f"{B02}: eyes open 90% vs closed 46% correct (pooled over 12-18 months; checked "
                "here at 12 months, the youngest)", "S"),
        Pattern("looking_score", "condition", ("headband", "blindfold"), "none", {"age_months": 12.0},
                f"{B02}, Exp. 2: 12-month-olds do not tell a headband from a blindfold", "E"),
        Pattern("looking_score", "condition", ("headband", "blindfold"), "greater", {"age_months": 14.0},
                f"{B02}, Exp. 2: 14-month-olds follow a headband turn more than a blindfold turn", "E"),
        Pattern("looking_score", "condition", ("headband", "blindfold"), "greater", {"age_months": 18.0},
                f"{B02}, Exp. 2: 18-month-olds follow a headband turn more than a blindfold turn", "E"),
    ),
)


def resolve(params: dict) -> dict:
    """Refuse shares of episodes that add up to more than all of them."""
    for a, b in (("closed_turn_share", "covered_turn_share"), ("self_closed_share", "self_covered_share")):
        if params[a] + params[b] > 1.0:
            raise InfantsimError(f"--set {a} and {b} add up to more than 1; lower one of them")
    if params["learner"] != agents.DEFAULT:
        for key, own in (("geometry", "given"), ("response", "immediate"), ("look", "sample")):
            if params[key] != own:
                raise InfantsimError(f"--set {key}={params[key]} shapes the Bayesian infant's own "
                                     f"looks; another learner (learner={params['learner']}) looks "
                                     f"by its own policy: drop one of them")
    return params


def object_direction(face, obj) -> tuple[float, float]:
    """Pan and tilt (degrees) from the seen face to a seen object (objects lie DEPTH px away)."""
    return (math.degrees(math.atan2(obj.x - face.cx, DEPTH)),
            -math.degrees(math.atan2(obj.y - face.cy, DEPTH)))


def feature(obj) -> int:
    """An object's (colour, size) feature as seen: hue bin x area bin."""
    size = min(SIZE_BINS - 1, int((math.sqrt(obj.area / math.pi) - 9.0) / 3.5))
    return (int(obj.hue / 180.0 * HUE_BINS) % HUE_BINS) * SIZE_BINS + max(0, size)


def new_learner(p: dict, stage) -> Learner:
    """The one Learner: states are what the adult's eyes showed, actions what she then did;
    of the four terms it has the prior model only (it infers no goal and plans no move)."""
    return Learner(len(CUES), 2, 1, TabularForwardModel(len(CUES), 2), stage,
                   terms=("prior",), **development.learner_options(p))


def watch_turns(learner: Learner, cues, outcomes) -> None:
    """Watched head turns, one step each: the eyes seen, then what she did. `watch` takes a
    trajectory s_0..s_T, so the turns go in as one, closed by a last state of the same
    kind (it adds no action), marked as separate episodes (`stream=False`)."""
    cues = np.asarray(cues)
    learner.watch(np.append(cues, cues[-1]), outcomes, 0, stream=False)


def _eyes(u, closed: float, covered: float, otherwise: int):
    return np.where(u < closed, CLOSED, np.where(u < closed + covered, COVERED, otherwise))


def where_bin(pan):
    """The WHERE_BIN_DEG bin of a pan (degrees); pans beyond +-WHERE_RANGE fall in the end bins."""
    return np.clip(((np.asarray(pan) + WHERE_RANGE) // WHERE_BIN_DEG).astype(int), 0, N_WHERE - 1)


def pan_noise_deg(age: float) -> float:
    """How far off (SD, degrees) the infant reads a head's pan at an age: its acuity limit
    (`acuity_sigma_px`) on where it sees the nose, which moves HEAD_FEATURES' nose radius
    (0.8 face radii) per radian of pan on a face of 34 px."""
    return math.degrees(acuity_sigma_px(max(age, 0.0)) / (0.8 * 34.0))


def watch_where(where: SparseHistogram, k: int, age: float, rng) -> None:
    """k watched actions: she turns to a thing (pan uniform over +-WHERE_RANGE) and acts on
    it; the infant counts where it lay given the pan it saw through its acuity."""
    true = rng.uniform(-WHERE_RANGE, WHERE_RANGE, k)
    seen = true + rng.normal(0.0, pan_noise_deg(age), k)
    where.update(where_bin(seen), where_bin(true))


def live(p: dict, age: float, learner: Learner, rng, where: SparseHistogram | None = None,
         marks: development.Milestones | None = None) -> None:
    """The infant's life to this age, month by month: the everyday head turns it has
    watched, the actions it has watched (where a turn points), and its own object play
    with its eyes shut or covered (Like me)."""
    n = p["n_objects"]
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        if where is not None and got["watched_actions"]:
            watch_where(where, got["watched_actions"], month_end - 0.5, rng)
        k = got["watched_goals"]
        if k:
            eyes = _eyes(rng.random(k), p["closed_turn_share"], p["covered_turn_share"], OPEN)
            # who sees acts on what she turned to; who does not, on any of the n at random
            outcome = np.where((eyes == OPEN) | (rng.random(k) < 1.0 / n), ON_TURNED, ELSEWHERE)
            watch_turns(learner, eyes, outcome)
        k = got["object_play"]
        if k and (p["self_closed_share"] or p["self_covered_share"]):
            own = _eyes(rng.random(k), p["self_closed_share"], p["self_covered_share"], -1)
            own = own[own >= 0]
            if own.size:       # it does not see, so it acts on what it turned to by chance
                watch_turns(learner, own, np.where(rng.random(own.size) < 1.0 / n, ON_TURNED, ELSEWHERE))
        if marks is not None:  # the age each term first counted as usable (draws nothing)
            marks.check(learner, month_end)


def self_experience(p: dict, learner: Learner, rng) -> None:
    """Like me: wearing KIND, the infant sees or does not; others who look so do alike."""
    if p["self_experience"] == "none":
        return
    kind, n = p["self_experience"].split(":")
    looks, sees = SELF[kind]
    k = int(n)
    if k:
        outcome = np.where(sees | (rng.random(k) < 1.0 / p["n_objects"]), ON_TURNED, ELSEWHERE)
        watch_turns(learner, np.full(k, looks), outcome)


def p_follow(learner: Learner, cue: int) -> float:
    """P(she acts on what she turned to | the eyes seen), as the Learner uses its prior
    model (`Learner.action_prior`). The paper's Fig. 6 notes that from 10 months infants
    use open eyes as a cue, but its gaze model (section 4.2, Fig. 7) reads only the head
    pose: how the eyes come to matter is ours."""
    return float(learner.action_prior(cue, 0)[ON_TURNED])


def head_points(L: np.ndarray, face, objects, where: SparseHistogram | None) -> np.ndarray:
    """h(o), where the head turn points: the pose likelihood summed over the pan bins and
    mapped through the learned counts (geometry=learned), or read at each object's exact
    direction (geometry=given, `where` None); normalised over the objects."""
    if where is None:
        head = np.array([likelihood_at(L, *object_direction(face, o)) for o in objects])
    else:
        seen = np.bincount(where_bin(PAN_GRID), weights=L.sum(axis=0), minlength=N_WHERE)
        lies = seen @ np.array([where.probs(b) for b in range(N_WHERE)])
        head = lies[where_bin([object_direction(face, o)[0] for o in objects])]
    head = head + 1e-300
    return head / head.sum()


def shift_latency(post: np.ndarray, p: dict, rng) -> float:
    """Seconds to the first look (inf: none within the window). The rate is the spontaneous
    one plus the cued one times how sure the infant is where to look (see the docstring)."""
    n = len(post)
    sure = (post.max() - 1.0 / n) / (1.0 - 1.0 / n) if n > 1 else 1.0
    rate = p["shift_rate"] + p["cued_shift_rate"] * sure
    t = float(rng.exponential(1.0 / rate)) if rate > 0 else math.inf
    return t if t <= p["response_window_s"] else math.inf


def perceive_and_look(img, learner: Learner, colour_prior: SparseHistogram, sigma: float, rng,
                      p: dict, where: SparseHistogram | None):
    """One first look from one image; returns (look or -1 for no shift, latency, eyes seen,
    w, pose estimate, objects)."""
    if sigma > 1.0:                                  # the image as the infant's acuity renders it
        img = cv2.GaussianBlur(img, (0, 0), sigma)
    face = find_face(img)
    objects = find_objects(img)
    if face is None or not objects:      # nothing to follow: a look at random, if any
        if p["response"] == "hazard" and objects:
            latency = shift_latency(np.full(len(objects), 1.0 / len(objects)), p, rng)
            if not math.isfinite(latency):
                return -1, latency, "", float("nan"), None, objects
            return int(rng.integers(len(objects))), latency, "", float("nan"), None, objects
        return int(rng.integers(max(1, len(objects)))), math.nan, "", float("nan"), None, objects
    cue = eye_cue(img, face)
    w = p_follow(learner, CUES.index(cue))
    nose = find_nose(img, face)
    L = pose_likelihood(img, face, sigma_px=sigma, jitter=tuple(rng.normal(0.0, sigma, 2)), nose=nose)
    exact = pose_likelihood(img, face, nose=nose)
    pose = estimate_pose(exact) if exact is not None else None
    area = np.array([o.area for o in objects])
    post = area / area.sum()
    post = post * np.array([colour_prior.prob(0, feature(o)) for o in objects])
    n = len(objects)
    if L is not None and n > 1:
        h = head_points(L, face, objects, where)
        post = post * (w * h + (1.0 - w) * (1.0 - h) / (n - 1))
        # learn what this instructor attends to (a learned turn that points at no one
        # object more than another says nothing of her)
        if w > 1.0 / n and (where is None or (h >= h.max() - 1e-12).sum() == 1):
            colour_prior.add(0, feature(objects[int(np.argmax(h))]))
    post = post / post.sum()
    latency = shift_latency(post, p, rng) if p["response"] == "hazard" else math.nan
    if p["response"] == "hazard" and not math.isfinite(latency):
        return -1, latency, cue, w, pose, objects
    choice = int(np.argmax(post)) if p["look"] == "map" else int(rng.choice(n, p=post))
    return choice, latency, cue, w, pose, objects


def new_agent(p: dict, subject: Subject):
    """Another learner, named by `learner`. An observation is (the eyes seen, indexed like
    `CUES`, or len(CUES) where no face is seen; the object the head turn points at, among
    the objects seen left to right, or n_objects for none), as the toolkit's perception
    reads them; an action is a look at one of the objects seen (`Discrete(n_objects)`)."""
    from gymnasium import spaces as gym
    n = p["n_objects"]
    return agents.new(p["learner"], NAME, {"observation": gym.MultiDiscrete([len(CUES) + 1, n + 1]),
                                           "action": agents.Discrete(n), "n_goals": 1,
                                           "n_states": len(CUES) * (n + 1)}, subject.seed)


def _turns(agent, eyes, sees, n: int, rng, watched: bool) -> None:
    """Head turns through the protocol: she (or, `watched` False, the infant itself) turns
    to a thing and acts on it, or, not seeing, on any at random; (eyes, turned) then what
    was acted on, as `watch(..., goal 0)` or, for its own acts, `felt`."""
    outcome = np.where(sees | (rng.random(len(eyes)) < 1.0 / n), ON_TURNED, ELSEWHERE)
    turned = rng.integers(n, size=len(eyes))
    acted = np.where(outcome == ON_TURNED, turned, (turned + rng.integers(1, n, size=len(eyes))) % n)
    for e, t, a in zip(eyes.tolist(), turned.tolist(), acted.tolist()):
        if watched:
            agent.watch([(e, t), (e, a)], [a], 0)
        else:
            agent.felt([(e, t), (e, a)], [a])


def live_agent(p: dict, age: float, agent, rng, seed: int) -> None:
    """Another learner's life, `live`'s schedule through the protocol: the everyday head
    turns it watches, and its own object play with its eyes shut or covered (`felt`: it
    turned to one thing, and its hand found one by chance); then any self-experience."""
    n = p["n_objects"]
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        k = got["watched_goals"]
        if k:
            eyes = _eyes(rng.random(k), p["closed_turn_share"], p["covered_turn_share"], OPEN)
            _turns(agent, eyes, eyes == OPEN, n, rng, True)
        k = got["object_play"]
        if k and (p["self_closed_share"] or p["self_covered_share"]):
            own = _eyes(rng.random(k), p["self_closed_share"], p["self_covered_share"], -1)
            own = own[own >= 0]
            if own.size:
                _turns(agent, own, np.zeros(own.size, bool), n, rng, False)
    if p["self_experience"] != "none":
        kind, k = p["self_experience"].split(":")
        looks, sees = SELF[kind]
        # its own stream, as the Bayesian infant's (`self_experience`)
        _turns(agent, np.full(int(k), looks), np.full(int(k), sees), n,
               np.random.default_rng([seed, 1]), False)


def seen_turn(img, sigma: float, n: int, rng) -> tuple[tuple[int, int], list]:
    """What another learner is given of a trial's image: (the eyes seen, the object the
    head points at, h(o)'s best, in the objects seen left to right; n_objects: no face or
    no pose), through the infant's acuity at its age, and the objects seen."""
    if sigma > 1.0:
        img = cv2.GaussianBlur(img, (0, 0), sigma)
    face, objects = find_face(img), find_objects(img)
    if face is None or not objects:
        return (len(CUES), n), objects          # no face seen: no eyes, no turn
    cue = CUES.index(eye_cue(img, face))
    L = pose_likelihood(img, face, sigma_px=sigma, jitter=tuple(rng.normal(0.0, sigma, 2)),
                        nose=find_nose(img, face))
    return (cue, int(np.argmax(head_points(L, face, objects, None))) if L is not None else n), objects


def run_agent(subject: Subject) -> SubjectResult:
    """The test with another learner as the infant (`new_agent`): the same life, trials,
    instructor and scoring; each first look is its `act` (a learner with `reward` is told
    whether it looked at her object: the env's reward)."""
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    env = GazeFollowingEnv(n_objects=p["n_objects"])
    agent = new_agent(p, subject)
    live_agent(p, subject.age_months, agent, rng, subject.seed)
    sigma, n = acuity_sigma_px(subject.age_months), p["n_objects"]
    sides = counterbalanced(range(n), p["counterbalance"], subject.position)
    face, trials, score = None, [], 0
    feedback = getattr(agent, "reward", None)
    for k in range(p["trials"]):
        target = sides[k % len(sides)]
        obs, _ = env.reset(seed=int(rng.integers(2**63)),
                           options={"eyes_open": p["eyes_open"], "occluder": p["occluder"], "face": face})
        face = env.base_face
        obs, *_ = env.step({"instructor": target})
        seen, objects = seen_turn(obs["learner"], sigma, n, rng)
        cue = seen[0]
        agent.begin_trial(0)
        look = agents.check_action(agent.spec, agent.act(seen), agents.Discrete(n))
        order = np.argsort([o.x for o in env.objects])
        scene_look = int(order[look]) if look < len(objects) and look < len(order) else -1
        if scene_look >= 0:
            env.step({"learner": scene_look})
        hit = scene_look == target
        score += 0 if scene_look < 0 else 1 if hit else -1
        if feedback is not None:
            feedback(seen, look, float(hit), seen, True)
        trials.append({"trial": k + 1, "target": target + 1, "look": scene_look + 1, "correct": hit,
                       "shift": scene_look >= 0, "latency_s": np.nan,
                       "eyes_seen": CUES[cue] if cue < len(CUES) else "",
                       "points_at": seen[1] + 1 if seen[1] < n else 0, "objects_seen": len(objects)})
    return SubjectResult({"looking_score": float(score),
                          "prop_correct": float(np.mean([t["correct"] for t in trials])),
                          "prop_shift": float(np.mean([t["shift"] for t in trials])),
                          "latency_s": np.nan, "pose_error_deg": np.nan, "p_follow": np.nan}, trials)


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    if p["learner"] != agents.DEFAULT:
        return run_agent(subject)
    rng = np.random.default_rng(subject.seed)
    env = GazeFollowingEnv(n_objects=p["n_objects"])
    learner = new_learner(p, subject.stage)
    where = SparseHistogram(N_WHERE) if p["geometry"] == "learned" else None
    marks = development.Milestones()
    live(p, subject.age_months, learner, rng, where, marks)
    # its own stream, so that adding self-experience changes nothing else of the subject
    self_experience(p, learner, np.random.default_rng([subject.seed, 1]))
    sigma = acuity_sigma_px(subject.age_months)
    colour_prior = SparseHistogram(N_FEATURES, alpha=1.0)
    sides = counterbalanced(range(p["n_objects"]), p["counterbalance"], subject.position)
    targets = [sides[k % len(sides)] for k in range(p["trials"])]
    face = None
    trials, score, errors, ws = [], 0, [], []
    for k, target in enumerate(targets):
        obs, _ = env.reset(seed=int(rng.integers(2**63)),
                           options={"eyes_open": p["eyes_open"], "occluder": p["occluder"], "face": face})
        face = env.base_face                      # the same instructor on every trial
        obs, *_ = env.step({"instructor": target})
        look, latency, cue, w, pose, objects = perceive_and_look(obs["learner"], learner, colour_prior,
                                                                 sigma, rng, p, where)
        # map the look (an index into the objects it saw, left to right) onto the scene's
        order = np.argsort([o.x for o in env.objects])
        scene_look = int(order[look]) if 0 <= look < len(order) else -1
        if look >= 0:
            env.step({"learner": max(scene_look, 0)})
        hit = scene_look == target
        score += 0 if look < 0 else 1 if hit else -1
        ws.append(w)
        if pose is not None:
            errors.append(max(abs(pose[0] - env.face.pan), abs(pose[1] - env.face.tilt)))
        trials.append({"trial": k + 1, "target": target + 1, "look": scene_look + 1, "correct": hit,
                       "shift": look >= 0, "latency_s": latency if look >= 0 else np.nan,
                       "eyes_seen": cue, "p_follow": w, "objects_seen": len(objects),
                       "pan_true": env.face.pan, "pan_estimated": pose[0] if pose else np.nan})
    shifts = [t["latency_s"] for t in trials if t["shift"]]
    m = {"looking_score": float(score), "prop_correct": float(np.mean([t["correct"] for t in trials])),
         "prop_shift": len(shifts) / len(trials),
         "latency_s": float(np.nanmean(shifts)) if np.isfinite(shifts).any() else np.nan,
         "pose_error_deg": float(np.median(errors)) if errors else np.nan,
         "p_follow": float(np.nanmean(ws)) if np.isfinite(ws).any() else np.nan}
    if development.is_experience(p):
        m.update(marks.record(learner))
    return SubjectResult(m, trials)


TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`): one row per trial
    "trial": ("integer", "", "the trial, 1 to `trials`"),
    "target": ("integer", "", "the object she turned to, 1 to n_objects, left to right"),
    "look": ("integer", "", "the object of its first look (0: no look)"),
    "correct": ("boolean", "", "its first look went to her object"),
    "shift": ("boolean", "", "it looked to a toy within the response window"),
    "latency_s": ("number", "s", "seconds from the turn to the first look (response=hazard)"),
    "eyes_seen": ("text", "", "how it read her eyes: open, closed or covered (empty: no face)"),
    "p_follow": ("number", "", "P(she acts on what she turned to | the eyes seen), its expectation"),
    "objects_seen": ("integer", "", "objects its perception found on the table"),
    "pan_true": ("number", "degrees", "her head's true pan"),
    "pan_estimated": ("number", "degrees", "the pan it read (Fig. 7b's likelihood, its MAP)"),
    "points_at": ("integer", "", "another learner: the object the turn pointed at as given to it "
                  "(0: none)"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Gaze following: the first look after a head turn with the eyes open, closed or covered",
    reference="Brooks & Meltzoff (2002, 2005); Shon et al. (2007), section 4.2, Fig. 7",
    conditions={"eyes_open": {"eyes_open": True, "occluder": "none"},
                "eyes_closed": {"eyes_open": False, "occluder": "none"},
                "blindfold": {"eyes_open": True, "occluder": "blindfold"},
                "headband": {"eyes_open": True, "occluder": "headband"}},
    default_conditions=("eyes_open", "eyes_closed", "blindfold", "headband"),
    default_ages=(8.0, 9.0, 10.0, 11.0, 12.0, 14.0, 18.0, 24.0),
    default_n=16,             # Brooks & Meltzoff's 32 per age, read as half per condition
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    resolve=resolve,
    age_range=(6.0, 24.0),
    replicate="infantsim.paradigms.gaze_following.replicate:replicate",
    demo="infantsim.paradigms.gaze_following.replicate:demo",
    # the Bayesian Learner's expectation, and the paradigm's own perception of the pose
    internal_measures=("p_follow", "pose_error_deg"),
    trial_columns=TRIAL_COLUMNS,
)
