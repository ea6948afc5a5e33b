"""The object-lift protocol for one simulated robot (paper section 4.3, Eq. 9).

1. Watching: the human demonstrates `demos` lifts (default 25), each in a style drawn
   from its habits (motions.py). Its motor noise (an excursion gain with SD
   `human_gain_noise` per lift, and a lag per arm) makes some lifts miss the goal state. The robot
   sees the human's joint angles with sensor noise and the box pose in the world, which
   it maps through the human's frame O_h into the intermodal frame and discretises. Each
   joint-angle sequence goes to the HMM action library (Viterbi thresholding), and the
   action label updates the prior model P(a|s) and the human's forward model P_h(s'|a,s).
2. Trying: for `iterations` rounds (default 40) the robot, at its box's start state
   (mapped through O_r), picks a* = argmax P(s_goal|a,s) P(a|s) (Eq. 9, the Learner's
   Eq. 5 with one goal), using P_h while P_h has at least as many samples as P_r for
   (s, a), then P_r; log P(s_goal|a,s) is clamped at -4. It executes the action's motor
   program (the mean of the action's sequences, smoothed with a Gaussian of `smoothing`
   frames) with its own timing and gain noise, and updates P_r from the outcome.
3. Pushes: `push_train` demonstrations of each push (forward, left, right) train one HMM
   each; `push_demos` more of each are classified by Viterbi score.

A two-handed action is one whose motor program moves both arms (each shoulder or elbow
travels more than 0.3 rad).
"""

from __future__ import annotations

import math

import numpy as np

from infantsim.actions import NORMALISATIONS, ActionLibrary
from infantsim.errors import InfantsimError
from infantsim.frames import IDENTITY, Frame
from infantsim import agents, development
from infantsim.learner import Learner
from infantsim.models import WatchedAndOwnForwardModel
from infantsim.protocol import (Curve, Design, Measure, Paradigm, Published, Setting,
                                Subject, SubjectResult, parse_bool, parse_choice, parse_float,
                                parse_int, parse_list)

from .env import GOAL_STATE, N_BOX_STATES, ObjectLiftEnv, discretise
from .motions import PUSHES, STYLES, lift_program, push_program, shift, style_weights

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder


def parse_styles(key: str, text: str) -> list[str]:
    styles = [s.strip() for s in text.split(",")]
    bad = [s for s in styles if s not in STYLES]
    if bad or not styles:
        raise InfantsimError(f"--set {key}: unknown action style {bad[0] if bad else text!r}; "
                             f"styles are {', '.join(STYLES)}")
    return styles


parse_styles.accepts = "comma-separated: " + " | ".join(STYLES)

