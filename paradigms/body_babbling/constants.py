"""Body babbling's constants and the provenance of its settings (`infantsim list
body_babbling`). It has no age curve: its protocol is the experience (a learning curve).
Values are read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from importlib import import_module

from infantsim.constants import Constant

# the module, not the package's `env` function of the same name
env = import_module(f"{__package__}.env")

SHARED = ()

# key -> (provenance, source or why[, changed_after_result]); docs/model.md "Body babbling and the
# object lift" (where the paper gives no value: ours)
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's forward model; any other "
                "learner runs beside it through the same protocol (issue 28)"),
    "babbling_steps": ("ours", "motor commands to babble"),
    "checkpoint": ("ours", "learning-curve spacing; shapes no value"),
    "held_out": ("ours", "held-out random transitions (docs/model.md)"),
    "reference_steps": ("ours", "a fixed-seed run that estimates the true P(s'|s,a) (docs/model.md)"),
    "bins": ("ours", "bins per joint angle (docs/model.md)"),
    "motor_noise": ("ours", "Gaussian command noise, SD a fraction of the speed (docs/model.md)"),
    "alpha": ("ours", "pseudocount per state (docs/model.md)"),
}


def constants() -> list[Constant]:
    return [
        Constant("env.LENGTHS", env.LENGTHS, "ours", "m, upper arm and forearm (docs/model.md)"),
        Constant("env.LIMITS", env.LIMITS, "ours", "rad, shoulder and elbow limits (docs/model.md)"),
        Constant("env.N_COMMANDS", env.N_COMMANDS, "ours",
                 "(shoulder, elbow) in {-1, 0, +1}^2 (docs/model.md)"),
    ]
