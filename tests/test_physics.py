"""infantsim.physics: stepping Chipmunk without the wrapper gives the same floats."""

import pymunk

from infantsim.paradigms.failed_intent.env import FailedIntentEnv
from infantsim.paradigms.failed_intent.toys import Scene
from infantsim.physics import advance, distance, position, set_velocity, world_point


def _falling_box():
    sp = pymunk.Space()
    sp.gravity = (0, -9.81)
    floor = pymunk.Segment(sp.static_body, (-1, 0), (1, 0), 0.005)
    floor.friction = 0.9
    box = pymunk.Body(0.1, pymunk.moment_for_box(0.1, (0.03, 0.03)))
    box.position, box.angular_velocity = (0.0, 0.2), 3.0
    shape = pymunk.Poly.create_box(box, (0.03, 0.03))
    shape.friction = 0.8
    sp.add(floor, box, shape)
    return sp, box


def test_advance_equals_space_step_to_the_last_bit():
    (a, box_a), (b, box_b) = _falling_box(), _falling_box()
    seen_a, seen_b = [], []
    for _ in range(300):
        a.step(1 / 240)
        seen_a.append((*box_a.position, box_a.angle))
    advance(b, 1 / 240, 300, lambda: seen_b.append((*position(box_b), box_b.angle)))
    assert seen_a == seen_b
    assert seen_a[0] != seen_a[-1]                       # it did fall and roll


def test_points_and_distances_are_pymunks_own():
    _, box = _falling_box()
    assert position(box) == tuple(box.position)
    assert world_point(box, (0.01, -0.02)) == tuple(box.local_to_world((0.01, -0.02)))
    p, q = (0.3, -0.1), (-0.2, 0.45)
    assert distance(p, q) == (pymunk.Vec2d(*p) - q).length
    box_a, box_b = _falling_box()[1], _falling_box()[1]
    box_a.velocity = (0.1 / 3, -0.7)
    set_velocity(box_b, (0.1 / 3, -0.7))
    assert box_a.velocity == box_b.velocity


def test_an_idle_copy_of_the_toy_sleeps_only_once_still():
    env = FailedIntentEnv(max_cycles=10**6)
    env.reset(options={"toy": "box"})
    scene = env.scenes["learner"]
    frames = []
    for _ in range(80):
        env.step({"instructor": None, "learner": None})
        frames.append(scene.frames)
    assert frames[0] == 1                       # a new scene settles under gravity first
    assert 1 < frames[-1] < 80 and frames[-1] == frames[-2]   # then, still, it sleeps
    scene.parts["button"].velocity = (0.0, -0.2)              # a push wakes it
    env.step({"instructor": None, "learner": None})
    assert scene.frames == frames[-1] + 1
    assert not Scene("dumbbell").at_rest()      # never simulated: not known to be still


def test_an_idle_lift_workspace_sleeps_only_once_still():
    from infantsim.paradigms.object_lift.env import ObjectLiftEnv
    from infantsim.paradigms.object_lift.motions import GRASP_FRAMES, APPROACH_FRAMES, lift_program
    env = ObjectLiftEnv()
    prog = lift_program("both_down_high")
    env.reset(seed=0, options={"instructor_start": prog[0], "learner_start": prog[0]})
    robot, human = env.scenes["learner"], env.scenes["instructor"]
    for row in prog[:10]:
        env.step({"instructor": row})               # the robot's arms hold their pose
    assert robot.frames == 1                        # simulated once, then still: asleep
    assert human.frames == 10                       # the acting one is always simulated
    robot.box.velocity = (0.0, 0.2)                 # a push wakes it
    env.step({"instructor": prog[10]})
    assert robot.frames == 2
    # a box the hands hold is simulated even while the arms hold still
    for row in prog[:APPROACH_FRAMES + GRASP_FRAMES]:
        env.step({"learner": row})
    assert robot.grips != [None, None]
    n = robot.frames
    for _ in range(3):
        env.step({"instructor": prog[-1]})
    assert robot.frames == n + 3
