"""Development from experience: one experience schedule shared by every paradigm.

The paper's thesis (section 2.2): "the fundamental algorithms used by infants to perform
imitation may not change significantly over time. Rather, more complex imitation occurs
because infants gradually learn more complex models". So in the default mode,
`development=experience`, an infant of age A is a learner that has lived A months of this
schedule, and what it can do follows from what it has learned (see `Learner.evidence`).
The paper's age timeline stays available as the alternative hypothesis,
`development=maturation` (`infantsim.stages.Timeline`).

The schedule says how many hours of each kind of experience an infant has had by an age:

    hours_k(A) = integral from onset_k to A of  awake(a) * share_k(a) * 30.44 da

and the simulation samples them at one rate per kind (`EPISODES_PER_HOUR`), the same for
every paradigm. A paradigm turns each kind into episodes in its own world: a babbling
episode is one motor command; a watched action is one demonstration, watched from start
to end; object play is one try of an own motor program on a toy; a watched goal choice
is one occasion on which the infant sees which goal someone chose.

All numbers are ours unless a source is named, and every one can be changed: the whole
kind for one run with `--set experience.KIND=FACTOR` (0 removes it; 2 doubles it).

| kind | onset | share of waking time | why |
| --- | --- | --- | --- |
| babbling | -6 months | 1.0 before birth, 0.5 after | fetal movements are established by 14 weeks' gestation (de Vries, Visser & Prechtl 1982); after birth most waking time holds spontaneous movement (ours) |
| watched_actions | birth | 0.05 at birth, rising linearly to 0.25 at 24 months | in head-camera views hands acting come to dominate over faces through the first two years (Fausey, Jayaraman & Smith 2016; the shares are ours) |
| object_play | 3 months | 0 at 3 months, rising linearly to 0.30 at 12 months, then flat | reaching begins at about 3-5 months (Thelen et al. 1993); toddlers spend much of their waking time handling objects (Karasik, Tamis-LeMonda & Adolph 2011; the share is ours) |
| watched_goals | birth | as watched_actions | a goal choice is seen at the end of a watched action |

Waking hours per day: 24 minus the mean sleep of Galland, Taylor, Elder & Herbison (2012,
Sleep Med Rev 16:213): 14.6 h at 0-2 months, 13.6 h at 3-5, 12.6 h at 6-11, 12.9 h at
12-23, 12.0 h at 2 years; linear between the midpoints of those bands. Before birth we
count 4 active hours a day (ours).

Sampling rates (simulated episodes per hour of the activity, ours, one per kind): 1 motor
command; 0.1 watched demonstrations (one every 10 hours of watching hands act); 0.05 own
tries on objects; 1 watched goal choice. They only make a lifetime tractable to simulate;
the same numbers serve every paradigm, and the sensitivity table of the report halves
and doubles each.

Infants differ in how much of each experience they get: each subject's amount of a kind
is Poisson around its own expected amount, which is the schedule's times a gamma factor
with mean 1 and coefficient of variation `EXPERIENCE_CV` (0.25, ours).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .errors import InfantsimError
from .learner import GATES, TERMS
from .protocol import Setting, parse_choice, parse_float

KINDS = ("babbling", "watched_actions", "object_play", "watched_goals")
DAYS_PER_MONTH = 30.44
PRENATAL_START = -6.0          # months: the schedule begins here
SCHEDULE_END = 36.0            # months: the oldest age the schedule describes
EXPERIENCE_CV = 0.25

# (age in months, mean hours of sleep) at the midpoints of Galland et al.'s (2012) bands
_SLEEP = ((1.0, 14.6), (4.0, 13.6), (8.5, 12.6), (17.5, 12.9), (24.0, 12.0))
PRENATAL_ACTIVE_HOURS = 4.0

EPISODES_PER_HOUR = {"babbling": 1.0, "watched_actions": 0.1, "object_play": 0.05,
                     "watched_goals": 1.0}


def awake_hours(age: float) -> float:
    """Hours awake per day at an age in months (before birth: active hours)."""
    if age < 0.0:
        return PRENATAL_ACTIVE_HOURS
    ages, sleep = zip(*_SLEEP)
    return 24.0 - float(np.interp(age, ages, sleep))


def _ramp(age: float, a0: float, v0: float, a1: float, v1: float) -> float:
    return float(np.interp(age, (a0, a1), (v0, v1)))


def share(kind: str, age: float) -> float:
    """The share of waking time spent in each kind of experience (see the module table)."""
    if kind == "babbling":
        return 1.0 if age < 0.0 else 0.5
    if kind in ("watched_actions", "watched_goals"):
        return 0.0 if age < 0.0 else _ramp(age, 0.0, 0.05, 24.0, 0.25)
    if kind == "object_play":
        return 0.0 if age < 3.0 else _ramp(age, 3.0, 0.0, 12.0, 0.30)
    raise InfantsimError(f"unknown kind of experience {kind!r}; known: {', '.join(KINDS)}")


@functools.lru_cache(maxsize=4096)
def hours(kind: str, age: float, step: float = 0.05) -> float:
    """Cumulative hours of a kind of experience from the schedule's start to `age` (cached:
    every subject's life asks for the same month ends)."""
    if age <= PRENATAL_START:
        return 0.0
    n = max(1, int(math.ceil((age - PRENATAL_START) / step)))
    a = np.linspace(PRENATAL_START, age, n + 1)
    mid = (a[:-1] + a[1:]) / 2
    rate = _awake_hours_at(mid) * _share_at(kind, mid) * DAYS_PER_MONTH
    return float((rate * np.diff(a)).sum())


