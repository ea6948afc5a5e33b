"""Failed intent from experience (`development=experience`, the default).

An infant of age A has lived A months of the experience schedule (`infantsim.development`)
before the test, on familiarisation toys only (`toys.FAMILIAR`: blocks to put on platforms
or into cups, their geometry drawn anew each time). It never sees the five test toys, or
their target acts, before the test.

What it learns, with the one Learner:
* watched actions: an adult completes a familiar toy's act (share `adult_goal_rate`) or
  handles it. States generalise across toys: the hand's distance to the toy's site (7
  bins) x the moved part's distance to the site (6 bins) x whether the hand holds it x
  the quadrant of the hand around the site: 336 states. Actions: the hand moves towards
  the site, stays, or moves away (every 0.1 s). So the prior model P(a|s,g) and the
  state model P(s|g) are about hands, parts and sites, not about any one toy. Goals: the
  part at its site (target) or none (handling); goals are object states, so P(g) is over
  every state (goal_space = 336) for the evidence criterion.
* watched goal choices: one count of P(g) each (what the adult was seen to choose).
* object play: own tries of its two motor programs on familiar toys, carry (the part to
  the site) and handle. They teach the forward model of its own hand (egocentric, as in
  the maze: a command moves the hand a bin nearer, leaves it, or a bin away; `HandBody`),
  and its motor models: P(part at site | program) and, from the watched adults,
  P(program | goal).
* babbling: its own arm's postures, seen and felt. They teach its body model: how much
  the lengths of its own limbs seem to vary (perception noise; its limbs are rigid).

At the test, on each novel toy:
1. Like me. The demonstrator's body is perceived from the scene: three points per frame
   (a hand's shoulder, elbow and hand; a device's rail end, carriage and effector). The
   correspondence rho = exp(-dev^2 / (2 sigma_own^2)) says how well the infant's own body
   model, a chain of rigid links, reproduces the watched motion: dev is the RMS relative
   change of the watched link lengths, sigma_own that of its own limbs in babbling.
   Without babbling there is no body model, and rho = 0.
2. Intent, Eq. 6-8. The goal posterior from the watched attempts (`intent`): by default
   the learner's own model of what it watched, the per-step terms of Eq. 8 multiplied
   over the steps with P(g) once (`product`); `per_step` averages the per-step posteriors
   instead (as the paper's Fig. 4c does over epochs), and `accumulated` is the
   IntentTracker variant, which counts P(s|g) only for the first state. Only an agent has
   goals; a thing moves for no goal, so P(target | watched) = rho x P(target | Eq. 8).
3. Response, about 20 s. If P(target | watched) > `threshold`, the infant pursues the target
   through its own motor models: Eq. 5 picks the program most likely to bring the part to
   the site, argmax P(at site | program) P(program | target). Otherwise its goal is none,
   and it plays: it handles the toy, `play_attempts` times. Carrying needs a destination,
   and only a goal gives one, so without a goal the infant does not carry the part
   anywhere in particular. With no demonstration there is nothing to infer, and it
   plays. The response is
   also scored at every threshold of `THRESHOLDS` (the sweep), from the same physics.

The means of carrying are the infant's own skill, written as the adult's target-act
keyframes of that toy (grip the part, take it to the site) with the infant's motor noise;
what the infant must infer is whether to use it.
"""

from __future__ import annotations

import math

import numpy as np

from infantsim import development
from infantsim.learner import Learner, Trajectory
from infantsim.models import EgocentricForwardModel, TabularForwardModel
from infantsim.protocol import Subject, SubjectResult, counterbalanced

from .acts import (DEMOS, FAILED, HUMAN_GRIP, INFANT_GRIP, MANIPULATE, PERIOD, SLIP_GRIP, TARGET,
                   THRESHOLDS, familiar_manipulate, familiar_target, noisy, sweep_measure)
from .env import FailedIntentEnv, perform
from .toys import FAMILIAR, PART_SITE, TOYS, FamiliarToy, Scene

