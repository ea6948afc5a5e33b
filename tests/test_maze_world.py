"""The maze-world results the foundation issue asks for, from the simulation itself.

These run the paper's protocol (500 babbling steps, 10 demonstrations, `protocol=paper`)
under the paper's age timeline, `development=maturation`: its stepped results must still
hold. The
development-from-experience results are in test_development.py."""

from pathlib import Path

import numpy as np
import pytest

from infantsim.lab import registry
from infantsim.lab.runner import plan, run_subjects

from helpers import infants

DATA = Path(__file__).parent / "data"


def batch(ages, n=30, seed=1, **sets):
    """The paper's protocol: each age's measures as arrays."""
    sets.setdefault("development", "maturation")
    sets.setdefault("protocol", "paper")
    df = infants("maze_world", n, ages, seed=seed, **sets)
    return {a: {m: df.loc[df.age_months == a, m].to_numpy(dtype=float)
                for m in registry.get("maze_world").measures} for a in ages}


@pytest.fixture(scope="module")
def paper():
    return batch([-1, 0, 18])


def test_paper_maze_stage4(paper):
    m = paper[18]
    assert m["imitation_success"].mean() >= 0.9
    assert m["intent_accuracy"].mean() >= 0.8
    assert m["forward_model_error"].mean() <= 0.05


def test_below_stage2_imitates_clearly_worse(paper):
    assert paper[0]["imitation_success"].mean() >= 0.9
    assert paper[-1]["imitation_success"].mean() <= 0.2
    assert paper[-1]["intent_accuracy"].mean() < 0.45        # chance is 1/3


def test_user_maze_with_four_goals_and_another_start():
    m = batch([18], layout=DATA / "four_goals.txt")[18]
    assert m["imitation_success"].mean() >= 0.9
    assert m["intent_accuracy"].mean() >= 0.8
    assert m["forward_model_error"].mean() <= 0.05


def test_babbling_in_the_maze_biases_the_kernel():
    open_field = batch([18], n=10)[18]["forward_model_error"].mean()
    maze = batch([18], n=10, babbling_arena="maze")[18]["forward_model_error"].mean()
    assert maze > 2 * open_field


def test_states_only_intent_still_works():
    m = batch([18], n=10, actions_observed="false")[18]
    assert m["imitation_success"].mean() >= 0.9
    assert m["intent_accuracy"].mean() >= 0.7


def test_fig4c_claim_holds_for_the_replicate_seed():
    from infantsim.paradigms.maze_world.replicate import fig4c_trial
    t = fig4c_trial(0)
    assert t["holds"]
    assert 40 <= len(t["actions"]) <= 50
    assert (t["epochs"].argmax(axis=1) == 0).all()


def test_same_seed_same_subject():
    p = registry.get("maze_world")
    a = run_subjects(plan(p, 2, 7, ages=[18]), workers=1, progress=False)
    b = run_subjects(plan(p, 2, 7, ages=[18]), workers=1, progress=False)
    assert [repr(r.measures) for r in a] == [repr(r.measures) for r in b]   # NaN-safe


def test_fig4c_claim_rate_across_30_seeds():
    from infantsim.paradigms.maze_world.replicate import fig4c_claim_rate
    hits, total = fig4c_claim_rate(30)
    assert total == 30 and hits >= 27          # the README reports 29 of 30


@pytest.mark.slow
def test_full_replication(tmp_path):
    """The whole `infantsim replicate maze_world` (about 30 s, most of it Fig. 5a's scaling
    to 10,000 states); `test_cli.py::test_replicate_quick` runs it quick in the default run,
    and `test_fig4c_claim_rate_across_30_seeds` the 30-seed rate."""
    from infantsim.lab.cli import main
    assert main(["replicate", "maze_world", "--out", str(tmp_path)]) == 0
    import pandas as pd
    figs = pd.read_csv(tmp_path / "figures_maze_world.csv")
    rate = figs[figs.quantity.str.startswith("goal 1 argmax in every epoch (seeds")].value.iloc[0]
    assert int(rate.split("/")[0]) >= 27
    sc = pd.read_csv(tmp_path / "scaling.csv")
    assert sorted(sc.n_states.unique()) == [25, 100, 225, 400, 625, 2500, 10000]
    assert (sc.groupby("n_states").size() == 10).all()


@pytest.mark.parametrize("stage", [2, 3, 4])
def test_trajectory_intent_equals_step_by_step(stage):
    """Learner.intent_trajectory (vectorised, for benchmarks) = Learner.intent per step."""
    from infantsim.paradigms.maze_world.protocol import infer_intent, instructor_run, train
    p = registry.get("maze_world").parameters({}, "standard")
    rng = np.random.default_rng(stage)
    learner, env, instructor, _ = train(p, stage, rng)
    for g in range(3):
        (states, actions), _ = instructor_run(env, instructor, g, rng)
        per, _ = infer_intent(learner, states, actions, True)
        np.testing.assert_allclose(learner.intent_trajectory(states, actions), per, atol=1e-12)
