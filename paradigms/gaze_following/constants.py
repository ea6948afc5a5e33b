"""Gaze following's constants and the provenance of its settings (`infantsim list
gaze_following`). Values are read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from infantsim.constants import UNDECLARED, Constant

from . import protocol

SHARED = ("schedule", "learner", "acuity", "timeline")
B02, B05 = "Brooks & Meltzoff 2002", "Brooks & Meltzoff 2005"
# docs/development.md "Disagreements that remain (social)": chosen from a grid in a throwaway script
GRID = ("chosen from a grid for how often the model's own age contrasts hold over seeds "
        "0-9 (a quick Monte Carlo without images; the script was not kept, so it cannot be "
        "rerun; no infant data), with the paradigm's earlier rule (issue 11); kept as they "
        "were under the Learner's one rule (issue 26)")

# key -> (provenance, source or why[, changed_after_result]); docs/model.md "Facial imitation and
# gaze following"
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's prior model of others' actions (section 4.2); any other learner runs "
                "beside it through the same protocol (issue 28)"),
    "trials": ("published", f"4 trials, a looking score over them ({B05})"),
    "n_objects": ("published", f"the adult turns to one of two toys ({B02})"),
    "counterbalance": ("ours", "the target objects cycled over the trials"),
    "look": ("ours", "the first look drawn from P(target): probability matching, Eq. 5's "
             "alternative to the MAP"),
    "closed_turn_share": ("ours", "set before any result was seen (docs/model.md)"),
    "covered_turn_share": ("ours", "set before any result was seen (docs/model.md)"),
    "self_closed_share": ("calibrated", GRID, True),
    "self_covered_share": ("calibrated", f"half of self_closed_share, {GRID}", True),
    "self_experience": ("ours", "none: no training study"),
    "geometry": ("published", "given: the paper's robot reads the head pose's likelihood at "
                 "each object's direction (Shon et al. 2007, section 4.2); learned is issue 27's "
                 "variant, ours"),
    "response": ("ours", "immediate: the paper's model has no timing; hazard is issue 27's "
                 "variant, set before any result"),
    "shift_rate": ("ours", "set before any result (issue 27): without a cue, an infant looks "
                   "from a still face to the toys after about 3 s on average"),
    "cued_shift_rate": ("ours", "set before any result (issue 27): sure where to look, it looks "
                        "after about 0.4 s, a few hundred ms as infants' saccade latencies"),
    "response_window_s": ("ours", "set before any result (issue 27): a look later than 5 s "
                          "after the turn is not counted as following it"),
}


def constants() -> list[Constant]:
    return [
        Constant("protocol.WHERE_RANGE, WHERE_BIN_DEG", (protocol.WHERE_RANGE, protocol.WHERE_BIN_DEG),
                 "ours", "geometry=learned: the things an adult turns to lie within +-45 degrees "
                 "of her midline, counted in 10-degree bins; set before any result (issue 27)"),
        Constant("protocol.HUE_BINS x SIZE_BINS", (protocol.HUE_BINS, protocol.SIZE_BINS),
                 "unknown", f"{UNDECLARED}: bins of the learned prior over object features"),
    ]