HAND_BINS = (0.015, 0.03, 0.05, 0.08, 0.12, 0.18)   # m, the hand's distance to the site
PART_BINS = (0.01, 0.02, 0.04, 0.07, 0.11)          # m, the moved part's distance to it
N_STATES = (len(HAND_BINS) + 1) * (len(PART_BINS) + 1) * 2 * 4   # x held x quadrant
N_ACTIONS, N_GOALS, TARGET_GOAL, NO_GOAL = 3, 2, 0, 1
CARRY, HANDLE = 0, 1                        # the infant's own motor programs
POINT_NOISE = 0.003                         # SD (m) of seeing a body point
OWN_ARM = (0.15, 0.12)                      # the infant's upper arm and forearm (m)
ADULT_ARM, SHOULDER = (0.32, 0.30), (-0.45, 0.40)
RAIL = (-0.5, 0.45)                         # the device: a carriage on a rail, a rod down


def perceive(seen, site) -> Trajectory:
    """Generic states and actions, every 0.1 s, from (hand x, y, part x, y, held) frames:
    the hand's distance to the site, the part's, whether the hand holds the part, and the
    quadrant (above or below, left or right of the site) the hand is in."""
    f = np.array(seen[::4], dtype=float)
    x, y, px, py, held = f.T
    dh = np.hypot(x - site[0], y - site[1])
    dp = np.hypot(px - site[0], py - site[1])
    code = np.searchsorted(HAND_BINS, dh) * (len(PART_BINS) + 1) + np.searchsorted(PART_BINS, dp)
    quad = 2 * (y >= site[1]) + (x >= site[0])
    states = ((code * 2 + held.astype(int)) * 4 + quad).tolist()
    step = np.diff(dh)
    actions = np.where(step < -0.004, 0, np.where(step > 0.004, 2, 1)).tolist()
    return Trajectory(states, actions)


class HandBody:
    """The infant's own hand in these states, for an egocentric forward model (as in the
    maze): a command moves the hand one distance bin nearer the site, leaves it, or moves
    it one bin away (effects 0, 1, 2); the rest of the state stays. A transition that
    changes more is not a single effect and is not learned from."""

    n_effects = 3
    HAND = (len(PART_BINS) + 1) * 2 * 4       # the stride of the hand bin in a state code

    def apply(self, s: int, e: int) -> int:
        h = s // self.HAND + (e - 1)
        return s if not 0 <= h <= len(HAND_BINS) else s + (e - 1) * self.HAND

    def effect(self, s: int, s_next: int) -> int:
        return int(self.effects(np.array([s]), np.array([s_next]))[0])

    def effects(self, s, s_next) -> np.ndarray:
        s, s_next = np.asarray(s), np.asarray(s_next)
        d, rest = s_next // self.HAND - s // self.HAND, s_next % self.HAND == s % self.HAND
        return np.where(rest & (np.abs(d) <= 1), d + 1, -1)


def act(toy, frames, grip: float):
    s = Scene(toy)
    s.run(frames, grip)
    return s.target_act(), s


def body_points(seen, body: str, rng) -> np.ndarray:
    """The demonstrator's body as seen, (frames, 3 points, 2): an adult arm (shoulder,
    elbow by inverse kinematics, hand) or a device (rail end, carriage, effector)."""
    hand = np.array([(x, y) for x, y, *_ in seen])
    if body == "hand":
        base = np.broadcast_to(np.array(SHOULDER), hand.shape)
        l1, l2 = ADULT_ARM
        v = hand - base
        d = np.clip(np.linalg.norm(v, axis=1), 1e-6, l1 + l2 - 1e-6)
        ang = np.arctan2(v[:, 1], v[:, 0]) + np.arccos(np.clip((l1**2 + d**2 - l2**2) / (2 * l1 * d), -1, 1))
        mid = base + l1 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        hand = base + v / np.linalg.norm(v, axis=1, keepdims=True) * np.minimum(
            np.linalg.norm(v, axis=1, keepdims=True), l1 + l2)
    else:
        base = np.broadcast_to(np.array(RAIL), hand.shape)
        mid = np.stack([hand[:, 0], np.full(len(hand), RAIL[1])], axis=1)
    pts = np.stack([base, mid, hand], axis=1)
    return pts + rng.normal(0.0, POINT_NOISE, pts.shape)


def link_deviation(points: np.ndarray) -> np.ndarray:
    """Per frame, the largest relative change of a link's length from its median."""
    lengths = np.linalg.norm(np.diff(points, axis=1), axis=2)          # frames x 2
    return np.abs(lengths / np.median(lengths, axis=0) - 1.0).max(axis=1)


