"""Body babbling (stage 1, the first term of Eq. 8): the learner issues motor commands
and learns its forward model P(s'|s,a) over its own proprioceptive states.

Conditions: `random` babbling (the paper's), and `goal_directed` babbling (ours): at each
state the learner issues the command it has tried least there, so it explores where its
model is least sure.

Measures, on held-out transitions from an independent random-babbling run of the same
body:
* `forward_model_error`: mean total-variation distance between the learned P(.|s,a) and
  the true one. The true distribution is estimated once per parameter set from a
  reference run of `reference_steps` transitions with a fixed seed (default 40,000).
* `prediction_accuracy`: share of held-out transitions whose next state is the learned
  model's most probable one.
Both are also written to trials.csv every `checkpoint` steps: the learning curve.
"""

from __future__ import annotations

import functools

import numpy as np

from infantsim import agents, development
from infantsim.errors import InfantsimError
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.protocol import (Curve, Design, Measure, Paradigm, Setting, Subject,
                                SubjectResult, parse_float, parse_int)

from .env import N_COMMANDS, BodyBabblingEnv

IDLE = 0          # the caregiver is present and idle: her one action

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder

# Bounds for one subject in reasonable time, set when a step of the arm took ~90 us and a
# learning-curve point ~13 ms per 1,000 held-out transitions (100,000 babbling steps ~10 s;
# a 1,000,000-step reference ~90 s, once a process; MAX_CURVE_POINTS points ~30 s). Both
# are faster now (2026-12-24, one core: a step ~20 us; a point ~5 ms per 1,000 held-out
# transitions the first time, then only the (s, a) that learned since, ~0.4 ms 50 steps
# later); the bounds are kept as they were set.
MAX_CURVE_POINTS = 2000

SETTINGS = {
    "babbling_steps": Setting(1000, parse_int(1, 100_000), "motor commands to babble"),
    "checkpoint": Setting(50, parse_int(1, 100_000), "learning-curve spacing in steps (at most "
                          f"{MAX_CURVE_POINTS:,} points: babbling_steps / checkpoint)"),
    "held_out": Setting(1000, parse_int(10, 100_000), "held-out test transitions"),
    "reference_steps": Setting(40000, parse_int(100, 1_000_000), "transitions that estimate the true P(s'|s,a)"),
    "bins": Setting(8, parse_int(2, 64), "bins per joint angle"),
    "motor_noise": Setting(0.3, parse_float(0.0, 10.0), "motor noise (SD, fraction of speed)"),
    "alpha": Setting(0.01, parse_float(0.0, 1e6), "pseudocount per next state"),
    # no schedule here: the protocol is the experience. Every term is always used (Eq. 5
    # and Eq. 9 as written); the stage is measured from what was learned
    **{k: development.MODE_SETTINGS[k] for k in ("development", "prior_odds")},
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the infant: bayesian (the toolkit's Learner), random, or another "
                       "learner (docs/learners.md); another learner babbles by its own policy "
                       "in either condition and is scored by its predict()"),
}

MEASURES = (
    Measure("forward_model_error", "mean total-variation distance between learned and true "
            "P(s'|s,a) on held-out transitions", "score", 0, 1),
    Measure("prediction_accuracy", "share of held-out transitions whose next state is the "
            "learned model's most probable one", "proportion"),
)

REFERENCE_SEED = 20070101


def _rollout(env: BodyBabblingEnv, n: int, rng: np.random.Generator, choose=None):
    """n transitions of random (or chosen) commands from a random start."""
    env.reset(seed=int(rng.integers(2**63)))
    s, out = env.body_state(), []
    for _ in range(n):
        a = int(rng.integers(N_COMMANDS)) if choose is None else choose(s, rng)
        env.advance({"instructor": IDLE, "learner": a})
        s2 = env.body_state()
        out.append((s, a, s2))
        s = s2
    return np.array(out, dtype=np.int64)


def _env(p: dict) -> BodyBabblingEnv:
    return BodyBabblingEnv(bins=p["bins"], motor_noise=p["motor_noise"], max_cycles=10**9)


@functools.lru_cache(maxsize=4)
def reference(bins: int, motor_noise: float, steps: int) -> TabularForwardModel:
    """The true transition distribution, estimated from a long fixed-seed run."""
    env = BodyBabblingEnv(bins=bins, motor_noise=motor_noise, max_cycles=10**9)
    ref = TabularForwardModel(bins * bins, N_COMMANDS, alpha=0.0)
    rng = np.random.default_rng(REFERENCE_SEED)
    chunk = 2000
    for _ in range(0, steps, chunk):
        t = _rollout(env, chunk, rng)
        ref.update(t[:, 0], t[:, 1], t[:, 2])
    return ref