# Count bounds keep one subject within a few minutes (measured at the defaults, 13 s a
# subject): a joined demonstration retrains its HMM on all its sequences, so demos cost
# ~n^2 (100 demos ~200 s); a robot try ~0.1 s (1,000 ~2 min); a training push ~0.6 s (100
# ~1 min); a classified push ~0.08 s (1,000 ~80 s).
SETTINGS = {
    "demos": Setting(25, parse_int(0, 100), "human lift demonstrations"),
    "iterations": Setting(40, parse_int(1, 1000), "robot tries"),
    "styles": Setting(list(STYLES), parse_styles, "lift styles the human uses (comma list)"),
    # a frame's log likelihood is at most ~2.5 per dimension (the HMMs' variance floor
    # 1e-3), so +-1000 already means never join / always join: beyond is a typing slip
    "epsilon": Setting(0.0, parse_float(-1000.0, 1000.0),
                       "Viterbi threshold: normalised log likelihood for joining a model"),
    "hmm_states": Setting(5, parse_int(1, 50), "hidden states per action HMM"),
    "hmm_warm_start": Setting(False, parse_bool, "retrain a joined action HMM from its current "
                              "state means and variances (ours; false: from k-means)"),
    "normalise": Setting("frame", parse_choice(*NORMALISATIONS), "log-likelihood normalisation"),
    "sensor_noise": Setting(0.02, parse_float(0.0, 1.0), "joint-angle sensor noise SD (rad)"),
    "human_timing_noise": Setting(0.01, parse_float(0.0, 1.0), "SD of each human arm's lag (s)"),
    "human_gain_noise": Setting(0.04, parse_float(0.0, 1.0), "SD of the human's excursion gain per lift"),
    "robot_timing_noise": Setting(0.004, parse_float(0.0, 1.0), "SD of each robot arm's lag (s)"),
    "robot_gain_noise": Setting(0.003, parse_float(0.0, 1.0), "SD of each robot arm's excursion gain"),
    "human_grip": Setting(3.0, parse_float(0.0, 100.0), "human grip force per hand (box weights)"),
    "robot_grip": Setting(0.8, parse_float(0.0, 100.0), "robot grip force per hand (box weights)"),
    "human_torque": Setting(3.0, parse_float(0.0, 100.0), "human grip torque (box weight x half width)"),
    "robot_torque": Setting(0.5, parse_float(0.0, 100.0), "robot grip torque (box weight x half width)"),
    "smoothing": Setting(2.0, parse_float(0.0, 20.0), "Gaussian smoothing of motor programs (frames)"),
    # the table is a few units wide: +-100 keeps every placement, refuses an overflow
    "robot_offset": Setting([2.0, 0.3], parse_list(parse_float(-100.0, 100.0), 2),
                            "robot workspace origin in the world"),
    "robot_scale": Setting(0.6, parse_float(0.05, 20.0), "robot workspace scale"),
    "map_frames": Setting(True, parse_bool, "map observed states through O_h and O_r"),
    "max_actions": Setting(32, parse_int(2, 1000), "capacity of the action library"),
    "push_train": Setting(5, parse_int(1, 100), "training pushes per direction"),
    "push_demos": Setting(20, parse_int(1, 1000), "classified pushes per direction"),
    # no schedule here: the protocol is the experience. Every term is always used (Eq. 5
    # and Eq. 9 as written); the stage is measured from what was learned
    **{k: development.MODE_SETTINGS[k] for k in ("development", "prior_odds")},
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the robot: bayesian (the toolkit's Learner, Eq. 9), random, "
                       "cloning, qlearning, an installed learner or package.module:Class "
                       "(docs/learners.md)"),
}

MEASURES = (
    Measure("actions_discovered", "number of action models in the library", "count", 0),
    Measure("starts_one_handed", "1 if the robot's first try is a one-handed action", "binary"),
    Measure("switch_iteration", "first robot iteration that uses a two-handed action", "count", 1),
    Measure("robot_success_rate", "success rate over the last 20 iterations", "proportion"),
    Measure("push_classification_accuracy", "Viterbi classification of push-forward, "
            "push-left and push-right demonstrations", "proportion"),
)

DESIGN = Design(
    measures=MEASURES,
    study="Shon et al. (2007), humanoid object lift (section 4.3, Figs. 8-9)",
    participant="robot",
    published=(
        Published("actions_discovered", 8, "E", source="Shon et al. 2007, section 4.3 (25 demonstrations)",
                  requires={"demos": 25}),
        Published("switch_iteration", 14, "E", source="Shon et al. 2007, Fig. 8"),
        Published("push_classification_accuracy", 1.0, "E", source="Shon et al. 2007, Fig. 9 (60/60)"),
    ),
    curves=(Curve("robot", "iteration", "success"), Curve("robot", "iteration", "chose_two_handed")),
)


def make_env(p: dict) -> ObjectLiftEnv:
    robot = Frame(tuple(p["robot_offset"]), 0.0, (p["robot_scale"], p["robot_scale"]))
    return ObjectLiftEnv(robot_frame=robot, human_grip=p["human_grip"], human_torque=p["human_torque"],
                         robot_grip=p["robot_grip"], robot_torque=p["robot_torque"],
                         sensor_noise=p["sensor_noise"])