def _awake_hours_at(age: np.ndarray) -> np.ndarray:
    """`awake_hours` at every age of an array (the same numbers, at once)."""
    ages, sleep = zip(*_SLEEP)
    return np.where(age < 0.0, PRENATAL_ACTIVE_HOURS, 24.0 - np.interp(age, ages, sleep))


def _share_at(kind: str, age: np.ndarray) -> np.ndarray:
    """`share` at every age of an array (the same numbers, at once)."""
    if kind == "babbling":
        return np.where(age < 0.0, 1.0, 0.5)
    if kind in ("watched_actions", "watched_goals"):
        return np.where(age < 0.0, 0.0, np.interp(age, (0.0, 24.0), (0.05, 0.25)))
    if kind == "object_play":
        return np.where(age < 3.0, 0.0, np.interp(age, (3.0, 12.0), (0.0, 0.30)))
    return np.array([share(kind, x) for x in age])        # (an unknown kind: its error)


@dataclass(frozen=True)
class Schedule:
    """The experience schedule with per-kind factors (`--set experience.KIND=FACTOR`) and
    sampling rates. `expected(kind, age)` is the mean number of simulated episodes by an
    age; `lifetime(age, rng)` draws one infant's experience month by month."""

    factors: Mapping[str, float] = field(default_factory=dict)
    rates: Mapping[str, float] = field(default_factory=lambda: dict(EPISODES_PER_HOUR))
    cv: float = EXPERIENCE_CV

    def __post_init__(self):
        for k in list(self.factors) + list(self.rates):
            if k not in KINDS:
                raise InfantsimError(f"unknown kind of experience {k!r}; known: {', '.join(KINDS)}")

    def expected(self, kind: str, age: float) -> float:
        return (hours(kind, age) * self.rates.get(kind, EPISODES_PER_HOUR[kind])
                * self.factors.get(kind, 1.0))

    def lifetime(self, age: float, rng: np.random.Generator) -> list[tuple[float, dict[str, int]]]:
        """One infant's experience up to `age`: (age at the end of the month, episodes of
        each kind in that month), month by month from the schedule's start. Each kind is
        Poisson around the schedule's amount times the infant's own gamma factor."""
        shape = 1.0 / self.cv ** 2 if self.cv > 0 else None
        own = {k: (rng.gamma(shape, 1.0 / shape) if shape else 1.0) for k in KINDS}
        edges = [PRENATAL_START]
        while edges[-1] < age - 1e-9:
            edges.append(min(edges[-1] + 1.0, age))
        out, before = [], {k: 0.0 for k in KINDS}
        for a in edges[1:]:
            month = {}
            for k in KINDS:
                now = self.expected(k, a)
                month[k] = int(rng.poisson(max(now - before[k], 0.0) * own[k]))
                before[k] = now
            out.append((a, month))
        return out