def evaluate(model: TabularForwardModel, ref: TabularForwardModel, held_out: np.ndarray,
             memo: dict | None = None):
    """(mean TV distance to the reference, share of next states predicted correctly).
    `memo`: a dict the caller keeps between evaluations of one model against the same
    reference and held-out set (both never change): it holds the held-out set's distinct
    (s, a), the reference's predictions, and each (s, a)'s distance and guess with the
    count they were computed at. A (s, a) whose counts have not grown since is not
    recomputed: learning only adds counts, so its row, and its distance, are the same."""
    memo = {} if memo is None else memo
    owner = (id(model.hist), model.hist.alpha, id(ref), id(held_out))
    if memo.get("owner") != owner:      # (another model, reference or set: start afresh)
        codes, first, inverse = np.unique(held_out[:, 0] * model.n_actions + held_out[:, 1],
                                          return_index=True, return_inverse=True)
        pairs = [tuple(held_out[i, :2].tolist()) for i in first.tolist()]
        memo.clear()
        memo.update(owner=owner, codes=codes.tolist(), pairs=pairs, inverse=inverse,
                    truth=[ref.predict(s, a) for s, a in pairs], stamps=[None] * len(pairs),
                    d=np.empty(len(pairs)), guess=np.empty(len(pairs), dtype=np.int64))
    truth, stamps, d_of, guess_of = memo["truth"], memo["stamps"], memo["d"], memo["guess"]
    hist = model.hist
    for i, (c, (s, a)) in enumerate(zip(memo["codes"], memo["pairs"])):
        stamp = (hist.total(c), len(hist.seen(c)))   # counts only grow: same stamp, same row
        if stamps[i] == stamp:
            continue
        true, pred = truth[i], model.predict(s, a)
        # P(o|s,a) is `pred` where the model has seen o, else its pseudocount's share,
        # one number for every unseen o: read once
        unseen = next((o for o in true if o not in pred), None)
        u = model.prob(s, a, unseen) if unseen is not None else 0.0
        learned = {o: pred[o] if o in pred else u for o in set(true) | set(pred)}
        # mass on states neither saw: the pseudocount spread, all of it "wrong"
        rest = 1.0 - sum(learned.values())
        d_of[i] = 0.5 * (sum(abs(learned.get(o, 0.0) - true.get(o, 0.0)) for o in learned) + rest)
        guess_of[i] = max(pred, key=pred.__getitem__) if pred else -1
        stamps[i] = stamp
    inverse = memo["inverse"]
    hits = int(np.count_nonzero(guess_of[inverse] == held_out[:, 2]))
    return float(np.mean(d_of[inverse])), hits / len(held_out)


def goal_directed(learner: Learner):
    """Choose the command tried least at this state (ties at random)."""
    def choose(s: int, rng: np.random.Generator) -> int:
        n = [learner.forward.samples(s, a) for a in range(N_COMMANDS)]
        low = min(n)
        ties = [a for a, x in enumerate(n) if x == low]
        return ties[int(rng.integers(len(ties)))]
    return choose


