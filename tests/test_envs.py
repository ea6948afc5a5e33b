"""The PettingZoo battery, run over every registered infantsim env (no new code per env)."""

import importlib

import numpy as np
import pettingzoo
import pytest
from pettingzoo.test import (api_test, max_cycles_test, parallel_api_test, parallel_seed_test,
                             render_test, seed_test)

import infantsim.paradigms
from infantsim import InfantsimError

ENV_IDS = sorted(i for i in pettingzoo.parallel_registry if i.startswith("infantsim/"))


def make(env_id, **kw):
    return pettingzoo.make("parallel", env_id, **kw)


def test_every_paradigm_env_is_registered_in_both_forms_under_its_folder_name():
    names = list(infantsim.paradigms.modules())
    assert ENV_IDS == sorted(infantsim.paradigms.env_id(n) for n in names)
    assert set(ENV_IDS) <= set(pettingzoo.aec_registry)
    from infantsim.lab import registry
    for n in names:
        p = registry.get(n)
        assert p.env_id == f"infantsim/{n}-v0"
        assert make(p.env_id).metadata["name"] == f"{n}_v0"


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pettingzoo_battery(env_id):
    module = importlib.import_module(pettingzoo.parallel_registry[env_id].entry_point.partition(":")[0])
    parallel_api_test(make(env_id), num_cycles=300)
    parallel_seed_test(lambda: make(env_id), num_cycles=200)
    api_test(pettingzoo.make("aec", env_id), num_cycles=200)
    seed_test(lambda: pettingzoo.make("aec", env_id), num_cycles=200)
    render_test(lambda render_mode=None: pettingzoo.make("aec", env_id, render_mode=render_mode))
    max_cycles_test(module)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_modes(env_id):
    e = make(env_id, render_mode="rgb_array")
    e.reset(seed=0)
    img = e.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8
    e = make(env_id, render_mode="ansi")
    e.reset(seed=0)
    assert isinstance(e.render(), str)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_invalid_action_and_step_after_end(env_id):
    e = make(env_id, max_cycles=2)
    e.reset(seed=0)
    with pytest.raises(InfantsimError, match="invalid action"):
        e.step({a: 99 for a in e.agents})
    e.reset(seed=0)
    while e.agents:
        e.step({a: e.action_space(a).sample() for a in e.agents})
    with pytest.raises(InfantsimError, match="after the episode"):
        e.step({})


def test_maze_dynamics_match_p_success():
    from infantsim.paradigms.maze_world.dynamics import MazeDynamics
    from infantsim.stimuli.mazes import open_field
    dyn = MazeDynamics(open_field(9, 9), (0.9, 0.9, 0.7, 0.7, 0.9), wrap=True)
    rng = np.random.default_rng(0)
    centre = 4 * 9 + 4
    east = [dyn.step(centre, 2, rng) == centre + 1 for _ in range(20000)]
    north = [dyn.step(centre, 0, rng) == centre + 9 for _ in range(20000)]
    west_when_east = [dyn.step(centre, 2, rng) == centre - 1 for _ in range(20000)]
    assert abs(np.mean(east) - 0.7) < 0.015
    assert abs(np.mean(north) - 0.9) < 0.01
    assert abs(np.mean(west_when_east) - 0.075) < 0.01      # (1 - 0.7) / 4


def test_walls_block_moves():
    from infantsim.paradigms.maze_world.env import MazeWorldEnv
    from infantsim.stimuli.mazes import parse_layout
    e = MazeWorldEnv(parse_layout("1.#\nS#.\n"), p_success=(1, 1, 1, 1, 1))
    e.reset(seed=0)
    obs, *_ = e.step({"learner": 2, "instructor": 3})   # a wall to the east, the edge west
    assert obs["learner"][0] == 0 and obs["instructor"][0] == 0
    obs, *_ = e.step({"learner": 0, "instructor": 4})
    assert obs["learner"][0] == 3


