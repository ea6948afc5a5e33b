"""Failed intent's constants and the provenance of its settings (`infantsim list
failed_intent`). Values are read from the live modules; see `infantsim.constants`."""

from __future__ import annotations

from infantsim.constants import UNDECLARED, Constant

from . import acts, experience, maturation, protocol

SHARED = ("schedule", "learner", "timeline")

# key -> (provenance, source or why[, changed_after_result]); docs/model.md "Failed intent"
SETTINGS = {
    "learner": ("ours", "bayesian: the toolkit's Learner, the paper's model (Eq. 1-9); any other learner runs "
                "beside it through the same protocol (issue 28)"),
    "protocol": ("ours", "shared: both accounts live the same schedule, so maturation changes "
                 "only the gating (issue 26); familiarisation: the earlier protocol"),
    "action_selection": ("published", "map: the MAP command of Eq. 9 (Shon et al. 2007); "
                         "sample: probability matching, beside it"),
    "familiar_acts": ("ours", "protocol=familiarisation: watched target acts and manipulations "
                      "of each test toy before the test"),
    "play_attempts": ("ours", "attempts in a response period without a goal"),
    "play_target_rate": ("ours", "protocol=familiarisation: P(a play attempt is the target act)"),
    "motor_noise": ("ours", "SD of the infant's keyframe positions (8 mm)"),
    "threshold": ("ours", "P(target) above which the infant pursues it; the response is also "
                  "scored over acts.THRESHOLDS"),
    "own_tries": ("ours", "protocol=familiarisation: tries of each own program per test toy in play"),
    "intent": ("published", "product: the per-step terms of Eq. 8 multiplied over the watched "
               "steps, P(g) once (Shon et al. 2007, Eq. 8)"),
    "adult_goal_rate": ("ours", "share of adults' everyday acts on objects that complete the "
                        "object's act"),
    "counterbalance": ("published", "the five toys in counterbalanced order (Meltzoff 1995)"),
    "free_play": ("ours", "handle: the toolkit's earlier free play; reproduce is issue 27's "
                  "variant (Piaget's secondary circular reactions), set before any result; "
                  "habit was added after reproduce was seen not to lift the baseline, and is "
                  "in effect a fixed 0.5 (its own play's fair coin)", True),
}


def constants() -> list[Constant]:
    e = experience
    p = protocol.PARADIGM.parameters({}, protocol.PARADIGM.default_conditions[0])
    learner = e.new_learner(p)
    world = ("24 states (3 hand x 2 part bins, held) until 5076e8e, changed after a test found "
             "no age effect ('the generic 24-state world is learned by 6 months', issue 26); "
             "336 -> 504 in issue 26 (the hand's contact with the part, for the infant's own "
             "means)")
    return [
        Constant("experience.N_STATES", e.N_STATES, "ours", "the world's states: hand bins x "
                 "part bins x contact (away, at, holding) x quadrant around the site", True, world),
        Constant("experience.HAND_BINS", e.HAND_BINS, "ours", "m, the hand's distance to the site",
                 True, world),
        Constant("experience.PART_BINS", e.PART_BINS, "ours",
                 "m, the moved part's distance to the site", True, world),
        Constant("new_learner: goal_space", learner.goal_prior.n_outcomes, "ours",
                 "goals are object states, so P(g) is over every state; it sets when P(g) "
                 "is used"),
        Constant("HandEffects: forward pseudocount", learner.forward.hist.alpha, "ours",
                 "per effect of the hand's forward model, as the maze's (issue 26)"),
        Constant("experience.N_ACTIONS", e.N_ACTIONS, "ours",
                 "the infant's 0.1 s commands, and an adult's hand read in the same terms: "
                 "reach, 8 directions, stay, grasp, release (issue 26)"),
        Constant("experience.POINT_NOISE", e.POINT_NOISE, "ours",
                 "m, SD of seeing a body point; sets sigma_own of the Like-Me correspondence"),
        Constant("experience.OWN_ARM", e.OWN_ARM, "unknown",
                 f"{UNDECLARED}: the infant's upper arm and forearm (m)"),
        Constant("experience.ADULT_ARM", e.ADULT_ARM, "unknown",
                 f"{UNDECLARED}: the adult's upper arm and forearm (m)"),
        Constant("acts.PERIOD", acts.PERIOD, "published",
                 "s of response per toy: about 20 s (Meltzoff 1995)"),
        Constant("acts grips (human, slip, infant)",
                 (acts.HUMAN_GRIP, acts.SLIP_GRIP, acts.INFANT_GRIP), "unknown",
                 f"{UNDECLARED} (N; a slip is a 3 N grip)"),
        Constant("maturation.BINS", maturation.BINS, "ours",
                 "maturation: bins of the hand's distance to the goal site"),
        Constant("maturation.LIKE_ME", sorted(maturation.LIKE_ME), "ours",
                 "maturation: goals are attributed only to a demonstrator labelled so"),
    ]