class BodyModel:
    """What babbling teaches the infant about its own body: its limbs seen and felt, and
    how much their lengths seem to vary (sigma_own, the RMS relative deviation)."""

    def __init__(self):
        self.sq, self.n = 0.0, 0

    def babble(self, n: int, rng) -> None:
        if n <= 0:
            return
        base = np.zeros((n, 2))
        ang = rng.uniform(-1.5, 1.5, n)
        elbow = base + OWN_ARM[0] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        ang2 = ang + rng.uniform(0.0, 2.6, n)
        hand = elbow + OWN_ARM[1] * np.stack([np.cos(ang2), np.sin(ang2)], axis=1)
        pts = np.stack([base, elbow, hand], axis=1) + rng.normal(0.0, POINT_NOISE, (n, 3, 2))
        lengths = np.linalg.norm(np.diff(pts, axis=1), axis=2)
        dev = np.abs(lengths / np.array(OWN_ARM) - 1.0).max(axis=1)
        self.sq += float((dev ** 2).sum())
        self.n += n

    @property
    def sigma(self) -> float | None:
        return math.sqrt(self.sq / self.n) if self.n >= 2 else None

    def correspondence(self, points: np.ndarray) -> float:
        """rho in [0, 1]: how well a body like its own reproduces the watched motion."""
        sigma = self.sigma
        if sigma is None or sigma <= 0.0:
            return 0.0
        dev = float(np.sqrt(np.mean(link_deviation(points) ** 2)))
        return math.exp(-0.5 * (dev / sigma) ** 2)


def new_learners(p: dict) -> tuple[Learner, Learner]:
    kw = development.learner_options(p)
    learner = Learner(N_STATES, N_ACTIONS, N_GOALS, EgocentricForwardModel(HandBody(), N_ACTIONS, 0.1),
                      None, goal_space=N_STATES, **kw)
    motor = Learner(2, 2, N_GOALS, TabularForwardModel(2, 2, 0.1), None, **kw)
    return learner, motor


def familiar_act(toy: FamiliarToy, carry: bool, noise: float, grip: float, rng):
    """A carry (the part to its site) or a handling of a familiarisation toy, perceived:
    (done, states, actions)."""
    frames = familiar_target(toy) if carry else familiar_manipulate(toy)
    ok, scene = act(toy, noisy(frames, rng, noise), grip)
    return ok, *perceive(scene.seen, scene.part_site)


def live(p: dict, age: float, rng) -> tuple[Learner, Learner, BodyModel, dict]:
    """The infant's months before the test, on familiarisation toys only."""
    learner, motor = new_learners(p)
    body, marks = BodyModel(), development.Milestones()
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        body.babble(got["babbling"], rng)
        for _ in range(got["watched_actions"]):
            toy = FamiliarToy.draw(FAMILIAR[int(rng.integers(len(FAMILIAR)))], rng)
            goal = TARGET_GOAL if rng.random() < p["adult_goal_rate"] else NO_GOAL
            ok, states, actions = familiar_act(toy, goal == TARGET_GOAL, 0.004, HUMAN_GRIP, rng)
            learner.watch(states, actions, goal)
            motor.watch([0, int(ok)], [CARRY if goal == TARGET_GOAL else HANDLE], goal)
        for _ in range(got["watched_goals"]):
            learner.observe_goal(TARGET_GOAL if rng.random() < p["adult_goal_rate"] else NO_GOAL)
        for _ in range(got["object_play"]):
            toy = FamiliarToy.draw(FAMILIAR[int(rng.integers(len(FAMILIAR)))], rng)
            prog = int(rng.integers(2))
            ok, states, actions = familiar_act(toy, prog == CARRY, p["motor_noise"], INFANT_GRIP, rng)
            learner.learn_forward(states[:-1], actions, states[1:])
            motor.learn_forward([0], [prog], [int(ok)])
        marks.check(learner, month_end)
    return learner, motor, body, marks.record(learner)


