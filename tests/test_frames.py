import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from infantsim.frames import IDENTITY, Frame

finite = st.floats(-100, 100, allow_nan=False)


@given(finite, finite, st.floats(-math.pi, math.pi), st.floats(0.1, 10), st.floats(0.1, 10),
       finite, finite)
def test_round_trip(ox, oy, rot, sx, sy, px, py):
    f = Frame((ox, oy), rot, (sx, sy))
    back = f.to_local(f.to_world([px, py]))
    np.testing.assert_allclose(back, [px, py], atol=1e-7 * (1 + abs(px) + abs(py) + abs(ox) + abs(oy)))


def test_known_mapping():
    f = Frame((2.0, 1.0), math.pi / 2, (2.0, 2.0))
    np.testing.assert_allclose(f.to_world([1.0, 0.0]), [2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(f.pose_to_local([2.0, 3.0, math.pi / 2]), [1.0, 0.0, 0.0], atol=1e-12)
    g = Frame((-1.0, 0.0), 0.0, (0.5, 0.5))
    np.testing.assert_allclose(f.map_to(g, [1.0, 0.0]), [6.0, 6.0], atol=1e-12)


def test_bad_scale():
    with pytest.raises(ValueError):
        Frame(scale=(0.0, 1.0))


def test_human_and_robot_states_meet_in_one_frame():
    """A box at rest in each workspace is the same discretised state once each pose goes
    through its own frame; without the mapping the robot's would be another state."""
    from infantsim.paradigms.object_lift.env import GOAL_STATE, REST_STATE, ObjectLiftEnv, discretise
    env = ObjectLiftEnv()
    obs, _ = env.reset(seed=0)
    human_world, robot_world = obs["learner"][11:14], obs["learner"][4:7]
    assert discretise(env.frames["instructor"].pose_to_local(human_world)) == REST_STATE
    assert discretise(env.frames["learner"].pose_to_local(robot_world)) == REST_STATE
    assert discretise(IDENTITY.pose_to_local(robot_world)) != REST_STATE
    lifted = env.frames["learner"].pose_to_world([0.0, 0.55, 0.0])
    assert discretise(env.frames["learner"].pose_to_local(lifted)) == GOAL_STATE
