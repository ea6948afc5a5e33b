"""The maze-world protocol for one simulated subject (paper section 4.1).

1. Body babbling: `babbling_steps` random motor commands learn the forward model. By
   default the body babbles in an open field (a wall-free torus of the maze's size), where
   every command has its true effect: in the maze, a bump into a wall the learner does not
   know looks like a failed move and biases the kernel. `babbling_arena=maze` (condition
   `maze_babbling`) babbles from the maze's start instead, to show that bias.
2. Watching: the instructor demonstrates `demos[g]` trajectories to each goal g
   (default 3/4/3). The learner labels each with the goal cell where it ended and learns
   P(a|s,g) and P(s|g). It also watches `goal_observations` choices of goal by the
   instructor, drawn from the instructor's `goal_prior`, and learns P(g) from them (the
   3/4/3 demonstrations are the experimenter's choice, not the instructor's, so they do
   not count towards P(g)).
3. Imitation: from the start towards each goal (`imitation_trials` times each) within
   `max_steps` steps, choosing actions with Eq. 5 (see `Learner.desired_next_state`).
4. Intent inference: `intent_trials` fresh instructor trajectories, each towards a goal
   drawn from `goal_prior`; at every step the learner computes the per-step posterior
   (Eq. 8, the paper's) and the accumulated one (our variant). With `observer=bip`
   (condition `bip`), Bayesian inverse planning (Baker, Saxe & Tenenbaum 2009; it knows
   the true dynamics and goal prior) reads the same trajectories, M1 and M2.
"""

from __future__ import annotations

import functools
import json
import warnings
from importlib import resources
from pathlib import Path

import numpy as np

from infantsim import agents, development
from infantsim.errors import InfantsimError, InfantsimWarning
from infantsim.records import load_json, read_input
from infantsim.learner import Learner, Trajectory
from infantsim.models import EgocentricForwardModel, GridBody
from infantsim.protocol import (Design, Measure, Paradigm, Published, Setting, Subject,
                                SubjectResult, parse_bool, parse_choice, parse_float,
                                parse_int, parse_list, parse_text, takes_file)
from infantsim.stimuli.mazes import (MAX_CELLS, Layout, check_size, distances_from, layout_file,
                                     load_layout, open_field)

from .dynamics import (DEFAULT_P_SUCCESS, N_ACTIONS, STAY, ShortestPathInstructor,
                       inverse_planner, true_kernel)
from .env import MazeWorldEnv

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder

# Inverse planning's value iteration costs ~cells^2 (sweeps x cells): 1.4 s for a 100x100
# field, 100 s for 300x300 and 15 s a goal for a 100x100 corridor; 1000x1000 would take hours
MAX_BIP_CELLS = 10_000
# Trajectories that never arrive run to max_steps: an imitation step costs ~100 us, a
# watched one ~30 us, so 5,000,000 steps bound a subject's worst case to ~8 minutes
MAX_TRAJECTORY_STEPS = 5_000_000


def _parse_layout(key: str, text: str) -> str:
    return parse_text(key, text)




_parse_layout.accepts = parse_text.accepts

