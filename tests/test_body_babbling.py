import numpy as np
import pytest

from infantsim.lab import registry
from infantsim.lab.runner import plan, simulate


@pytest.fixture(scope="module")
def curves():
    p = registry.get("body_babbling")
    subjects = plan(p, 10, 5, overrides={"babbling_steps": "800", "checkpoint": "100",
                                         "held_out": "500", "reference_steps": "20000"})
    subj, trials = simulate(subjects, p.measures, workers=2)
    t = trials.merge(subj[["subject", "condition"]], on="subject")
    return t.groupby(["condition", "babbling_steps"])["forward_model_error"].mean()


def test_error_falls_monotonically_in_expectation(curves):
    for cond in ("random", "goal_directed"):
        c = curves[cond].to_numpy()
        assert np.all(np.diff(c) < 0), (cond, c)
        assert c[-1] < c[0] - 0.2


def test_goal_directed_reaches_random_500_error_sooner(curves):
    target = curves["random"][500]
    gd = curves["goal_directed"]
    first = gd[gd <= target].index.min()
    assert first < 500, (target, gd.to_dict())


def test_forward_model_is_the_shared_histogram():
    from infantsim.histogram import SparseHistogram
    from infantsim.paradigms.body_babbling.protocol import reference
    ref = reference(4, 0.3, 2000)
    assert isinstance(ref.hist, SparseHistogram)
    assert ref.hist.n_entries < 16 * 9 * 16     # sparse: only what was seen