def intent(learner: Learner, watched, how: str) -> float:
    """P(target | the watched attempts) by Eq. 6-8: the mean of the per-step posteriors
    (per_step; the paper's Fig. 4c averages them over epochs), the learner's own model of
    the watched steps as independent draws, P(g) prod_t P(a_t|s_t,g) P(s_t|g) (product),
    or the accumulated variant that counts the state model once (accumulated)."""
    if how == "accumulated":
        tracker, post = learner.intent_tracker(), None
        for states, actions in watched:
            for s, a, s2 in zip(states[:-1], actions, states[1:]):
                post = tracker.update(s, a, s2)
        return 0.5 if post is None else float(post[TARGET_GOAL])
    steps = [learner.intent_trajectory(states, actions) for states, actions in watched
             if len(states) > 1]
    if not steps:
        return 0.5
    if how == "per_step":
        return float(np.concatenate(steps)[:, TARGET_GOAL].mean())
    return float(learner.goal_posterior_product(watched)[TARGET_GOAL])


def respond(env: FailedIntentEnv, toy: str, plan: list[int], p: dict, rng) -> tuple[bool, float]:
    """Run a response period through the env: the infant's attempts on its copy of the
    toy, 2 s apart, until the target act or 20 s."""
    t, latency, done = 2.0, float("nan"), False
    for prog in plan:
        frames = TARGET[toy] if prog == CARRY else MANIPULATE[toy]
        ok, _ = perform(env, "learner", toy, noisy(frames, rng, p["motor_noise"]), INFANT_GRIP)
        if ok and t <= PERIOD:
            return True, t + frames[-1].t
        t += frames[-1].t + 2.0
        if t > PERIOD:
            break
    return done, latency


def run_experience(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    learner, motor, body, dev = live(p, subject.age_months, rng)
    env = FailedIntentEnv(max_cycles=10**9)            # the test session, through the env
    demo, who = DEMOS[p["demonstration"]], p["demonstrator"]
    # the motor program Eq. 5 picks towards the part at its site
    pursue = int(np.argmax(motor.action_posterior(0, 1, TARGET_GOAL)))
    measures, trials = {}, []
    totals = {t: 0 for t in THRESHOLDS}
    total = 0
    order = counterbalanced(TOYS, p.get("counterbalance", "none"), subject.position)
    for place, toy in enumerate(order, 1):
        watched, rho, p_goal = [], float("nan"), float("nan")
        if demo is not None:
            programs = {"target": [("target", TARGET[toy])] * 3, "failed": FAILED[toy],
                        "manipulate": [("manipulate", MANIPULATE[toy])] * 3}[demo]
            pts = []
            for kind, frames in programs:
                _, seen = perform(env, "instructor", toy, noisy(frames, rng, 0.002),
                                  SLIP_GRIP if kind == "slip" else HUMAN_GRIP, who)
                watched.append(perceive(seen, PART_SITE[toy]))
                pts.append(body_points(seen, who, rng))
            rho = body.correspondence(np.concatenate(pts))
            p_goal = rho * intent(learner, watched, p["intent"])
        # both possible responses have their own streams, so every threshold of the
        # sweep is scored from the same physics; a response that no threshold would
        # choose is not run (its stream is drawn all the same)
        plans = {"pursue": [pursue] * 3,
                 "play": [HANDLE] * p["play_attempts"]}
        seeds = dict(zip(plans, rng.integers(2**63, size=2)))
        def choice(th: float, p_goal: float = p_goal) -> str:
            return "pursue" if demo is not None and p_goal > th else "play"
        chosen = {choice(th) for th in (*THRESHOLDS, p["threshold"])}
        outcome = {k: respond(env, toy, plans[k], p, np.random.default_rng(int(seeds[k])))
                   for k in plans if k in chosen}
        for th in THRESHOLDS:
            totals[th] += outcome[choice(th)][0]
        done, latency = outcome[choice(p["threshold"])]
        measures[f"target_act_{toy}"] = float(done)
        measures[f"latency_{toy}"] = latency
        total += done
        trials.append({"toy": toy, "position": place, "p_target_goal": p_goal, "like_me": rho,
                       "response": ("pursues the inferred goal" if choice(p["threshold"]) == "pursue"
                                    else "plays"),
                       "program": "carry" if pursue == CARRY else "handle",
                       "target_act": done, "latency": latency})
    measures["target_acts"] = float(total)
    measures.update({sweep_measure(th): float(n) for th, n in totals.items()})
    measures.update(dev)
    return SubjectResult(measures, trials)

