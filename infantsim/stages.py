"""Developmental stages: the four terms of Eq. 8 unlock one by one (paper section 3.1).

| stage | name               | component unlocked       | term of Eq. 8    | default onset |
|-------|--------------------|--------------------------|------------------|---------------|
| 1     | body babbling      | forward model            | P(s_t+1|a_t,s_t) | -3 months     |
| 2     | body imitation     | prior model (policy)     | P(a_t|s_t,s_G)   | birth (0)     |
| 3     | object imitation   | state model              | P(s_t|s_G)       | 9 months      |
| 4     | inferring intent   | goal prior               | P(s_G)           | 18 months     |

Onsets follow ../shared/reference/infant-studies.md (approximate ages): neonates imitate
at birth, deferred imitation on objects from 9-14 months, re-enactment of intended acts at
18 months. Stage 1 starts before birth (prenatal movement); the default timeline runs from
-3 to 36 months. Pass another `Timeline` (or `--timeline` on the CLI) to override it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

from .errors import InfantsimError


class Stage(IntEnum):
    BODY_BABBLING = 1
    BODY_IMITATION = 2
    OBJECT_IMITATION = 3
    INFERRING_INTENT = 4


@dataclass(frozen=True)
class Timeline:
    """Age in months -> stage. `onsets[i]` is the age at which stage i+1 begins."""

    onsets: tuple[float, float, float, float] = (-3.0, 0.0, 9.0, 18.0)
    end: float = 36.0

    def __post_init__(self):
        o = tuple(float(x) for x in self.onsets)
        if len(o) != 4 or not all(math.isfinite(x) for x in o + (float(self.end),)):
            raise InfantsimError("a timeline needs four finite stage onsets and an end age")
        if not all(a < b for a, b in zip(o, o[1:] + (float(self.end),))):
            raise InfantsimError(
                f"timeline onsets must increase and end after the last one, got {o} end {self.end}")
        object.__setattr__(self, "onsets", o)
        object.__setattr__(self, "end", float(self.end))

    def stage_at(self, age_months: float) -> Stage:
        a = float(age_months)
        if not (self.onsets[0] <= a <= self.end):
            raise InfantsimError(
                f"age {age_months:g} months is outside the timeline "
                f"({self.onsets[0]:g} to {self.end:g}); choose an age in that range")
        stage = 1
        for i, onset in enumerate(self.onsets):
            if a >= onset:
                stage = i + 1
        return Stage(stage)

    @classmethod
    def parse(cls, text: str) -> Timeline:
        """'-3,0,9,18,36': onsets of stages 1-4 in months, then the end of the timeline."""
        try:
            vals = [float(v) for v in text.split(",")]
        except ValueError:
            vals = []
        if len(vals) != 5:
            raise InfantsimError(
                f"--timeline expects five comma-separated numbers (onsets of stages 1-4, then "
                f"the end), e.g. --timeline=-3,0,9,18,36; got {text!r}")
        return cls(tuple(vals[:4]), vals[4])

    def to_text(self) -> str:
        """The --timeline text; it parses back to the same timeline (exact floats)."""
        return ",".join(f"{v:g}" if float(f"{v:g}") == v else repr(float(v))
                        for v in self.onsets + (self.end,))


DEFAULT_TIMELINE = Timeline()
