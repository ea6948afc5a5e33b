"""Facial imitation's constants and the provenance of its settings (`infantsim list
facial_imitation`). Values are read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from infantsim.constants import Constant

SHARED = ("schedule", "learner", "timeline")

# key -> (provenance, source or why[, changed_after_result]); the protocol's docstring and
# docs/model.md "Facial imitation and gaze following" (where the paper gives no value: ours)
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's correspondence and prior models (section 2.1); any other learner runs "
                "beside it through the same protocol (issue 28)"),
    "counterbalance": ("published", "the gestures' order counterbalanced over infants "
                       "(Meltzoff & Moore 1983)"),
    "model_steps": ("ours", "steps each gesture is modelled (docs/model.md)"),
    "response_steps": ("ours", "steps of each response period (docs/model.md)"),
    "attempt_rate": ("ours", "P(attempt) per response step (docs/model.md)"),
    "base_rate": ("ours", "spontaneous gestures per step (docs/model.md)"),
    "motor_precision": ("ours", "P(a command makes its own gesture) (docs/model.md)"),
    "coder_detection": ("ours", "the coder (protocol docstring)"),
    "coder_accuracy": ("ours", "the coder (protocol docstring)"),
    "coder_false_alarms": ("ours", "the coder (protocol docstring)"),
    "innate_strength": ("ours", "aim: observations' worth of the supramodal map at birth "
                        "(docs/model.md)"),
    "imitated_share": ("ours", "share of the adult's expressions that imitate (the setting's "
                       "help)"),
    "sees_own_hand": ("ours", "P(its own finger movement is also seen) (the setting's help)"),
}


def constants() -> list[Constant]:
    # its pseudocounts (forward model 0.5, correspondence 1) are literals inside
    # run_subject and correspondence, not readable here
    return []
