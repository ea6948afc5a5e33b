"""Failed intent with another learner as the infant (`--set learner=...`; issue 28).

It lives the same months as the Bayesian infant (`experience.live`), through the learner
protocol (`infantsim.agents`), in the Bayesian infant's terms (`experience.py`): a state
is one of N_STATES codes of the hand, the part and the site; an action one of the
N_ACTIONS motor commands (`ACTIONS`), each 0.1 s, moved in the physics.

* watched actions: `watch(states, actions, goal)`, an adult's act on a familiar toy as
  perceived, with the goal it was seen to reach (TARGET_GOAL: the part at its site;
  NO_GOAL: handling);
* watched goal choices: `see_goal(goal)`;
* object play: a familiar toy, PLAY_TRY s of its own commands, `babble(s)` then
  `felt([s, s'], [a])` each 0.1 s;
* babbling: the postures the Bayesian infant's body model learns from are not given (the
  protocol has no call for a posture; its Like-me correspondence is the Bayesian
  infant's own).

At the test, on each toy: the demonstration's attempts, `watch(states, actions, None)`
(no goal is given, even where the demonstration completes the act: what it was
for is the learner's to read), then `begin_trial(None)` and
the response period, every command its `act(s)` (with `felt`, and `reward` with the
env's reward for the target act where it takes one). The threshold sweep is the
Bayesian infant's and is empty here.
"""

from __future__ import annotations

import numpy as np

from infantsim import agents, development
from infantsim.protocol import Subject, SubjectResult, counterbalanced

from .acts import DEMOS, PERIOD, THRESHOLDS, sweep_measure
from .env import FailedIntentEnv
from .experience import (N_ACTIONS, N_GOALS, N_STATES, NO_GOAL, PLAY_TRY, TARGET_GOAL, demonstration,
                         own_commands, perceive, watched_act)
from .toys import FAMILIAR, PART_SITE, TOYS, FamiliarToy

NAME = __package__.rpartition(".")[2]


def new_agent(p: dict, subject: Subject):
    """The learner named by `learner`, born with the env's codes as its spaces."""
    return agents.new(p["learner"], NAME, {"observation": agents.Discrete(N_STATES),
                                           "action": agents.Discrete(N_ACTIONS),
                                           "n_goals": N_GOALS, "n_states": N_STATES}, subject.seed)


def commands(env, toy, agent, p: dict, rng, period: float, test: bool) -> dict:
    """Its own commands on `toy`: `babble` in play, `act` at the test; each felt."""
    space = agents.Discrete(N_ACTIONS)
    feedback = getattr(agent, "reward", None) if test else None

    def choose(k: int, s: int) -> int:
        return agents.check_action(agent.spec, agent.act(s) if test else agent.babble(s), space)

    def after(s: int, a: int, s2: int, failed: bool, done: bool) -> None:
        agent.felt([s, s2], [a])
        if feedback is not None:
            feedback(s, a, float(done), s2, done)
    return own_commands(env, toy, choose, after, p, rng, period)


def live(p: dict, age: float, agent, rng) -> None:
    """`experience.live`'s schedule through the protocol (see the module docstring)."""
    env = FailedIntentEnv(max_cycles=10**9)
    for _, got in development.schedule_of(p).lifetime(age, rng):
        for _ in range(got["watched_actions"]):
            agent.watch(*watched_act(p, rng))
        for _ in range(got["watched_goals"]):
            agent.see_goal(TARGET_GOAL if rng.random() < p["adult_goal_rate"] else NO_GOAL)
        for _ in range(got["object_play"]):
            toy = FamiliarToy.draw(FAMILIAR[int(rng.integers(len(FAMILIAR)))], rng)
            commands(env, toy, agent, p, rng, PLAY_TRY, test=False)


def run_agent(subject: Subject) -> SubjectResult:
    """The shared protocol's test with another learner as the infant."""
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    agent = new_agent(p, subject)
    live(p, subject.age_months, agent, rng)
    env = FailedIntentEnv(max_cycles=10**9)
    demo, who = DEMOS[p["demonstration"]], p["demonstrator"]
    measures, trials, total = {}, [], 0
    for place, toy in enumerate(counterbalanced(TOYS, p.get("counterbalance", "none"), subject.position), 1):
        if demo is not None:
            for seen in demonstration(env, toy, demo, who, rng):
                agent.watch(*perceive(seen, PART_SITE[toy]), None)
        agent.begin_trial(None)
        out = commands(env, toy, agent, p, rng, PERIOD, test=True)
        measures[f"target_act_{toy}"] = float(out["done"])
        measures[f"latency_{toy}"] = out["latency"]
        total += out["done"]
        trials.append({"toy": toy, "position": place, "response": "its own commands",
                       "target_act": out["done"], "latency": out["latency"],
                       "attempts": out["attempts"], "failed_attempts": out["failed_attempts"],
                       "corrected": bool(out["done"] and out["failed_attempts"] > 0),
                       "commands": out["commands"]})
    measures["target_acts"] = float(total)
    measures.update({sweep_measure(th): float("nan") for th in THRESHOLDS})
    return SubjectResult(measures, trials)