def two_handed(program: np.ndarray, threshold: float = 0.3) -> bool:
    travel = np.abs(program - program[0]).max(axis=0)
    return bool(travel[:2].max() > threshold and travel[2:].max() > threshold)


def motor_program(library: ActionLibrary, a: int, smoothing: float) -> np.ndarray:
    proto = library.prototype(a)
    if smoothing <= 0:
        return proto
    from scipy.ndimage import gaussian_filter1d    # here: importing scipy.ndimage takes ~0.2 s
    return gaussian_filter1d(proto, smoothing, axis=0, mode="nearest")


def _seed(rng) -> int:
    return int(rng.integers(2**31))


class LiftBayesian(agents.BayesianLearner):
    """The robot's Learner behind the learner protocol (`infantsim.agents`): a watched lift
    also counts in the human's forward model P_h, its own try in P_r, and its choice is
    Eq. 9's a* = argmax over the `n_known` actions of its library."""

    def attach(self, learner, n_known: int = 0) -> "LiftBayesian":
        super().attach(learner)
        self.n_known = n_known
        return self

    def watch(self, observations, actions, goal):
        self.learner.watch(observations, actions, goal)
        self.learner.forward.human.update(observations[:1], actions, observations[1:])
        self.learner.model_changed()

    def begin_trial(self, goal):
        self.goal = goal

    def act(self, observation):
        return int(np.argmax(self.learner.action_posterior(observation, GOAL_STATE, 0)[:self.n_known]))

    def felt(self, observations, actions):
        self.learner.forward.robot.update(observations[:1], actions, observations[1:])
        self.learner.model_changed()


def _agent(who, n_known: int = 0):
    """A bare Learner (the replication passes one) behind `LiftBayesian`, or the learner."""
    return LiftBayesian().attach(who, n_known) if isinstance(who, Learner) else who


def watch(env: ObjectLiftEnv, learner, library: ActionLibrary, p: dict, frame_h: Frame,
          rng: np.random.Generator) -> list[dict]:
    """Phase 1: the robot watches the human's lifts (each seen as its box states before
    and after, and the library's label of the motion: `watch([s0, s1], [a], 0)`)."""
    agent = _agent(learner)
    styles, weights = p["styles"], style_weights(p["styles"])
    rest = lift_program(STYLES[0])[0]
    trials = []
    for i in range(p["demos"]):
        style = styles[int(rng.choice(len(styles), p=weights))]
        gain = rng.normal(1, p["human_gain_noise"])      # lifts higher or lower as a whole
        program = shift(lift_program(style), rng.normal(0, p["human_timing_noise"], 2), (gain, gain))
        obs, _ = env.reset(seed=_seed(rng), options={"instructor_start": program[0],
                                                     "learner_start": rest})
        s0 = discretise(frame_h.pose_to_local(obs["learner"][11:14]))
        seq = []
        for row in program:
            obs, *_ = env.step({"instructor": row})
            seq.append(obs["learner"][7:11])
        s1 = discretise(frame_h.pose_to_local(obs["learner"][11:14]))
        a, new, score = library.observe(np.array(seq))
        if a >= p["max_actions"]:
            raise InfantsimError(f"more than max_actions = {p['max_actions']} actions; raise --set max_actions")
        agent.watch([s0, s1], [a], 0)
        trials.append({"phase": "demonstration", "iteration": i + 1, "style": style, "action": a + 1,
                       "new_action": new, "viterbi_score": score, "success": s1 == GOAL_STATE})
    return trials


def _models(learner: Learner, s0: int, a: int) -> dict:
    """What the Bayesian Learner's own models say of action a at s0 (the trial rows)."""
    fwd = learner.forward
    return {"model": "human" if fwd.uses_human(s0, a) else "robot",
            "n_human": fwd.human.samples(s0, a), "n_robot": fwd.robot.samples(s0, a),
            "prior_loglik": math.log(learner.prior.prob(s0, a)),
            "forward_loglik": math.log(fwd.prob(s0, a, GOAL_STATE))}