SETTINGS = {
    # a file whatever its name (`mymaze`, `M.TXT`): its bytes and its sidecar's are hashed
    "layout": Setting("paper", takes_file(_parse_layout, lambda spec: _layout_files(spec)),
                      "a layout file path or a shipped layout name "
                      f"(at most {MAX_CELLS:,} cells)"),
    "goal_prior": Setting(None, parse_list(parse_float(0.0, 1.0)),
                          "P(g) of the instructor, one per goal (default: the layout's, else uniform)"),
    "demos": Setting(None, parse_list(parse_int(0, 1000)),
                     "the paper's protocol: demonstrations per goal (default: the layout's, "
                     "else 10 split evenly)"),
    "babbling_steps": Setting(None, parse_int(0, 1_000_000), "the paper's protocol: random motor commands "
                              "before watching (default 500)"),
    "p_success": Setting(list(DEFAULT_P_SUCCESS), parse_list(parse_float(0.0, 1.0), 5),
                         "P(intended effect) for N, S, E, W, X"),
    # 100,000: a trajectory that never arrives runs 3 to 10 s at this limit (30-100 us a
    # step); how many of a subject's may run to it is bounded by MAX_TRAJECTORY_STEPS
    "max_steps": Setting(200, parse_int(1, 100_000), "step limit of every trajectory"),
    "actions_observed": Setting(True, parse_bool,
                                "whether the learner sees the instructor's actions"),
    "goal_observations": Setting(None, parse_int(0, 1_000_000), "the paper's protocol: watched goal "
                                 "choices from which P(g) is learned (default 100)"),
    "imitation_trials": Setting(1, parse_int(1, 1000), "imitation trials per goal"),
    "intent_trials": Setting(10, parse_int(1, 10_000), "instructor trajectories for intent inference"),
    "epsilon": Setting(0.1, parse_float(0.0, 1.0), "the instructor's lapse rate"),
    "protocol": Setting("schedule", parse_choice("schedule", "paper"),
                        "schedule: the infant lives its age of the shared experience schedule, "
                        "under either account; paper: the paper's fixed amounts (babbling_steps, "
                        "demos, goal_observations) at every age"),
    "babbling_arena": Setting("open", parse_choice("open", "maze"),
                              "where the body babbles: an open field or the maze"),
    "action_selection": Setting("map", parse_choice("map", "sample"),
                                "MAP action or probability matching (Eq. 1)"),
    "alpha_prior": Setting(0.1, parse_float(0.0, 1e6), "pseudocount per action of P(a|s,g)"),
    "alpha_forward": Setting(0.1, parse_float(0.0, 1e6),
                             "pseudocount per effect of the forward model"),
    "observer": Setting("greedy", parse_choice("greedy", "bip"),
                        "bip adds Bayesian inverse planning (Baker, Saxe & Tenenbaum 2009) "
                        f"on the same watched trajectories (layouts of at most {MAX_BIP_CELLS:,} cells)"),
    "bip_beta": Setting(2.0, parse_float(0.0, 100.0), "inverse planning: Boltzmann rationality"),
    "bip_gamma": Setting(0.25, parse_float(0.0, 1.0),
                         "inverse planning M2: probability that the goal switches per step"),
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the infant: bayesian (the toolkit's Learner), random, cloning, "
                       "an installed learner (`infantsim list learners`) or package.module:Class "
                       "(docs/learners.md)"),
    **development.SETTINGS,
}

MEASURES = (
    Measure("imitation_success", "fraction of test goals reached within the step limit", "proportion"),
    Measure("imitation_steps", "mean steps to reach a test goal (reached trials only)", "score", 0,
            unit="steps"),
    Measure("intent_accuracy", "fraction of test steps whose most probable goal is the "
            "true one, per-step Eq. 8 (the paper's)", "proportion"),
    Measure("intent_accuracy_accumulated", "the same, accumulated over the trajectory "
            "(our variant)", "proportion"),
    Measure("bip_accuracy_m1", "the same for Bayesian inverse planning, one goal per "
            "trajectory (BST 2009 M1; observer=bip only)", "proportion"),
    Measure("bip_accuracy_m2", "the same for inverse planning with goal switches "
            "(BST 2009 M2; observer=bip only)", "proportion"),
    Measure("forward_model_error", "mean absolute difference between the learned and the "
            "true action-outcome kernel (Fig. 3c)", "score", 0, 1),
)