@pytest.mark.parametrize("agent,options,steps,max_cycles", [
    ("learner", {}, 300, 300),                                      # babbling: truncated
    ("instructor", {"instructor_goal": 1}, None, 500),              # her run: she arrives
    ("instructor", {"instructor_goal": 0, "learner_goal": 2}, None, 40),  # truncated
    ("instructor", {"instructor_goal": 0, "learner_goal": 2, "learner_start": "his goal"}, None, 500),
    ("learner", {"learner_goal": 0}, 25, 500),                      # stopped by `steps`
])
def test_a_walk_is_its_steps_through_advance(agent, options, steps, max_cycles):
    """`walk` against `advance` step by step: the same cells, actions, arrival, draws of
    the env's generator, cycles, agents, and both agents' cells and last actions."""
    from infantsim.paradigms.maze_world.env import MazeWorldEnv
    from infantsim.paradigms.maze_world.dynamics import STAY, ShortestPathInstructor
    other = "learner" if agent == "instructor" else "instructor"
    runs = []
    for by_walk in (True, False):
        env = MazeWorldEnv("paper", max_cycles=max_cycles)
        if options.get("learner_start") == "his goal":        # he stays there, and is done
            options = {**options, "learner_start": env.layout.goal_states[2]}
        env.reset(seed=3, options=options)
        rng, teacher = np.random.default_rng(5), ShortestPathInstructor(env.layout)
        goal = options.get(f"{agent}_goal")

        def choose(s):
            return int(rng.integers(5)) if goal is None else teacher.act(s, goal, rng)
        if by_walk:
            got = env.walk(agent, choose, steps)
        else:
            cells, actions, reached = [env.pos[agent]], [], False
            while agent in env.agents and (steps is None or len(actions) < steps):
                a = choose(cells[-1])
                _, term, _ = env.advance({agent: a, other: STAY})
                cells.append(env.pos[agent])
                actions.append(a)
                reached = bool(term.get(agent, False))
                if agent not in env.agents:
                    break
            got = (cells, actions, reached)
        runs.append((got, env.cycles, list(env.agents), dict(env.pos), dict(env.last_action),
                     env.np_random.random(), rng.random()))
    assert runs[0] == runs[1]
    assert len(runs[0][0][1]) > 10
    if "learner_start" in options:                  # he was done, and she went on alone
        assert other not in runs[0][2] and runs[0][1] > 10

def test_every_protocol_runs_its_subject_through_its_registered_env(monkeypatch):
    """Each paradigm's subject, with the world step of its registered env instrumented
    (every action, through `step` or failed intent's `step_learner`, goes through it):
    both the instructor and the learner act through it."""
    from infantsim.lab import registry
    from infantsim.lab.runner import plan, run_one
    acted = {}

    def spy(cls):
        real = cls.step_world

        def step_world(self, actions):
            for agent, a in actions.items():
                if a is not None:
                    acted.setdefault(type(self), set()).add(agent)
            return real(self, actions)
        monkeypatch.setattr(cls, "step_world", step_world)
    for p in registry.paradigms().values():
        spy(type(pettingzoo.make("parallel", p.env_id)))
    small = {"body_babbling": {"babbling_steps": "200", "held_out": "50", "reference_steps": "500",
                               "checkpoint": "100"},
             "object_lift": {"demos": "4", "iterations": "3", "push_train": "2", "push_demos": "2"}}
    for name, p in registry.paradigms().items():
        acted.clear()
        condition = next(c for c in p.default_conditions if c != "baseline")
        subject = plan(p, 1, 0, ages=[p.default_ages[-1]], conditions=[condition],
                       overrides=small.get(name, {}))[0]
        run_one(subject)
        env_class = type(pettingzoo.make("parallel", p.env_id))
        assert acted.get(env_class) == {"instructor", "learner"}, name


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_env_docstring_has_the_pettingzoo_sections(env_id):
    doc = importlib.import_module(type(make(env_id)).__module__).__doc__
    for section in ("| Registered as", "(parallel and AEC)", "| Render modes", "`human`",
                    "### Arguments", "### Version History"):
        assert section in doc, section