def try_lifts(env: ObjectLiftEnv, learner, library: ActionLibrary, p: dict,
              frame_r: Frame, rng: np.random.Generator):
    """Phase 2: the robot chooses (the Bayesian Learner by Eq. 9) and learns P_r from its
    own tries (`felt([s0, s1], [a])`; a learner that takes a reward gets 1 for the lift).
    The actions are the library's (`Discrete(len(library))`). The rows log the Learner's
    own models only for the Bayesian Learner.

    Returns (per-iteration rows, chosen actions, successes, two-handedness per action)."""
    agent = _agent(learner, len(library))
    own = isinstance(agent, LiftBayesian)
    space = agents.Discrete(len(library)) if not own else None
    feedback = getattr(agent, "reward", None)
    programs = [motor_program(library, a, p["smoothing"]) for a in range(len(library))]
    hands2 = [two_handed(pr) for pr in programs]
    rows, chosen, success = [], [], []
    for it in range(1, p["iterations"] + 1):
        obs, _ = env.reset(seed=_seed(rng))
        s0 = discretise(frame_r.pose_to_local(obs["learner"][4:7]))
        agent.begin_trial(0)
        a_star = agent.act(s0)                                   # Eq. 9 for the Learner
        if not own:
            a_star = agents.check_action(agent.spec, a_star, space)
        for a in range(len(library)):
            rows.append({"phase": "robot", "iteration": it, "action": a + 1,
                         "two_handed": hands2[a], **(_models(agent.learner, s0, a) if own else {}),
                         "chosen": a == a_star})
        program = shift(programs[a_star], rng.normal(0, p["robot_timing_noise"], 2),
                        rng.normal(1, p["robot_gain_noise"], 2))
        obs, _ = env.reset(seed=_seed(rng), options={"learner_start": program[0],
                                                     "instructor_start": lift_program(STYLES[0])[0]})
        for row in program:
            obs, *_ = env.step({"learner": row})
        s1 = discretise(frame_r.pose_to_local(obs["learner"][4:7]))
        agent.felt([s0, s1], [a_star])
        ok = s1 == GOAL_STATE
        if feedback is not None:
            feedback(s0, a_star, float(ok), s1, True)
        rows[-len(library) + a_star].update(success=ok, chose_two_handed=hands2[a_star])
        chosen.append(a_star)
        success.append(ok)
    return rows, chosen, success, hands2


def push_sequences(direction: str, n: int, p: dict, rng) -> list[np.ndarray]:
    base = push_program(direction)
    out = []
    for _ in range(n):
        lag = rng.normal(0, p["human_timing_noise"])
        prog = shift(np.concatenate([base, base], axis=1), (lag, lag),
                     (rng.normal(1, p["human_gain_noise"]),) * 2)[:, :2]
        out.append(prog + rng.normal(0, p["sensor_noise"], prog.shape))
    return out


def classify_pushes(p: dict, rng) -> float:
    train = [push_sequences(d, p["push_train"], p, rng) for d in PUSHES]
    lib = ActionLibrary.from_labelled(train, n_states=p["hmm_states"], normalise=p["normalise"],
                                      seed=_seed(rng))
    hits = total = 0
    for k, d in enumerate(PUSHES):
        for seq in push_sequences(d, p["push_demos"], p, rng):
            hits += lib.classify(seq) == k
            total += 1
    return hits / total


def frames_for(env: ObjectLiftEnv, p: dict) -> tuple[Frame, Frame]:
    if p["map_frames"]:
        return env.frames["instructor"], env.frames["learner"]
    return IDENTITY, IDENTITY


def new_learner(p: dict, stage: int | None) -> Learner:
    fwd = WatchedAndOwnForwardModel(N_BOX_STATES, p["max_actions"])
    return Learner(N_BOX_STATES, p["max_actions"], 1, fwd, stage,
                   prior_odds=p.get("prior_odds", 1.0), gate="none")