DESIGN = Design(
    measures=MEASURES,
    study="Shon, Storz, Meltzoff & Rao (2007), maze-world simulation (section 4.1)",
    published=(
        Published("imitation_success", "the observer reaches the instructor's goal (Fig. 4a, "
                  "one example trajectory)", "E", source="Shon et al. 2007, Fig. 4a",
                  requires={"layout": "paper"}),
        Published("intent_accuracy", "goal 1 is the most probable goal in every 5-step epoch "
                  "of one 45-step trajectory (Fig. 4c)", "E", source="Shon et al. 2007, Fig. 4c",
                  requires={"layout": "paper"}),
    ),
)


@functools.lru_cache(maxsize=16)
def _layout(spec: str) -> Layout:
    return load_layout(spec)


def _sidecar(spec: str) -> Path | None:
    """The sidecar `<layout>.json` of a `.txt` layout file (any case), if there is one."""
    p = Path(spec)
    side = p.with_suffix(".json") if p.suffix.lower() == ".txt" else None
    return side if side is not None and (side.exists() or side.is_symlink()) else None


def _layout_files(spec: str) -> list[Path]:
    """The files `--set layout=SPEC` reads: the layout file and its sidecar (none for a
    shipped layout)."""
    f = layout_file(spec)
    return [] if f is None else [f] + [s for s in [_sidecar(spec)] if s is not None]


def _layout_defaults(spec: str) -> tuple[dict, str]:
    """Optional sidecar `<layout>.json` with default goal_prior and demos, and where it
    is (checked in `_check_sidecar` once the layout's goals are known)."""
    side = _sidecar(spec)
    if side is None:
        res = resources.files("infantsim.stimuli").joinpath("layouts", spec + ".json")
        if not res.is_file():
            return {}, "(none)"
        return json.loads(res.read_text()), f"(shipped) {spec}.json"
    data = load_json(read_input(side, "layout sidecar"), f"layout sidecar {side}")
    if not isinstance(data, dict):
        raise InfantsimError(f"layout sidecar {side}: expected an object such as "
                             '{"goal_prior": [0.5, 0.5], "demos": [5, 5]}')
    return data, str(side)


def _check_sidecar(side: dict, path: str, k: int) -> dict:
    """Each field of a sidecar: goal_prior, k probabilities summing to 1; demos, k whole
    numbers 0 to 1000; description, a text. Anything else is refused by name."""
    where = f"layout sidecar {path}"
    out = {}
    for key, value in side.items():
        if key == "description":
            if not isinstance(value, str):
                raise InfantsimError(f"{where}: description must be a text")
        elif key in ("goal_prior", "demos"):
            ok = isinstance(value, list) and len(value) == k and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
            if key == "demos":
                ok = ok and all(isinstance(x, int) and 0 <= x <= 1000 for x in value)
            else:
                ok = ok and all(0 <= x <= 1 for x in value) and abs(sum(value) - 1) < 1e-6
            if not ok:
                want = ("probabilities that sum to 1" if key == "goal_prior"
                        else "whole numbers from 0 to 1000")
                # what it got in kind, not its value: an error never quotes a file
                got = (f"a list of {len(value)}" if isinstance(value, list)
                       else f"a {type(value).__name__}")
                raise InfantsimError(f"{where}: {key} must be a list of {k} {want} (one per "
                                     f"goal), got {got}")
            out[key] = value
        else:
            raise InfantsimError(f"{where}: an unknown field (not quoted: an error never shows "
                                 "a file's content); the fields are goal_prior, demos and "
                                 "description")
    return out


@functools.lru_cache(maxsize=16)
def _goal_distances(spec: str) -> tuple[int, ...]:
    """Each goal's step distance from the start (one search per layout, not per resolve)."""
    layout = _layout(spec)
    dist = distances_from(layout.free, layout.start)
    return tuple(int(dist[y - 1, x - 1]) for x, y in layout.goals)


def _warn_far_goals(layout: Layout, spec: str, max_steps: int) -> None:
    """A goal farther from the start than max_steps can never be reached: say so."""
    far = [(i + 1, d) for i, d in enumerate(_goal_distances(spec)) if d > max_steps]
    if far:
        g, d = far[0]
        warnings.warn(InfantsimWarning(
            f"goal {g} of layout {layout.name} is {d} steps from the start, more than "
            f"max_steps {max_steps}: no trajectory can reach it; raise --set max_steps"), stacklevel=2)


