"""Bayesian inverse planning (Baker, Saxe & Tenenbaum 2009), the peer observer."""

import dataclasses

import numpy as np
import pytest

from infantsim.lab import registry
from infantsim.inverse_planning import InversePlanner, value_iteration
from infantsim.lab.runner import plan
from infantsim.paradigms.maze_world.dynamics import N_ACTIONS, inverse_planner, true_kernel
from infantsim.stimuli.mazes import parse_layout


def corridor(p=1.0):
    """S....1 on one row; with certain moves V_g(s) is minus the distance to the goal."""
    layout = parse_layout("S....1\n")
    return layout, inverse_planner(layout, [p] * 5)


def test_values_are_minus_the_distance_when_moves_are_certain():
    layout, bip = corridor()
    v = bip.q[0].max(axis=1)
    assert np.allclose(v, [-5, -4, -3, -2, -1, 0])
    assert (bip.q[0][:5].argmax(axis=1) == 2).all()           # E, towards the goal


def test_boltzmann_policy_normalises_and_follows_beta():
    _, bip = corridor(0.9)
    pol = np.exp(bip.log_policy)
    assert np.allclose(pol.sum(axis=2), 1.0)
    _, sharp = corridor(0.9)
    sharp = InversePlanner(sharp.next_state, sharp.effect_probs, sharp.goal_states, beta=8.0)
    assert np.exp(sharp.log_policy[0, 0, 2]) > pol[0, 0, 2]


def test_value_iteration_ignores_cells_that_cannot_reach_the_goal():
    nxt = np.array([[1, 0, 0, 0, 0], [1, 1, 1, 1, 1], [2, 2, 2, 2, 2]])   # 2 is cut off
    q = value_iteration(nxt, np.eye(5), goal=1, active=np.array([True, True, False]))
    assert np.isfinite(q).all() and q[0, 0] == -1.0 and (q[2] == 0).all()


@pytest.mark.parametrize("observed", [True, False])
def test_posteriors_are_distributions_and_m2_with_no_switches_is_m1(observed):
    layout = parse_layout("1....S....2\n")
    bip = inverse_planner(layout, [0.9] * 5)
    states = [5, 6, 7, 8, 9]                                   # walking east, towards 2
    actions = [2, 2, 2, 2] if observed else None
    m1 = bip.posteriors(states, actions, "M1")
    assert np.allclose(m1.sum(axis=1), 1.0) and (m1[-1].argmax() == 1)
    assert np.all(np.diff(m1[:, 1]) > 0)                      # evidence accumulates
    no_switch = InversePlanner(bip.next_state, bip.effect_probs, bip.goal_states, gamma=0.0)
    assert np.allclose(no_switch.posteriors(states, actions, "M2"), m1)
    m2 = bip.posteriors(states, actions, "M2")
    assert m2[-1, 1] < m1[-1, 1]                              # switches keep doubt alive


def test_bad_observer_parameters_are_refused():
    _, bip = corridor()
    from infantsim.errors import InfantsimError
    with pytest.raises(InfantsimError, match="M1 or M2"):
        bip.posteriors([0, 1], [2], "M3")
    with pytest.raises(InfantsimError, match="bip_gamma"):
        InversePlanner(bip.next_state, bip.effect_probs, bip.goal_states, gamma=1.5)


def test_kernel_matches_the_maze():
    layout, bip = corridor(0.7)
    assert np.allclose(bip.effect_probs, true_kernel([0.7] * N_ACTIONS))


def test_bip_reads_the_same_trajectories_as_the_greedy_learner():
    """observer=bip adds columns; it leaves every greedy measure as it was."""
    p = registry.get("maze_world")
    s = plan(p, 1, 5, ages=[18], overrides={"intent_trials": "4"})[0]
    greedy = p.run_subject(s)
    both = p.run_subject(dataclasses.replace(s, params={**s.params, "observer": "bip"}))
    for k in ("imitation_success", "intent_accuracy", "intent_accuracy_accumulated",
              "forward_model_error"):
        assert greedy.measures[k] == both.measures[k], k
    assert np.isnan(greedy.measures["bip_accuracy_m1"])
    assert 0.7 <= both.measures["bip_accuracy_m1"] <= 1.0
    assert 0.7 <= both.measures["bip_accuracy_m2"] <= 1.0