def check_age(age: float) -> None:
    if not (PRENATAL_START <= float(age) <= SCHEDULE_END):
        raise InfantsimError(f"age {age:g} months is outside the experience schedule "
                             f"({PRENATAL_START:g} to {SCHEDULE_END:g}); choose an age in that range")


# a subject's work grows with its experience: at 36 months every kind x10 takes a maze or
# failed-intent subject ~16 s, x100 3 to 5 minutes; x20 keeps it within about a minute.
# Provenance: ours, an input bound set from those timings (issue 25), not from any result;
# it shapes no result within it (the previous bound, 100, was lowered for time, not a check)
MAX_FACTOR = 20.0


def parse_factor(key: str, text: str) -> float:
    return parse_float(0.0, MAX_FACTOR)(key, text)


parse_factor.accepts = f"number 0 to {MAX_FACTOR:g} (a factor: 0 removes the kind, 2 doubles it)"


# settings of the two accounts, for every paradigm whose learner has the four terms
MODE_SETTINGS = {
    "development": Setting("experience", parse_choice("experience", "maturation"),
                           "experience: age is accumulated experience and the stage is "
                           "measured; maturation: the paper's age timeline gates the terms"),
    # Provenance: ours, the issue 26 design (the paper's thesis, section 2.2: one algorithm
    # whose models grow with data), chosen before any result; the others stay beside it
    "gate": Setting("bayes", parse_choice(*GATES),
                    "bayes: each term is used as far as Bayesian model comparison says its "
                    "contexts are informative (graded); evidence: a term is used, whole, once "
                    "usable_evidence is reached (a threshold); none: every term always used"),
    # Provenance: ours, set before any result was seen: even prior odds are the
    # conventional choice when neither model is favoured (Kass & Raftery 1995, JASA 90:773)
    "prior_odds": Setting(1.0, parse_float(0.0, 1e6),
                          "gate=bayes: prior odds, for every term, that a context carries a "
                          "distribution of its own against the pooled one (1: even odds)"),
    "usable_evidence": Setting(1.0, parse_float(0.0, 1e6),
                               "gate=evidence: effective observations per free parameter at "
                               "which a term counts as usable (one criterion for all four)"),
}


def learner_options(params: Mapping) -> dict:
    """The Learner's keyword arguments of the two accounts' settings."""
    return {"gate": params.get("gate", "bayes"), "prior_odds": float(params.get("prior_odds", 1.0)),
            "usable_evidence": float(params.get("usable_evidence", 1.0))}
# ... and for paradigms whose subjects live the schedule before the test
SETTINGS = {
    **MODE_SETTINGS,
    **{f"experience.{k}": Setting(1.0, parse_factor, f"scale the schedule's {k.replace('_', ' ')} "
                                  "(0 removes it)") for k in KINDS},
}


def schedule_of(params: Mapping) -> Schedule:
    """The schedule of a run's parameters (the experience.* factors)."""
    return Schedule({k: float(params.get(f"experience.{k}", 1.0)) for k in KINDS})


def is_experience(params: Mapping) -> bool:
    return params.get("development") == "experience"


RECORD_COLUMNS = tuple(["stage_expected"] + [f"use_{t}" for t in TERMS]
                       + [f"evidence_{t}" for t in TERMS] + [f"usable_age_{t}" for t in TERMS])


class Milestones:
    """The age at which each term of a learner first counted as usable, watched month by
    month over its simulated life (NaN: not yet usable at the test)."""

    def __init__(self):
        self.first: dict[str, float] = {}

    def check(self, learner, age: float) -> None:
        for t, ok in learner.usable().items():
            if ok and t not in self.first:
                self.first[t] = float(age)

    def record(self, learner) -> dict:
        """The development columns of subjects.csv: the stage reached (discrete and
        expected), each term's use (`Learner.uses`) and evidence, and the age at which
        each term first counted as usable."""
        ev = learner.evidence()
        out = {"stage": int(learner.stage), "stage_expected": float(learner.stage_expected)}
        out.update({f"use_{t}": float(u) for t, u in learner.uses().items()})
        out.update({f"evidence_{t}": float(ev[t]) for t in TERMS})
        out.update({f"usable_age_{t}": self.first.get(t, float("nan")) for t in TERMS})
        return out
