"""The maze world's constants and the provenance of its settings (`infantsim list
maze_world`). Values are read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from infantsim.constants import UNDECLARED, Constant

from . import protocol

P07 = "Shon et al. 2007, section 4.1"
SHARED = ("schedule", "learner", "timeline")

# key -> (provenance, source or why[, changed_after_result]); docs/model.md "The model as built"
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's model (Eq. 1-8); any other "
                "learner runs beside it through the same protocol (issue 28)"),
    "layout": ("published", f"the paper's 20x20 maze, start and goals as its text gives them "
               f"({P07}); the walls are ours (the paper's figure is not in its text)"),
    "goal_prior": ("published", f"P(g) = 0.67, 0.27, 0.06 ({P07}), the paper layout's sidecar"),
    "demos": ("published", f"protocol=paper: 3/4/3 demonstrations ({P07}); otherwise the "
              "schedule sets them"),
    "babbling_steps": ("published", f"protocol=paper: 500 random moves ({P07}, Fig. 3c); "
                       "otherwise the schedule sets them"),
    "protocol": ("ours", "schedule: both accounts live the same experience, so maturation "
                 "changes only the gating (issue 26); paper: the paper's fixed amounts"),
    "p_success": ("ours", "the paper gives none; E and W less reliable (Fig. 3c); "
                  "maze_world/dynamics.py"),
    "max_steps": ("ours", "step limit of every trajectory (docs/model.md)"),
    "actions_observed": ("ours", "the paper's observer sees the instructor's actions; "
                         "states_only drops them"),
    "goal_observations": ("ours", "protocol=paper: 100 watched goal choices; otherwise the "
                          "schedule sets them"),
    "imitation_trials": ("unknown", UNDECLARED),
    "intent_trials": ("unknown", UNDECLARED),
    "epsilon": ("ours", "the instructor's lapse rate: a noisy shortest path"),
    "babbling_arena": ("ours", "an open field, where every command has its true effect"),
    "action_selection": ("published", "the MAP action of Eq. 5 (Shon et al. 2007)"),
    "alpha_prior": ("ours", "pseudocount per action of P(a|s,g) (Learner docstring)"),
    "alpha_forward": ("ours", "pseudocount per effect of the forward model"),
    "observer": ("published", "greedy: the paper's Eq. 8; bip is Baker, Saxe & Tenenbaum "
                 "2009, beside it"),
    "bip_beta": ("ours", "inverse planning only: Boltzmann rationality (docs/model.md)"),
    "bip_gamma": ("ours", "inverse planning M2 only: goal-switch probability (docs/model.md)"),
}


def constants() -> list[Constant]:
    p = protocol.PARADIGM.parameters({}, protocol.PARADIGM.default_conditions[0])
    layout = protocol._layout(p["layout"])
    learner = protocol.make_learner(layout, None, p)
    return [
        Constant("make_learner: goal_space", learner.goal_prior.n_outcomes, "ours",
                 f"goals are cells (the paper's s_G), so P(g) is over every cell of the "
                 f"{layout.width}x{layout.height} maze; it sets how much data P(g) needs, "
                 "and so when P(g) is used (issue 26)", None,
                 "adopted with the first age curves from experience (8331c0c); before, "
                 "P(g) was over the 3 goals"),
    ]
