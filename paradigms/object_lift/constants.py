"""The object lift's constants and the provenance of its settings (`infantsim list
object_lift`). It has no age curve: one robot, learning by watching and trying. Values are
read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from importlib import import_module

from infantsim.constants import Constant

from . import physics

# the module, not the package's `env` function of the same name
env = import_module(f"{__package__}.env")

SHARED = ()
P07 = "Shon et al. 2007, section 4.3"

# key -> (provenance, source or why[, changed_after_result]); README "Body babbling and the
# object lift" (where the paper gives no value: ours)
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's robot (Eq. 9); any other "
                "learner runs beside it through the same protocol (issue 28)"),
    "demos": ("published", f"25 human demonstrations ({P07})"),
    "iterations": ("ours", "robot tries"),
    "styles": ("ours", "the human's lift styles and their weights (README)"),
    "epsilon": ("published", f"Viterbi threshold epsilon = 0 ({P07})"),
    "hmm_states": ("ours", "hidden states per action HMM (README)"),
    "hmm_warm_start": ("ours", "beyond the paper (the setting's help)"),
    "normalise": ("ours", "Viterbi log likelihood per frame (README)"),
    "sensor_noise": ("ours", "joint-angle sensor noise (README)"),
    "human_timing_noise": ("ours", "motor noise (README)"),
    "human_gain_noise": ("ours", "motor noise (README)"),
    "robot_timing_noise": ("ours", "motor noise (README)"),
    "robot_gain_noise": ("ours", "motor noise (README)"),
    "human_grip": ("ours", "grips (README)"),
    "robot_grip": ("ours", "grips: the robot cannot lift one-handed (README)"),
    "human_torque": ("ours", "grips (README)"),
    "robot_torque": ("ours", "grips (README)"),
    "smoothing": ("ours", "Gaussian smoothing of motor programs (README)"),
    "robot_offset": ("ours", "the robot's workspace frame O_r (README)"),
    "robot_scale": ("ours", "the robot's workspace frame O_r (README)"),
    "map_frames": ("published", f"states mapped through O_h and O_r ({P07})"),
    "max_actions": ("ours", "capacity of the action library"),
    "push_train": ("ours", "training pushes per direction (README)"),
    "push_demos": ("published", f"20 pushes per direction classified ({P07})"),
}


def constants() -> list[Constant]:
    return [
        Constant("env.N_BOX_STATES", env.N_BOX_STATES, "ours",
                 "(x, y, theta) bins of the box in the workspace frame (README)"),
        Constant("physics.BOX_MASS", physics.BOX_MASS, "ours", "kg (README)"),
        Constant("physics.STRETCH_PER_WEIGHT", physics.STRETCH_PER_WEIGHT, "ours",
                 "m of grip-spring stretch per box weight (README)"),
        Constant("physics.GRASP_DISTANCE", physics.GRASP_DISTANCE, "ours",
                 "a hand this close to a side grips it (README)"),
    ]