def resolve(params: dict) -> dict:
    """Refuse a learning curve of more points than a subject may compute."""
    points = -(-params["babbling_steps"] // params["checkpoint"])
    if points > MAX_CURVE_POINTS:
        raise InfantsimError(f"--set checkpoint: babbling_steps {params['babbling_steps']} every "
                             f"{params['checkpoint']} steps gives {points:,} learning-curve points, "
                             f"more than the {MAX_CURVE_POINTS:,} a subject may have; raise "
                             "checkpoint or lower babbling_steps")
    return params


class BabblingBayesian(agents.BayesianLearner):
    """The babbling infant's Learner behind the learner protocol: random commands
    (`Learner.babble`) or, under `goal_directed`, the command tried least at this state."""

    def attach(self, learner, choose=None) -> "BabblingBayesian":
        super().attach(learner)
        self.choose = choose
        return self

    def babble(self, observation):
        return self.learner.babble(self.rng) if self.choose is None else self.choose(observation, self.rng)


def predictions(agent, held_out: np.ndarray, n_states: int) -> float:
    """A learner's share of held-out transitions whose next state it predicts
    (`predict(observation, action) -> next observation`); NaN without `predict`."""
    predict = getattr(agent, "predict", None)
    if predict is None:
        return float("nan")
    cache, space = {}, agents.Discrete(n_states)
    for s, a, _ in held_out.tolist():
        if (s, a) not in cache:
            guess = predict(s, a)
            try:
                cache[(s, a)] = agents.check_action(agent.spec, guess, space)
            except InfantsimError:
                raise InfantsimError(f"learner {agent.spec!r}: predict() must return a state "
                                     f"(a whole number), got {guess!r}") from None
    return float(np.mean([cache[(s, a)] == s2 for s, a, s2 in held_out.tolist()]))


def _new(p: dict, subject: Subject, rng, env: BodyBabblingEnv):
    """(the protocol's learner, the Bayesian Learner or None): the default is the
    toolkit's Learner behind `BabblingBayesian`, with the subject's generator."""
    n_states = p["bins"] ** 2
    if p["learner"] != agents.DEFAULT:
        spaces = {"observation": agents.Discrete(n_states), "action": env.action_space("learner"),
                  "n_goals": 0, "n_states": n_states}
        return agents.new(p["learner"], NAME, spaces, subject.seed), None
    learner = Learner(n_states, N_COMMANDS, 1, TabularForwardModel(n_states, N_COMMANDS, p["alpha"]),
                      subject.stage, prior_odds=p.get("prior_odds", 1.0), gate="none")
    choose = goal_directed(learner) if p["babbling"] == "goal_directed" else None
    agent = BabblingBayesian().attach(learner, choose)
    agent.begin(NAME, {}, rng)
    return agent, learner


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    env = _env(p)
    agent, learner = _new(p, subject, rng, env)
    ref = reference(p["bins"], p["motor_noise"], p["reference_steps"])
    held = _rollout(env, p["held_out"], rng)
    trials, done, memo = [], 0, {}
    env.reset(seed=int(rng.integers(2**63)))
    s = env.body_state()
    while done < p["babbling_steps"]:
        n = min(p["checkpoint"], p["babbling_steps"] - done)
        for _ in range(n):      # one step at a time: goal-directed choices use what was learned
            a = agent.babble(s)
            if learner is None:
                a = agents.check_action(agent.spec, a, env.action_space("learner"))
            env.advance({"instructor": IDLE, "learner": a})
            s2 = env.body_state()
            agent.felt([s, s2], [a])
            s = s2
        done += n
        # the Bayesian Learner's model against the truth; another learner by what it predicts
        err, acc = (evaluate(learner.forward, ref, held, memo) if learner is not None
                    else (float("nan"), predictions(agent, held, p["bins"] ** 2)))
        trials.append({"phase": "curve", "babbling_steps": done, "forward_model_error": err,
                       "prediction_accuracy": acc})
    measures = {"forward_model_error": err, "prediction_accuracy": acc}
    if development.is_experience(p) and learner is not None:
        measures.update(development.Milestones().record(learner))
    return SubjectResult(measures, trials)


def _demo(out, seed: int = 0):
    """A GIF of the arm babbling, with the hand's recent path (a DemoTrial: no belief)."""
    from PIL import Image

    from infantsim.records import DemoTrial, write_gif
    from .env import render_arm
    rng = np.random.default_rng(seed)
    env = BodyBabblingEnv(max_cycles=10**9)
    env.reset(seed=seed)
    frames, trail = [], []
    for _ in range(120):
        env.step({"instructor": IDLE, "learner": int(rng.integers(N_COMMANDS))})
        trail.append(env.arm.hand())
        frames.append(Image.fromarray(render_arm(env.arm, trail=trail[-40:])))
    return DemoTrial(write_gif(out, frames, 100,
              caption="Body babbling (Shon et al. 2007, section 3.1), condition random, before "
              "birth to birth: the two-link arm tries random motor commands and learns "
              "P(s'|s,a) from what each does.",
              legend="Lines: the upper arm and forearm. Trail: the hand's last 40 positions."))


TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`): one row per checkpoint of babbling
    "phase": ("text", "", "curve: a checkpoint of the learning curve"),
    "babbling_steps": ("integer", "commands", "motor commands babbled so far"),
    "forward_model_error": ("number", "", "the forward model's error against the true dynamics at "
                            "this checkpoint (the Bayesian Learner's only)"),
    "prediction_accuracy": ("number", "", "share of held-out transitions whose next state it predicts"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Body babbling: learning the arm's forward model from own motor commands",
    reference="Shon et al. (2007), section 3.1 (stage 1); Meltzoff & Moore (1997) body babbling",
    conditions={"random": {"babbling": "random"}, "goal_directed": {"babbling": "goal_directed"}},
    default_conditions=("random", "goal_directed"),
    default_ages=(-1.0,),
    default_n=20,
    settings=SETTINGS,
    design=Design(measures=MEASURES, study="Shon et al. (2007): body babbling learns P(s'|s,a)",
                  curves=(Curve("curve", "babbling_steps", "forward_model_error"),
                          Curve("curve", "babbling_steps", "prediction_accuracy")),
                  participant="arm"),
    run_subject=run_subject,
    resolve=resolve,
    demo=_demo,
    internal_measures=("forward_model_error",),     # the Bayesian Learner's model
    trial_columns=TRIAL_COLUMNS,
)
