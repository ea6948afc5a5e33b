"""Perception reads the rendered images only; its accuracy on fresh faces."""

import numpy as np
import pytest

from infantsim.perception import (GESTURES, find_face, recognise_gesture, supramodal)
from infantsim.stimuli.faces import FaceParams, render_face, sample_face
from infantsim.errors import InfantsimError


def test_accuracy_on_500_fresh_faces():
    import importlib.util
    import pathlib
    spec = importlib.util.spec_from_file_location(
        "bench", pathlib.Path(__file__).parents[1] / "benchmarks" / "bench_perception.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    m = bench.measure(500, seed=7)
    assert m["median_pose_error_deg"] <= 5
    assert m["eyes_open_accuracy"] >= 0.95
    assert m["gesture_accuracy"] >= 0.95


def test_seen_and_own_gestures_meet_in_the_supramodal_space():
    rng = np.random.default_rng(0)
    for g in GESTURES:
        img = render_face(sample_face(rng, gesture=g, pan=0.0, tilt=0.0), rng)
        seen = recognise_gesture(img, find_face(img))
        assert supramodal(seen) == supramodal(g)          # what the learner's face would feel
    assert supramodal("tongue_protrusion") == ("tongue", "protrude")


def test_renderer_is_deterministic_from_a_seed():
    a = render_face(sample_face(np.random.default_rng(3)), np.random.default_rng(4))
    b = render_face(sample_face(np.random.default_rng(3)), np.random.default_rng(4))
    assert np.array_equal(a, b)


@pytest.mark.parametrize("kw", [{"pan": 61}, {"tilt": -31}, {"gesture": "wink"}, {"radius": 5}])
def test_bad_face_parameters(kw):
    with pytest.raises(InfantsimError):
        FaceParams(**kw)
