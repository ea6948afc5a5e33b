"""The earlier maturation protocol of failed intent, kept as a named alternative:
`--set development=maturation --set protocol=familiarisation`. By default the maturation
account runs the shared protocol (`experience.py`) and differs from experience only in
its gating. Here, instead, the age timeline gives the stage, and the stage rule and the
Like-Me label rule (`LIKE_ME`) decide what the infant does; that is what this protocol
claims, so only here may they.

1. Familiarisation (before the test): the infant watches adults on toys of each kind
   (`familiar_acts` target acts and as many manipulations, in random order) and learns,
   with the one Learner, the prior model P(a|s,g), the state model P(s|g) and the goal
   prior P(g) over two goals: the toy's target end state, or none (just handling). Its
   own play gives it the forward model P(s'|s,a). States are the toy's kind and the
   hand's distance to the toy's goal site (4 bins); actions are the hand's motion
   relative to it (towards, still, away), sampled every 0.1 s.
2. Demonstration (by condition): the instructor's programs run in pymunk. The infant
   infers intent with Eq. 6-8 accumulated over what it watched (the IntentTracker). The
   Like-Me rule: it attributes goals only to a demonstrator whose body it can map onto
   its own (a hand, `LIKE_ME`); for a device the posterior stays at its prior.
3. Response, about 20 s per toy: the stage decides what the infant does, never the
   condition.
   * Stage 4 (it has P(g)): if P(target | watched) > 0.5, it re-enacts the inferred goal
     through its own motor models (a second Learner over its programs for the toy, target
     act or manipulation: the forward model from its own tries in play, the prior from the
     adults it watched), choosing the program by Eq. 5 towards the toy's target state.
   * Below stage 4: it re-enacts the end state it saw reached, if the toy was seen in its
     target state; otherwise it repeats the surface movement it saw.
   * Otherwise it plays: `play_attempts` attempts, each its target act with probability
     `play_target_rate`, else a manipulation.
   Every act runs in pymunk with the infant's motor noise; the detector scores it.
"""

from __future__ import annotations

import numpy as np

from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.protocol import Subject, SubjectResult, counterbalanced

from .acts import (DEMOS, FAILED, HUMAN_GRIP, INFANT_GRIP, MANIPULATE, PERIOD, SLIP_GRIP, TARGET,
                   THRESHOLDS, noisy, sweep_measure)
from .env import FailedIntentEnv, perform
from .toys import TOYS, Scene

BINS = 4
N_STATES, N_ACTIONS, N_GOALS = len(TOYS) * BINS, 3, 2   # toy kind x distance bin; towards/still/away; target/none
TARGET_GOAL, NO_GOAL = 0, 1
LIKE_ME = {"hand"}                          # bodies the infant can map onto its own


def perceive(scene: Scene, hand_path) -> tuple[list[int], list[int]]:
    """States (the toy's kind x the hand's distance bin to its goal site) and actions
    (towards/still/away), per 0.1 s: what is learned is about objects of that kind."""
    gx, gy = scene.goal_site
    base = TOYS.index(scene.toy) * BINS
    d = [np.hypot(x - gx, y - gy) for x, y in hand_path[::4]]
    states = [base + (0 if v < 0.03 else 1 if v < 0.07 else 2 if v < 0.15 else 3) for v in d]
    actions = [0 if b - a < -0.004 else 2 if b - a > 0.004 else 1 for a, b in zip(d, d[1:])]
    return states, actions


def act(toy: str, frames, grip: float) -> tuple[bool, list]:
    s = Scene(toy)
    path = s.run(frames, grip)
    return s.target_act(), path


PROGRAMS = ("target", "manipulate")       # the infant's own motor programs for a toy


def motor_state(toy: str, reached: bool = False) -> int:
    """The toy as the infant's motor models see it: untouched, or in its target state."""
    return 2 * TOYS.index(toy) + int(reached)


def familiarise(learner: Learner, p: dict, rng, motor: Learner | None = None) -> None:
    """Watch adults on toys of each kind (intent models), and try one's own programs on
    them (the motor models: P(end state | program) and P(program | toy, goal))."""
    for toy in TOYS:
        kinds = ["target"] * p["familiar_acts"] + ["manipulate"] * p["familiar_acts"]
        for k in rng.permutation(kinds):
            frames = TARGET[toy] if k == "target" else MANIPULATE[toy]
            ok, path = act(toy, noisy(frames, rng, 0.004), HUMAN_GRIP)
            states, actions = perceive(Scene(toy), path)
            goal = TARGET_GOAL if k == "target" else NO_GOAL
            learner.watch(states, actions, goal)
            learner.observe_goal(goal)
            learner.learn_forward(states[:-1], actions, states[1:])
            if motor is not None:
                motor.watch([motor_state(toy), motor_state(toy, ok)], [PROGRAMS.index(k)], goal)
        if motor is not None:
            for _ in range(p.get("own_tries", 2)):
                for a, k in enumerate(PROGRAMS):
                    frames = TARGET[toy] if k == "target" else MANIPULATE[toy]
                    ok, _ = act(toy, noisy(frames, rng, p["motor_noise"]), INFANT_GRIP)
                    motor.learn_forward([motor_state(toy)], [a], [motor_state(toy, ok)])


