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

# key -> (provenance, source or why[, changed_after_result]); docs/model.md "Body babbling and the
# object lift" (where the paper gives no value: ours)
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's robot (Eq. 9); any other "
                "learner runs beside it through the same protocol (issue 28)"),
    "demos": ("published", f"25 human demonstrations ({P07})"),
    "iterations": ("ours", "robot tries"),
    "styles": ("ours", "the human's lift styles and their weights (docs/model.md)"),
    "epsilon": ("published", f"Viterbi threshold epsilon = 0 ({P07})"),
    "hmm_states": ("ours", "hidden states per action HMM (docs/model.md)"),
    "hmm_warm_start": ("ours", "beyond the paper (the setting's help)"),
    "normalise": ("ours", "Viterbi log likelihood per frame (docs/model.md)"),
    "sensor_noise": ("ours", "joint-angle sensor noise (docs/model.md)"),
    "human_timing_noise": ("ours", "motor noise (docs/model.md)"),
    "human_gain_noise": ("ours", "motor noise (docs/model.md)"),
    "robot_timing_noise": ("ours", "motor noise (docs/model.md)"),
    "robot_gain_noise": ("ours", "motor noise (docs/model.md)"),
    "human_grip": ("ours", "grips (docs/model.md)"),
    "robot_grip": ("ours", "grips: the robot cannot lift one-handed (docs/model.md)"),
    "human_torque": ("ours", "grips (docs/model.md)"),
    "robot_torque": ("ours", "grips (docs/model.md)"),
    "smoothing": ("ours", "Gaussian smoothing of motor programs (docs/model.md)"),
    "robot_offset": ("ours", "the robot's workspace frame O_r (docs/model.md)"),
    "robot_scale": ("ours", "the robot's workspace frame O_r (docs/model.md)"),
    "map_frames": ("published", f"states mapped through O_h and O_r ({P07})"),
    "max_actions": ("ours", "capacity of the action library"),
    "push_train": ("ours", "training pushes per direction (docs/model.md)"),
    "push_demos": ("published", f"20 pushes per direction classified ({P07})"),
}


def constants() -> list[Constant]:
    return [
        Constant("env.N_BOX_STATES", env.N_BOX_STATES, "ours",
                 "(x, y, theta) bins of the box in the workspace frame (docs/model.md)"),
        Constant("physics.BOX_MASS", physics.BOX_MASS, "ours", "kg (docs/model.md)"),
        Constant("physics.STRETCH_PER_WEIGHT", physics.STRETCH_PER_WEIGHT, "ours",
                 "m of grip-spring stretch per box weight (docs/model.md)"),
        Constant("physics.GRASP_DISTANCE", physics.GRASP_DISTANCE, "ours",
                 "a hand this close to a side grips it (docs/model.md)"),
    ]
