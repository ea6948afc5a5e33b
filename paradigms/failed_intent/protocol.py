"""Re-enacting intended acts (Meltzoff 1995): one simulated infant, five toys.

Two accounts of development (`--set development=`), one protocol (`experience.py`): the
infant lives its months of the shared experience schedule on other toys, then meets the
five test toys new, and everything it does follows from what it learned, its means to a
goal included (it plans its own commands and corrects them in the physics).
* experience (the default): each term of its Learner is used as the gate reads it from
  the evidence;
* maturation: the same life and test, with the terms gated by the age timeline
  (`Learner(..., stage=subject.stage)`); maturation changes only the gating.

`--set protocol=familiarisation` (with `development=maturation` only) runs instead the
earlier protocol, kept as a named alternative (`maturation.py`): familiarisation on the
test toys themselves, and the stage rule and the Like-Me label rule decide.
"""

from __future__ import annotations

from infantsim import agents, development
from infantsim.errors import InfantsimError
from infantsim.protocol import (Contrast, Design, Measure, Paradigm, Published,
                                Setting, Subject, SubjectResult, counterbalance_setting, parse_choice,
                                parse_float, parse_int)

from .acts import THRESHOLDS, sweep_measure
from .experience import run_experience
from .maturation import run_maturation
from .other_learner import run_agent
from .toys import TOYS

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder

SETTINGS = {
    "protocol": Setting("shared", parse_choice("shared", "familiarisation"),
                        "shared: both accounts live the experience schedule and meet the "
                        "test toys new (the default); familiarisation: the earlier maturation "
                        "protocol (with development=maturation only): familiarisation on the "
                        "test toys, the stage rule and the Like-Me label rule"),
    "familiar_acts": Setting(None, parse_int(1, 1000), "protocol=familiarisation: watched target "
                             "acts (and manipulations) of each test toy before the test (default 8)"),
    "play_attempts": Setting(3, parse_int(0, 20), "attempts in a response period without an inferred goal"),
    "play_target_rate": Setting(None, parse_float(0.0, 1.0),
                                "protocol=familiarisation: P(a play attempt is the target act) "
                                "(default 0.07)"),
    "motor_noise": Setting(0.008, parse_float(0.0, 0.1), "SD (m) of where the infant's hand "
                           "ends a motor command (a play program's keyframe, or a 0.1 s command)"),
    "action_selection": Setting("map", parse_choice("map", "sample"),
                                "how the infant picks its own commands: map (the most probable, "
                                "Eq. 5 and 9 as written) or sample (probability matching, the "
                                "paper's alternative)"),
    "threshold": Setting(0.5, parse_float(0.0, 1.0), "P(target goal) above which the infant re-enacts it"),
    "own_tries": Setting(None, parse_int(0, 100),
                         "protocol=familiarisation: tries of each own program per test toy in "
                         "play (default 2)"),
    "intent": Setting(None, parse_choice("product", "per_step", "accumulated"),
                      "shared protocol: how the goal is read off the watched attempts: product (the "
                      "learner's per-step model, Eq. 8 terms multiplied over steps; the default), "
                      "per_step (the mean of per-step Eq. 8 posteriors) or accumulated "
                      "(IntentTracker)"),
    "adult_goal_rate": Setting(None, parse_float(0.0, 1.0),
                               "shared protocol: share of the adults' everyday acts on objects that "
                               "complete the object's act, the rest is handling (default 0.5)"),
    "free_play": Setting(None, parse_choice("handle", "reproduce", "habit"),
                         "shared protocol: without an inferred goal the infant handles the toy "
                         "(handle; the default) or first seeks a part at its site, as often as "
                         "its own object play produced that (reproduce) or chose it (habit); "
                         "issue 27's variants"),
    "counterbalance": counterbalance_setting("the five test toys"),
    **development.SETTINGS,
    "learner": Setting(agents.DEFAULT, agents.parse_learner,
                       "who is the infant (shared protocol): bayesian (the toolkit's Learner) or "
                       "another learner (docs/learners.md), which lives the same months through "
                       "the protocol and gives every command of its response itself"),
}
# settings of one protocol only (None: not set), and their defaults
FAMILIARISATION_ONLY = {"familiar_acts": 8, "play_target_rate": 0.07, "own_tries": 2}
SHARED_ONLY = {"intent": "product", "adult_goal_rate": 0.5, "free_play": "handle"}


def familiarisation(p) -> bool:
    return p.get("protocol") == "familiarisation"


def resolve(params: dict) -> dict:
    """Refuse a setting of the other protocol, then fill in the defaults."""
    p = dict(params)
    if familiarisation(p) and development.is_experience(p):
        raise InfantsimError("--set protocol=familiarisation is the maturation account's earlier "
                             "protocol; add --set development=maturation, or drop it")
    mine, other = ((FAMILIARISATION_ONLY, SHARED_ONLY) if familiarisation(p)
                   else (SHARED_ONLY, FAMILIARISATION_ONLY))
    if familiarisation(p) and p["learner"] != agents.DEFAULT:
        raise InfantsimError("--set protocol=familiarisation is the maturation account's own "
                             "rules; another learner lives the shared protocol: drop one")
    wrong = [k for k in other if p[k] is not None]
    if wrong:
        proto = "familiarisation" if other is FAMILIARISATION_ONLY else "shared"
        raise InfantsimError(f"--set {wrong[0]} applies with --set protocol={proto} only; "
                             "drop it, or choose that protocol")
    for k, v in {**mine, **other}.items():
        if p[k] is None:
            p[k] = v
    return p