def infer(learner: Learner, paths, toy: str, body: str) -> float:
    """P(target goal | what was watched); the Like-Me rule gates goal attribution."""
    tracker = learner.intent_tracker()
    post = np.exp(np.array(learner.goal_logprior()))
    post = post / post.sum()
    if body not in LIKE_ME:
        return float(post[TARGET_GOAL])
    for path in paths:
        states, actions = perceive(Scene(toy), path)
        for s, a, s2 in zip(states[:-1], actions, states[1:]):
            post = tracker.update(s, a, s2)
    return float(post[TARGET_GOAL])


def run_maturation(subject: Subject) -> SubjectResult:
    """The earlier protocol (`protocol=familiarisation`, under `development=maturation`):
    familiarisation on the test toys, the Like-Me label rule and the stage rule decide
    what the infant does."""
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    learner = Learner(N_STATES, N_ACTIONS, N_GOALS, TabularForwardModel(N_STATES, N_ACTIONS, 0.1),
                      subject.stage)
    motor = Learner(2 * len(TOYS), len(PROGRAMS), N_GOALS,
                    TabularForwardModel(2 * len(TOYS), len(PROGRAMS), 0.1), subject.stage)
    familiarise(learner, p, rng, motor)
    env = FailedIntentEnv(max_cycles=10**9)            # the test session, through the env
    demo = DEMOS[p["demonstration"]]
    body = p["demonstrator"]
    measures, trials, total = {}, [], 0
    order = counterbalanced(TOYS, p.get("counterbalance", "none"), subject.position)
    for place, toy in enumerate(order, 1):
        paths, seen_target = [], False
        if demo is not None:
            programs = {"target": [("target", TARGET[toy])] * 3, "failed": FAILED[toy],
                        "manipulate": [("manipulate", MANIPULATE[toy])] * 3}[demo]
            for kind, frames in programs:
                ok, seen = perform(env, "instructor", toy, noisy(frames, rng, 0.002),
                                   SLIP_GRIP if kind == "slip" else HUMAN_GRIP, body)
                paths.append([(x, y) for x, y, *_ in seen])
                seen_target = seen_target or ok
        p_goal = infer(learner, paths, toy, body) if demo is not None else np.nan
        # what the infant does: its stage decides
        if learner.uses_goal_prior and demo is not None and p_goal > p["threshold"]:
            # through its own forward model and prior: Eq. 5 towards the toy's target state
            post = motor.action_posterior(motor_state(toy), motor_state(toy, True), TARGET_GOAL)
            plan, why = [PROGRAMS[int(np.argmax(post))]] * 3, "re-enacts the inferred goal"
        elif not learner.uses_goal_prior and seen_target:
            plan, why = ["target"] * 3, "re-enacts the end state it saw"
        elif not learner.uses_goal_prior and demo is not None and body in LIKE_ME:
            plan, why = ["copy"] * 3, "repeats the movement it saw"
        else:
            plan = ["target" if rng.random() < p["play_target_rate"] else "manipulate"
                    for _ in range(p["play_attempts"])]
            why = "plays"
        t, latency, done = 2.0, np.nan, False
        for k, kind in enumerate(plan):
            frames = {"target": TARGET[toy], "manipulate": MANIPULATE[toy],
                      "copy": (programs[k % len(programs)][1] if demo else MANIPULATE[toy])}[kind]
            grip = SLIP_GRIP if kind == "copy" and demo == "failed" and programs[k % 3][0] == "slip" else INFANT_GRIP
            ok, _ = perform(env, "learner", toy, noisy(frames, rng, p["motor_noise"]), grip)
            if ok and not done and t <= PERIOD:
                latency, done = t + frames[-1].t, True
            t += frames[-1].t + 2.0
            if done or t > PERIOD:
                break
        measures[f"target_act_{toy}"] = float(done)
        measures[f"latency_{toy}"] = latency
        total += done
        trials.append({"toy": toy, "position": place, "p_target_goal": p_goal, "response": why, "target_act": done,
                       "latency": latency, "demonstration_reached_target": seen_target})
    measures["target_acts"] = float(total)
    # the threshold sweep belongs to the experience account's decision: not applicable
    measures.update({sweep_measure(th): float("nan") for th in THRESHOLDS})
    return SubjectResult(measures, trials)
