"""Re-enacting intended acts (Meltzoff 1995): one simulated infant, five toys.

Two accounts of development (`--set development=`):
* experience (the default): `experience.py`. The infant lives its months of the shared
  experience schedule on other toys, and everything it does follows from what it learned.
* maturation: `maturation.py`, the earlier protocol, kept as the alternative hypothesis:
  the age timeline gives the stage, and the stage rule and the Like-Me label rule decide.
"""

from __future__ import annotations

from infantsim import development
from infantsim.errors import InfantsimError
from infantsim.protocol import (Contrast, Design, Measure, Paradigm, Published,
                                Setting, Subject, SubjectResult, counterbalance_setting, parse_choice,
                                parse_float, parse_int)

from .acts import THRESHOLDS, sweep_measure
from .experience import run_experience
from .maturation import run_maturation
from .toys import TOYS

NAME = __package__.rpartition(".")[2]     # a paradigm is named by its folder

SETTINGS = {
    "familiar_acts": Setting(None, parse_int(1, 1000), "maturation: watched target acts (and "
                             "manipulations) of each test toy before the test (default 8)"),
    "play_attempts": Setting(3, parse_int(0, 20), "attempts in a response period without an inferred goal"),
    "play_target_rate": Setting(None, parse_float(0.0, 1.0),
                                "maturation: P(a play attempt is the target act) (default 0.07)"),
    "motor_noise": Setting(0.008, parse_float(0.0, 0.1), "SD (m) of the infant's keyframe positions"),
    "threshold": Setting(0.5, parse_float(0.0, 1.0), "P(target goal) above which the infant re-enacts it"),
    "own_tries": Setting(None, parse_int(0, 100),
                         "maturation: tries of each own program per test toy in play (default 2)"),
    "intent": Setting(None, parse_choice("product", "per_step", "accumulated"),
                      "experience: how the goal is read off the watched attempts: product (the "
                      "learner's per-step model, Eq. 8 terms multiplied over steps; the default), "
                      "per_step (the mean of per-step Eq. 8 posteriors) or accumulated "
                      "(IntentTracker)"),
    "adult_goal_rate": Setting(None, parse_float(0.0, 1.0),
                               "experience: share of the adults' everyday acts on objects that "
                               "complete the object's act, the rest is handling (default 0.5)"),
    "counterbalance": counterbalance_setting("the five test toys"),
    **development.SETTINGS,
}
# settings of one account only (None: not set), and their defaults
MATURATION_ONLY = {"familiar_acts": 8, "play_target_rate": 0.07, "own_tries": 2}
EXPERIENCE_ONLY = {"intent": "product", "adult_goal_rate": 0.5}


def resolve(params: dict) -> dict:
    """Refuse a setting of the other account, then fill in the defaults."""
    p = dict(params)
    mine, other = ((EXPERIENCE_ONLY, MATURATION_ONLY) if development.is_experience(p)
                   else (MATURATION_ONLY, EXPERIENCE_ONLY))
    wrong = [k for k in other if p[k] is not None]
    if wrong:
        mode = "maturation" if other is MATURATION_ONLY else "experience"
        raise InfantsimError(f"--set {wrong[0]} applies with --set development={mode} only; "
                             "drop it, or choose that account")
    for k, v in {**mine, **other}.items():
        if p[k] is None:
            p[k] = v
    return p


MEASURES = tuple([Measure("target_acts", "target acts produced, 0-5", "count", 0, 5)]
                 + [Measure(sweep_measure(t), f"target acts had the decision threshold been {t:g} "
                            "(experience mode)", "count", 0, 5) for t in THRESHOLDS]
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
    if development.is_experience(subject.params):
        return run_experience(subject)
    return run_maturation(subject)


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
    default_n=10,             # Meltzoff (1995)'s groups (about 10); README for larger N
    settings=SETTINGS,
    design=DESIGN,
    run_subject=run_subject,
    resolve=resolve,
    demo="infantsim.paradigms.failed_intent.replicate:demo",
)