# the paper's protocol (`--set protocol=paper` and `replicate`): its amounts of experience,
# which the schedule sets otherwise (None: the layout's demonstrations)
PROTOCOL = {"babbling_steps": 500, "demos": None, "goal_observations": 100}


def resolve(params: dict) -> dict:
    """Load the layout, fill derived defaults and check that everything fits together."""
    p = dict(params)
    set_here = [key for key in PROTOCOL if p[key] is not None]
    if p["protocol"] != "paper" and set_here:
        raise InfantsimError(
            f"--set {set_here[0]} sets the paper's protocol, which runs with "
            "--set protocol=paper; on the schedule the amounts come from the "
            "schedule: scale them with --set experience.KIND=FACTOR")
    for key, default in PROTOCOL.items():
        if p[key] is None and default is not None:
            p[key] = default
    layout = _layout(p["layout"])
    k = len(layout.goals)
    check_size(layout.name, layout.width, layout.height, k)    # again: the parse is cached
    side = _check_sidecar(*_layout_defaults(p["layout"]), k)
    _warn_far_goals(layout, p["layout"], p["max_steps"])
    if p["observer"] == "bip" and layout.n_states > MAX_BIP_CELLS:
        raise InfantsimError(f"observer=bip plans on layouts of at most {MAX_BIP_CELLS:,} cells "
                             f"(e.g. 100x100); layout {layout.name} has {layout.n_states:,} "
                             f"({layout.width}x{layout.height}); draw a smaller maze or use "
                             "observer=greedy")
    if p["goal_prior"] is None:
        p["goal_prior"] = list(side.get("goal_prior", [1.0 / k] * k))
    if p["demos"] is None:
        p["demos"] = list(side.get("demos", [10 // k + (i < 10 % k) for i in range(k)]))
    gp = [float(x) for x in p["goal_prior"]]
    if len(gp) != k:
        raise InfantsimError(f"--set goal_prior: the layout has {k} goals but {len(gp)} "
                             "probabilities were given; give one per goal")
    if any(x < 0 for x in gp) or abs(sum(gp) - 1.0) > 1e-6:
        raise InfantsimError(f"--set goal_prior: probabilities must be >= 0 and sum to 1, "
                             f"they sum to {sum(gp):g}")
    if len(p["demos"]) != k:
        raise InfantsimError(f"--set demos: the layout has {k} goals but {len(p['demos'])} "
                             "counts were given; give one per goal")
    # numpy's rng.choice wants the sum within ~1.5e-8 of 1, we accept 1e-6 (seven digits
    # typed, 0.3333333 x 3): renormalise, except a sum exact to rounding, which keeps its bytes
    if abs(sum(gp) - 1.0) > 1e-12:
        gp = [x / sum(gp) for x in gp]
    p["goal_prior"] = gp
    runs = p["imitation_trials"] * k + p["intent_trials"] + (
        0 if p["protocol"] != "paper" else sum(p["demos"]))
    if runs * p["max_steps"] > MAX_TRAJECTORY_STEPS:
        raise InfantsimError(f"--set max_steps: {runs:,} trajectories (imitation_trials x goals + "
                             f"intent_trials + demos) of up to {p['max_steps']:,} steps are more "
                             f"than the {MAX_TRAJECTORY_STEPS:,} steps a subject may take; lower "
                             "max_steps or the trials")
    p["p_success"] = [float(x) for x in p["p_success"]]
    return p


def make_learner(layout: Layout, stage: int | None, p: dict) -> Learner:
    """The maze learner. Its goals are cells (the paper's s_G), so P(g) is over every cell
    of the maze (goal_space = |S|); it scores the layout's goals."""
    body = GridBody(layout.width, layout.height)
    forward = EgocentricForwardModel(body, N_ACTIONS, alpha=p["alpha_forward"])
    return Learner(layout.n_states, N_ACTIONS, len(layout.goals), forward, stage,
                   alpha_prior=p["alpha_prior"], action_selection=p["action_selection"],
                   goal_space=layout.n_states, **development.learner_options(p))


def _env_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**63))


def as_agent(who, rng: np.random.Generator | None = None):
    """The protocol's learner (`infantsim.agents`): a bare Learner (as the replication
    figures and benchmarks pass one) behind `BayesianLearner`, with this generator."""
    if isinstance(who, Learner):
        agent = agents.BayesianLearner().attach(who)
        agent.begin(NAME, {}, rng)
        return agent
    return who


def babble(learner, layout: Layout, p: dict, rng: np.random.Generator,
           steps: int | None = None) -> None:
    """Own commands (`babbling_steps` by default), then what they did: the Bayesian
    learner learns its forward model from them."""
    agent = as_agent(learner, rng)
    steps = p["babbling_steps"] if steps is None else steps
    if steps == 0:
        return
    if p["babbling_arena"] == "open":
        arena, wrap = open_field(layout.width, layout.height), True
        start = arena.state(((layout.width + 1) // 2, (layout.height + 1) // 2))
    else:
        arena, wrap, start = layout, False, layout.start_state
    env = MazeWorldEnv(arena, p["p_success"], max_cycles=steps, wrap=wrap)
    env.reset(seed=_env_seed(rng), options={"learner_start": start})
    # what it sees: its own cell, after each of its commands (the instructor stays)
    states, actions, _ = env.walk("learner", lambda s: _checked(agent, agent.babble(s), env), steps)
    agent.felt(states, actions)


def instructor_run(env: MazeWorldEnv, instructor: ShortestPathInstructor, goal: int,
                   rng: np.random.Generator) -> tuple[Trajectory, bool]:
    """One instructor trajectory as the learner perceives it (its cells and actions), and
    whether she reached her goal."""
    env.reset(seed=_env_seed(rng), options={"instructor_goal": goal})
    # what the learner sees of her (its observation's numbers): her cell, her action
    states, actions, reached = env.walk("instructor", lambda s: instructor.act(s, goal, rng))
    return Trajectory(states, actions), reached


def watch_one(learner, env: MazeWorldEnv, instructor, goal: int, p: dict,
              rng: np.random.Generator) -> tuple[bool, int]:
    """Watch one instructor trajectory towards `goal`, labelled by the goal cell the
    learner saw it end on (None: it ended elsewhere; the Bayesian learner does not learn
    from such a one)."""
    (states, actions), reached = instructor_run(env, instructor, goal, rng)
    goals = env.layout.goal_states
    label = goals.index(states[-1]) if states[-1] in goals else None
    as_agent(learner, rng).watch(states, actions if p["actions_observed"] else None, label)
    return reached, len(actions)


def observe_goal_choices(learner, p: dict, n: int, rng: np.random.Generator) -> None:
    """`n` goal choices of the instructor, drawn from its P(g), each one count of P(g)."""
    agent = as_agent(learner, rng)
    for g in rng.choice(len(p["goal_prior"]), size=n, p=p["goal_prior"]).tolist():
        agent.see_goal(g)


def watch_demonstrations(learner, env: MazeWorldEnv, instructor, p: dict,
                         rng: np.random.Generator) -> list[dict]:
    trials = []
    for g, count in enumerate(p["demos"]):
        for _ in range(count):
            reached, steps = watch_one(learner, env, instructor, g, p, rng)
            trials.append({"phase": "demonstration", "goal": g + 1, "reached": reached,
                           "steps": steps})
    observe_goal_choices(learner, p, p["goal_observations"], rng)
    return trials


def imitate(learner, env: MazeWorldEnv, goal: int, rng) -> tuple[bool, int, list[int]]:
    """One imitation trial; returns (reached, steps, the learner's cells)."""
    agent = as_agent(learner, rng)
    obs, _ = env.reset(seed=_env_seed(rng), options={"learner_goal": goal})
    agent.begin_trial(goal)
    path = [int(obs["learner"][0])]
    feedback = getattr(agent, "reward", None)      # a learner that learns from reward
    while "learner" in env.agents:
        a = _checked(agent, agent.act(path[-1]), env)
        rew, term, _ = env.advance({"learner": a, "instructor": STAY})
        path.append(int(env.pos["learner"]))
        if feedback is not None:
            feedback(path[-2], a, float(rew.get("learner", 0.0)), path[-1], term["learner"])
        if term["learner"]:
            return True, len(path) - 1, path
    return False, len(path) - 1, path


def _argmax(p: np.ndarray, rng: np.random.Generator) -> int:
    """The most probable goal; ties (a flat posterior) are a guess."""
    ties = np.flatnonzero(p >= p.max() - 1e-12)
    return int(ties[0]) if len(ties) == 1 else int(rng.choice(ties))


def infer_intent(learner, states, actions, observed: bool, n_goals: int | None = None):
    """Per-step and accumulated posteriors along one watched trajectory (a learner
    without `intent` gives None for both; one without the accumulated variant, None for
    that)."""
    agent = as_agent(learner)
    if not callable(getattr(agent, "intent", None)):
        return None, None
    agent.begin_trial(None)
    both = callable(getattr(agent, "intent_accumulated", None))
    per_step, accumulated = [], []
    for s, a, s2 in zip(states[:-1], actions, states[1:]):
        a_seen = a if observed else None
        q = agent.intent(s, a_seen, s2)
        per_step.append(q if n_goals is None else agents.check_belief(_spec(agent), q, n_goals))
        if both:
            accumulated.append(agent.intent_accumulated(s, a_seen, s2))
    return np.array(per_step), (np.array(accumulated) if both else None)


def _spec(agent) -> str:
    return getattr(agent, "spec", None) or getattr(agent, "name", type(agent).__name__)


def _checked(agent, action, env: MazeWorldEnv) -> int:
    """The learner's action, refused in one line when outside the env's action space."""
    if isinstance(agent, agents.BayesianLearner):
        return action
    return agents.check_action(_spec(agent), action, env.action_space("learner"))


def train(p: dict, stage: int, rng: np.random.Generator, agent=None):
    """Phases 1-2: babble, then watch. Returns (learner, env, instructor, trials): the
    Bayesian Learner, or `agent` where one is given."""
    layout = _layout(p["layout"])
    learner = make_learner(layout, stage, p) if agent is None else agent
    babble(learner, layout, p, rng)
    env = MazeWorldEnv(layout, p["p_success"], max_cycles=p["max_steps"])
    instructor = ShortestPathInstructor(layout, p["epsilon"])
    trials = watch_demonstrations(learner, env, instructor, p, rng)
    return learner, env, instructor, trials


def live(p: dict, age: float, rng: np.random.Generator, stage: int | None = None, agent=None):
    """The infant lives `age` months of the schedule, month by month (under maturation,
    `stage` gates its terms; the experience is the same). Babbling is own commands in the open field (or the maze); a watched action
    is one instructor trajectory towards a goal the instructor chose by its P(g),
    labelled by the goal cell it was seen to end on; a watched goal choice is one count
    of P(g). The maze has no objects, so object play adds nothing here. Returns
    (learner, env, instructor, trials, development columns): the Bayesian Learner, or
    `agent` where one is given (whose internals are not read: no milestones)."""
    layout = _layout(p["layout"])
    own = agent is None
    learner = make_learner(layout, stage, p) if own else agent
    env = MazeWorldEnv(layout, p["p_success"], max_cycles=p["max_steps"])
    instructor = ShortestPathInstructor(layout, p["epsilon"])
    marks, trials = development.Milestones(), []
    for month_end, got in development.schedule_of(p).lifetime(age, rng):
        babble(learner, layout, p, rng, got["babbling"])
        for g in rng.choice(len(layout.goals), size=got["watched_actions"], p=p["goal_prior"]).tolist():
            watch_one(learner, env, instructor, g, p, rng)
        observe_goal_choices(learner, p, got["watched_goals"], rng)
        if own:
            marks.check(learner, month_end)
        trials.append({"phase": "development", "age_months": month_end,
                       **{f"n_{kind}": n for kind, n in got.items()},
                       **({f"evidence_{t}": e for t, e in learner.evidence().items()} if own else {})})
    return learner, env, instructor, trials, (marks.record(learner) if stage is None and own else {})


def before_test(p: dict, subject: Subject, rng: np.random.Generator, agent=None):
    """The subject's experience before the test: its life on the schedule, or the paper's
    fixed protocol (`protocol=paper`); either account gates the same experience."""
    if p["protocol"] != "paper":
        return live(p, subject.age_months, rng, subject.stage, agent)
    learner, env, instructor, trials = train(p, subject.stage, rng, agent)
    dev = (development.Milestones().record(learner)
           if development.is_experience(p) and agent is None else {})
    return learner, env, instructor, trials, dev


def new_agent(p: dict, subject: Subject):
    """The learner named by `learner` (None: the Bayesian Learner, built by `live`), born
    with its own generator from the subject's seed and the env's spaces."""
    if p["learner"] == agents.DEFAULT:
        return None
    layout = _layout(p["layout"])
    env = MazeWorldEnv(layout, p["p_success"], max_cycles=p["max_steps"])
    spaces = {"observation": env.observation_space("learner"), "action": env.action_space("learner"),
              "n_goals": len(layout.goals), "n_states": layout.n_states,
              # the room as it looks: the grid and the moves (a planner may use it)
              "grid": {"width": layout.width, "height": layout.height,
                       "free": np.asarray(layout.free, bool),
                       "effects": GridBody.EFFECTS}}
    return agents.new(p["learner"], NAME, spaces, subject.seed)


@functools.lru_cache(maxsize=32)
def _planner(layout: str, p_success: tuple, beta: float, gamma: float, goal_prior: tuple):
    """Planning depends on the maze and the observer only: done once per process."""
    return inverse_planner(_layout(layout), p_success, beta, gamma, goal_prior)


def run_subject(subject: Subject) -> SubjectResult:
    p = subject.params
    rng = np.random.default_rng(subject.seed)
    bip = None
    if p["observer"] == "bip":
        bip = _planner(p["layout"], tuple(p["p_success"]), p["bip_beta"], p["bip_gamma"],
                       tuple(p["goal_prior"]))
        # its own stream for tie-breaks, so the trajectories are those of the greedy run
        bip_rng = np.random.default_rng(np.random.SeedSequence(subject.seed, spawn_key=(1,)))
    bip_ok = {"M1": 0, "M2": 0}
    agent = new_agent(p, subject)
    learner, env, instructor, trials, dev = before_test(p, subject, rng, agent)
    layout = env.layout

    reached, steps = [], []
    for rep in range(p["imitation_trials"]):
        for g in range(len(layout.goals)):
            ok, n, _ = imitate(learner, env, g, rng)
            reached.append(ok)
            if ok:
                steps.append(n)
            trials.append({"phase": "imitation", "goal": g + 1, "reached": ok, "steps": n})

    n_steps = n_ok = n_ok_acc = 0
    goals = rng.choice(len(layout.goals), size=p["intent_trials"], p=p["goal_prior"]).tolist()
    for g in goals:
        (states, actions), ok = instructor_run(env, instructor, g, rng)
        per, acc = infer_intent(learner, states, actions, p["actions_observed"],
                                None if agent is None else len(layout.goals))
        hit = sum(_argmax(x, rng) == g for x in per) if per is not None else np.nan
        hit_acc = sum(_argmax(x, rng) == g for x in acc) if acc is not None else np.nan
        n_steps += len(actions)
        n_ok += hit
        n_ok_acc += hit_acc
        row = {"phase": "intent", "goal": g + 1, "reached": ok, "steps": len(actions),
               "intent_accuracy": hit / max(len(actions), 1),
               "intent_accuracy_accumulated": hit_acc / max(len(actions), 1)}
        if bip is not None:
            seen = actions if p["actions_observed"] else None
            for model in ("M1", "M2"):
                post = bip.posteriors(states, seen, model)
                h = sum(_argmax(x, bip_rng) == g for x in post)
                bip_ok[model] += h
                row[f"bip_accuracy_{model.lower()}"] = h / max(len(actions), 1)
        trials.append(row)

    # the Bayesian Learner's own forward model; another learner's internals are not read
    err = (float(np.abs(learner.forward.kernel() - true_kernel(p["p_success"])).mean())
           if agent is None else float("nan"))
    measures = {
        "imitation_success": float(np.mean(reached)),
        "imitation_steps": float(np.mean(steps)) if steps else float("nan"),
        "intent_accuracy": n_ok / max(n_steps, 1),
        "intent_accuracy_accumulated": n_ok_acc / max(n_steps, 1),
        "bip_accuracy_m1": bip_ok["M1"] / max(n_steps, 1) if bip else float("nan"),
        "bip_accuracy_m2": bip_ok["M2"] / max(n_steps, 1) if bip else float("nan"),
        "forward_model_error": err,
        **dev,
    }
    return SubjectResult(measures, trials)



TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`)
    "phase": ("text", "", "development (a month of its life), demonstration (a watched "
              "trajectory), imitation (a test trial) or intent (a watched test trajectory)"),
    "age_months": ("number", "months", "development: the month's end"),
    "n_babbling": ("integer", "", "development: babbling steps so far"),
    "n_watched_actions": ("integer", "", "development: watched trajectories so far"),
    "n_object_play": ("integer", "", "development: object-play episodes so far"),
    "n_watched_goals": ("integer", "", "development: watched goal choices so far"),
    **{f"evidence_{t}": ("number", "", f"development: the evidence for the {t} term so far")
       for t in ("forward", "prior", "state", "goal")},
    "goal": ("integer", "", "the goal, 1 to the layout's goals"),
    "reached": ("boolean", "", "the trajectory reached the goal"),
    "steps": ("integer", "", "steps of the trajectory"),
    "intent_accuracy": ("number", "", "intent: share of steps whose most probable goal (Eq. 8) is "
                        "the true one"),
    "intent_accuracy_accumulated": ("number", "", "the same by the accumulated variant"),
    "bip_accuracy_m1": ("number", "", "the same by the inverse-planning observer, model M1"),
    "bip_accuracy_m2": ("number", "", "the same by the inverse-planning observer, model M2"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Maze world: imitation and intent inference in a stochastic maze",
    reference="Shon, Storz, Meltzoff & Rao (2007), section 4.1, Figs. 3-5",
    conditions={"standard": {}, "states_only": {"actions_observed": False},
                "maze_babbling": {"babbling_arena": "maze"}, "bip": {"observer": "bip"}},
    default_conditions=("standard",),
    default_ages=(-1.0, 0.0, 3.0, 6.0, 9.0, 12.0, 18.0, 24.0),
    default_n=30,
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    resolve=resolve,
    age_range=(development.PRENATAL_START, development.SCHEDULE_END),
    replicate="infantsim.paradigms.maze_world.replicate:replicate",
    demo="infantsim.paradigms.maze_world.replicate:demo",
    internal_measures=("intent_accuracy_accumulated", "bip_accuracy_m1", "bip_accuracy_m2",
                       "forward_model_error"),
    trial_columns=TRIAL_COLUMNS,
)