def new_agent(p: dict, subject: Subject):
    """The learner named by `learner` (None: the Bayesian Learner), born with its own
    generator. Its observations are the box's discretised states, its actions the
    library's (known only from watched lifts: `Discrete(max_actions)` at birth)."""
    if p["learner"] == agents.DEFAULT:
        return None
    spaces = {"observation": agents.Discrete(N_BOX_STATES), "action": agents.Discrete(p["max_actions"]),
              "n_goals": 1, "n_states": N_BOX_STATES, "goal_state": GOAL_STATE,
              "repertoire": "watched"}
    return agents.new(p["learner"], NAME, spaces, subject.seed)


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    env = make_env(p)
    frame_h, frame_r = frames_for(env, p)
    agent = new_agent(p, subject)
    learner = new_learner(p, subject.stage) if agent is None else agent
    library = ActionLibrary(p["epsilon"], p["hmm_states"], p["normalise"], seed=_seed(rng),
                            warm_start=p["hmm_warm_start"])
    trials = watch(env, learner, library, p, frame_h, rng)
    if len(library) == 0:
        measures = dict.fromkeys(m.name for m in MEASURES)
        measures.update(actions_discovered=0, push_classification_accuracy=classify_pushes(p, rng))
        return SubjectResult({k: (np.nan if v is None else v) for k, v in measures.items()}, trials)
    rows, chosen, success, hands2 = try_lifts(env, learner, library, p, frame_r, rng)
    trials += rows
    two = [i + 1 for i, a in enumerate(chosen) if hands2[a]]
    measures = {
        "actions_discovered": len(library),
        "starts_one_handed": float(not hands2[chosen[0]]),
        "switch_iteration": float(two[0]) if two else np.nan,
        "robot_success_rate": float(np.mean(success[-20:])),
        "push_classification_accuracy": classify_pushes(p, rng),
    }
    if development.is_experience(p) and agent is None:
        measures.update(development.Milestones().record(learner))
    return SubjectResult(measures, trials)



TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`)
    "phase": ("text", "", "demonstration (a watched human lift) or robot (one of its actions at "
              "one of its tries)"),
    "iteration": ("integer", "", "the demonstration or the robot's try"),
    "style": ("text", "", "the human's lifting style"),
    "action": ("integer", "", "the action's label in the HMM library, from 1"),
    "new_action": ("boolean", "", "this demonstration added an action to the library"),
    "viterbi_score": ("number", "", "the log likelihood of the motion under its action's HMM"),
    "success": ("boolean", "", "the box reached the goal state"),
    "two_handed": ("boolean", "", "the action uses both hands"),
    "model": ("text", "", "which forward model the Bayesian robot used: human or robot"),
    "n_human": ("number", "", "watched outcomes of the action at this state"),
    "n_robot": ("number", "", "its own outcomes of the action at this state"),
    "prior_loglik": ("number", "", "log P(a | s), the prior model"),
    "forward_loglik": ("number", "", "log P(goal | s, a), the forward model"),
    "chosen": ("boolean", "", "the action it chose at this try"),
    "chose_two_handed": ("boolean", "", "the action it chose uses both hands"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Object lift: a robot learns a lift by watching a human, then by trying",
    reference="Shon, Storz, Meltzoff & Rao (2007), section 4.3, Eq. 9, Figs. 8-10",
    conditions={"frames_differ": {}, "same_frame": {"robot_offset": [0.0, 0.0], "robot_scale": 1.0}},
    default_conditions=("frames_differ", "same_frame"),
    default_ages=(18.0,),
    default_n=20,
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    replicate="infantsim.paradigms.object_lift.replicate:replicate",
    demo="infantsim.paradigms.object_lift.replicate:demo",
    # the paradigm's own perception (the HMM library), the same whoever the robot is
    internal_measures=("actions_discovered", "push_classification_accuracy"),
    trial_columns=TRIAL_COLUMNS,
)