MEASURES = tuple([Measure("target_acts", "target acts produced, 0-5", "count", 0, 5)]
                 + [Measure(sweep_measure(t), f"target acts had the decision threshold been {t:g} "
                            "(shared protocol)", "count", 0, 5, alias_of="target_acts")
                    for t in THRESHOLDS]
                 + [Measure(f"target_act_{t}", f"1 if the {t} target act was produced", "binary") for t in TOYS]
                 + [Measure(f"latency_{t}", f"seconds to the first {t} target act", "latency",
                            unit="s") for t in TOYS])

M95 = "Meltzoff (1995), Exp. 1"
DESIGN = Design(
    measures=MEASURES,
    study="Meltzoff (1995): re-enactment of intended acts by 18-month-olds",
    # n: about 10 infants per group (A, ../shared/reference/infant-studies.md), for the
    # accounts table's likelihood; no SD is given
    published=(
        Published("target_acts", 3.8, "A", condition="demonstration_target", age_months=18.0, source=M95, n=10),
        Published("target_acts", 3.5, "A", condition="demonstration_intention", age_months=18.0, source=M95, n=10),
        Published("target_acts", 1.2, "A", condition="adult_manipulation", age_months=18.0, source=M95, n=10),
        Published("target_acts", 0.9, "A", condition="baseline", age_months=18.0, source=M95, n=10),
    ),
    # the planned comparisons of Exp. 1, and Exp. 2's human against device
    contrasts=(
        Contrast("target_acts", "condition", ("demonstration_intention", "demonstration_target"), "Exp. 1: DI vs DT"),
        Contrast("target_acts", "condition", ("demonstration_intention", "baseline"), "Exp. 1: DI vs BL"),
        Contrast("target_acts", "condition", ("demonstration_intention", "adult_manipulation"), "Exp. 1: DI vs AM"),
        Contrast("target_acts", "condition", ("demonstration_target", "baseline"), "Exp. 1: DT vs BL"),
        Contrast("target_acts", "condition", ("demonstration_target", "adult_manipulation"), "Exp. 1: DT vs AM"),
        Contrast("target_acts", "condition", ("demonstration_intention", "device"), "Exp. 2: human vs device"),
        *(Contrast(sweep_measure(t), "condition", ("demonstration_intention", "device"),
                   f"Exp. 2: human vs device, threshold {t:g}") for t in THRESHOLDS),
    ),
    plot_by_age=("target_acts",),
)


def run_subject(subject: Subject) -> SubjectResult:
    if familiarisation(subject.params):
        return run_maturation(subject)
    if subject.params["learner"] != agents.DEFAULT:
        return run_agent(subject)
    return run_experience(subject)       # both accounts: the stage gates under maturation


TRIAL_COLUMNS = {     # trials.csv (`infantsim.codebook`): one row per test toy
    "toy": ("text", "", "the test toy"),
    "position": ("integer", "", "its place in the infant's order of toys, 1 to 5"),
    "p_target_goal": ("number", "", "P(target goal | the watched attempts), Eq. 6-8 times the "
                      "Like-me correspondence (empty without a demonstration)"),
    "like_me": ("number", "", "the correspondence of the demonstrator's body with its own, 0 to 1"),
    "response": ("text", "", "what it did in the response period"),
    "target_act": ("boolean", "", "it produced the target act"),
    "latency": ("number", "s", "seconds to the target act (empty: none)"),
    "attempts": ("number", "", "attempts at the part (a grasp or a miss)"),
    "failed_attempts": ("number", "", "attempts not followed by the target act"),
    "corrected": ("boolean", "", "it reached the target act after a failed attempt"),
    "commands": ("number", "", "0.1 s motor commands it gave"),
    "demonstration_reached_target": ("boolean", "", "protocol=familiarisation: the demonstration "
                                     "reached the target"),
}


PARADIGM = Paradigm(
    name=NAME,
    title="Failed-intent re-enactment: 18-month-olds do what the adult meant to do",
    reference="Meltzoff (1995), Exps. 1-2; Shon et al. (2007), sections 2.3 and 3.1",
    conditions={"demonstration_target": {"demonstration": "demonstration_target", "demonstrator": "hand"},
                "demonstration_intention": {"demonstration": "demonstration_intention", "demonstrator": "hand"},
                "adult_manipulation": {"demonstration": "adult_manipulation", "demonstrator": "hand"},
                "baseline": {"demonstration": "baseline", "demonstrator": "hand"},
                "device": {"demonstration": "device", "demonstrator": "device"}},
    default_conditions=("demonstration_target", "demonstration_intention", "adult_manipulation",
                        "baseline", "device"),
    default_ages=(18.0,),
    default_n=10,             # Meltzoff (1995)'s groups (about 10); docs/development.md for larger N
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    resolve=resolve,
    demo="infantsim.paradigms.failed_intent.replicate:demo",
    # the Bayesian infant's threshold sweep (its P(target goal) at other thresholds)
    internal_measures=tuple(sweep_measure(t) for t in THRESHOLDS),
    trial_columns=TRIAL_COLUMNS,
)
