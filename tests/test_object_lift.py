"""The object-lift results of the physics issue, from the simulation itself."""

import numpy as np
import pytest

from infantsim.lab import registry
from infantsim.frames import Frame
from infantsim.lab.runner import plan, simulate
from infantsim.paradigms.object_lift.env import in_goal
from infantsim.paradigms.object_lift.motions import lift_program, shift
from infantsim.paradigms.object_lift.physics import LiftScene


@pytest.fixture(scope="module")
def batch():
    # 40 robots (about 25 s on 2 cores): the reproductions that read it are slow
    p = registry.get("object_lift")
    subjects = plan(p, 20, 1)                       # default settings, both conditions
    return simulate(subjects, p.measures, workers=2)


@pytest.mark.slow
@pytest.mark.parametrize("condition", ["frames_differ", "same_frame"])
def test_object_lift_results(batch, condition):
    subj, _ = batch
    s = subj[subj.condition == condition]
    assert len(s) == 20
    assert s.starts_one_handed.mean() >= 0.75
    assert 5 <= s.switch_iteration.median() <= 30
    assert s.robot_success_rate.mean() >= 0.6
    assert s.actions_discovered.between(4, 12).all()
    assert s.push_classification_accuracy.mean() >= 0.95


@pytest.mark.slow
def test_choice_follows_eq9_and_the_switch_has_a_cause(batch):
    subj, trials = batch
    robot = trials[trials.phase == "robot"].copy()
    robot["score"] = robot.prior_loglik + robot.forward_loglik
    for (sid, it), g in robot.groupby(["subject", "iteration"]):
        best = g.loc[g.score.idxmax()]
        assert bool(best.chosen) or np.isclose(g[g.chosen].score.iloc[0], best.score)
    assert (robot.forward_loglik >= -4.0 - 1e-12).all()          # the clamp
    causes = 0
    for sid, row in subj.set_index("subject").iterrows():
        if row.starts_one_handed != 1 or row.switch_iteration != row.switch_iteration:
            continue
        r = robot[robot.subject == sid]
        first = r[(r.iteration == 1) & r.chosen].iloc[0]
        before = r[(r.iteration == row.switch_iteration) & (r.action == first.action)].iloc[0]
        # the robot's own samples have overtaken the human's, and its model says failure
        assert before.model == "robot" and before.n_robot > before.n_human
        assert before.forward_loglik == pytest.approx(-4.0)
        causes += 1
    assert causes >= 10


def test_physics_not_a_coin_flip():
    rng = np.random.default_rng(0)
    robot, human = LiftScene(Frame(), grip=0.8, torque=0.5), LiftScene(Frame(), grip=3.0, torque=3.0)
    one, two = lift_program("right_down_high"), lift_program("both_down_high")
    assert not any(in_goal(robot.run(shift(one, rng.normal(0, 0.004, 2)))) for _ in range(10))
    assert all(in_goal(human.run(one)) for _ in range(3))
    assert in_goal(robot.run(two))                          # noise-free: it holds
    # the same program gives the same outcome: no dice in the physics
    assert np.allclose(robot.run(two), robot.run(two))


def test_frame_mapping_is_what_makes_it_work():
    p = registry.get("object_lift")
    subjects = plan(p, 3, 2, conditions=["frames_differ"], overrides={"map_frames": "false"})
    subj, trials = simulate(subjects, p.measures, workers=1)
    first = trials[(trials.phase == "robot") & (trials.iteration == 1)]
    assert (first.n_human == 0).all()          # the robot's state never met the human's
