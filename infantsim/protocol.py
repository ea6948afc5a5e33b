"""The one protocol shape every paradigm fills in, and the settings (`--set`) it accepts.

A paradigm declares its conditions (each a set of parameter overrides, never code),
default ages and group size, its settings, its design (measures, factors, the study it
replicates and that study's published values) and `run_subject`, which runs one
simulated subject from a seed and returns its records. The batch runner, the tables and
the CLI work for every paradigm through this shape alone.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InfantsimError


# ---- setting parsers: text -> value, raising InfantsimError that names the key ------
def _described(parse, text: str):
    """Attach what a parser accepts, for `infantsim list PARADIGM`."""
    parse.accepts = text
    return parse


def accepts(parse) -> str:
    """What a setting's parser accepts, in words."""
    return getattr(parse, "accepts", "text")


def _range(lo, hi, fmt=str) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" >= {fmt(lo)}"
    if lo is None:
        return f" <= {fmt(hi)}"
    return f" {fmt(lo)} to {fmt(hi)}"


def parse_int(lo: int | None = None, hi: int | None = None):
    def parse(key: str, text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise InfantsimError(f"--set {key}: expected a whole number, got {text!r}") from None
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f">= {lo}" if hi is None else f"between {lo} and {hi}"
            raise InfantsimError(f"--set {key}: must be {rng}, got {v}")
        return v
    return _described(parse, "whole number" + _range(lo, hi))


def parse_float(lo: float | None = None, hi: float | None = None):
    def parse(key: str, text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise InfantsimError(f"--set {key}: expected a number, got {text!r}") from None
        if not math.isfinite(v):
            raise InfantsimError(f"--set {key}: expected a finite number, got {text!r}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            rng = f">= {lo:g}" if hi is None else (f"<= {hi:g}" if lo is None else
                                                   f"between {lo:g} and {hi:g}")
            raise InfantsimError(f"--set {key}: must be {rng}, got {v:g}")
        return v
    return _described(parse, "number" + _range(lo, hi, lambda x: f"{x:g}"))


def parse_bool(key: str, text: str) -> bool:
    t = str(text).strip().lower()
    if t in ("true", "1", "yes", "on"):
        return True
    if t in ("false", "0", "no", "off"):
        return False
    raise InfantsimError(f"--set {key}: expected true or false, got {text!r}")


parse_bool.accepts = "true | false"


def parse_choice(*choices: str):
    def parse(key: str, text: str) -> str:
        if text not in choices:
            raise InfantsimError(f"--set {key}: choose one of {', '.join(choices)}; got {text!r}")
        return text
    return _described(parse, "one of " + " | ".join(choices))


def parse_list(item, length: int | None = None):
    """A comma list parsed item by item with another parser."""
    def parse(key: str, text: str) -> list:
        parts = [p.strip() for p in str(text).split(",")]
        if parts == [""] or any(p == "" for p in parts):
            raise InfantsimError(f"--set {key}: expected a comma list, got {text!r}")
        if length is not None and len(parts) != length:
            raise InfantsimError(f"--set {key}: expected {length} comma-separated values, "
                                 f"got {len(parts)}")
        return [item(key, p) for p in parts]
    return _described(parse, (f"{length} " if length else "") + "comma-separated: " + accepts(item))


def parse_text(key: str, text: str) -> str:
    if not text:
        raise InfantsimError(f"--set {key}: expected a value")
    return text


parse_text.accepts = "text"


def takes_file(parse, files: Callable[[str], list]):
    """Declare that a setting's values may name input files, whatever their names:
    `files(value)` lists the files a value reads (none for a built-in name). A run keeps
    each one's SHA-256, so that a resume refuses a file edited in between."""
    parse.takes_file = True
    parse.files = files
    return parse


def input_files(parse, value) -> list[Path]:
    """The input files a setting's value reads ([] if its parser takes no file)."""
    if not getattr(parse, "takes_file", False) or not isinstance(value, str):
        return []
    return [Path(f) for f in parse.files(value)]


@dataclass(frozen=True)
class Setting:
    """One `--set` key: its default (None = derived by the paradigm), parser and help."""

    default: Any
    parse: Callable[[str, str], Any]
    help: str


# ---- the design a paradigm declares --------------------------------------------------
MEASURE_KINDS = ("continuous", "binary", "proportion", "count", "score", "latency", "contrast")
_KIND_BOUNDS = {"binary": (0, 1), "proportion": (0, 1), "latency": (0, None)}


@dataclass(frozen=True)
class Measure:
    """A measure and what it can take. kind: "binary" (0/1 per subject; chi-square and a
    Wilson interval), "proportion" (0-1 per subject), "count" (whole numbers, `low` to
    `high`), "score" (a bounded score), "latency" (>= 0), "continuous" (unbounded) or
    "contrast" (a within-subject difference: one-sample t and d_z per group). `low` and
    `high` are numbers, or the name of a setting ("trials", "-trials"); binary and
    proportion measures are 0-1 and latencies >= 0 without saying so."""

    name: str
    description: str
    kind: str = "continuous"
    low: float | str | None = None
    high: float | str | None = None
    unit: str = ""
    # a measure that can take the same values as another (a sweep's point at the default
    # setting): where it does in a run, it is described but left out of the test families
    alias_of: str | None = None
    # the level a random responder reaches (a number, or "1/SETTING"): drawn on its figures
    chance: float | str | None = None

    def __post_init__(self):
        if self.kind not in MEASURE_KINDS:
            raise InfantsimError(f"measure {self.name}: kind {self.kind!r} is not one of "
                                 f"{', '.join(MEASURE_KINDS)}")

    def bounds(self, params: Mapping | None = None) -> tuple[float | None, float | None]:
        """The range the measure can take, with setting names resolved from `params`."""
        lo, hi = _KIND_BOUNDS.get(self.kind, (None, None))
        def value(v, default):
            if v is None:
                return default
            if isinstance(v, str):
                sign, key = (-1.0, v[1:]) if v.startswith("-") else (1.0, v)
                if params is None or key not in params:
                    return None
                return sign * float(params[key])
            return float(v)
        return value(self.low, lo), value(self.high, hi)

    @property
    def bounded(self) -> bool:
        """Whether its interval must respect a bound (every kind but continuous and an
        unbounded contrast)."""
        return (self.kind in ("proportion", "count", "score", "latency")
                or self.low is not None or self.high is not None)


@dataclass(frozen=True)
class Published:
    """A published value to set beside a simulated group. status: E, S or A (see
    ../shared/reference/infant-studies.md); A values are shown as approximate."""

    measure: str
    value: float | str
    status: str
    condition: str | None = None
    age_months: float | None = None
    source: str = ""
    age_range: tuple[float, float] | None = None    # pooled ages, e.g. (12, 18)
    # the scale of `value`: "M" (the group mean of the measure) or "d" (a standardised
    # effect, set beside the simulated d_z); text values are shown, never compared
    scale: str = "M"
    # settings the published number assumes, e.g. {"layout": "paper"}: the row appears
    # only for runs with those values
    requires: Mapping[str, Any] = field(default_factory=dict)
    # the published group's infants and SD, where the source gives them: with N, the
    # accounts table has a likelihood of the mean (infantsim.analysis.accounts)
    n: int | None = None
    sd: float | None = None
    # the source's 95% CI of `value`, where it gives one (an effect size's: the bench's
    # agreement score reads its sampling error from it)
    ci: tuple[float, float] | None = None

    def applies(self, condition: str, age: float, params: Mapping) -> bool:
        """Whether this value describes a simulated group of that condition, age and
        parameters (the report's comparison and the accounts table share it)."""
        if self.condition is not None and condition != self.condition:
            return False
        if self.age_months is not None and age != self.age_months:
            return False
        if self.age_range is not None and not self.age_range[0] <= age <= self.age_range[1]:
            return False
        return all(params.get(k) == v for k, v in self.requires.items())


@dataclass(frozen=True)
class Curve:
    """A learning curve in trials.csv: mean `y` against `x` over rows of `phase`, which the
    report sets side by side for every condition x age."""

    phase: str
    x: str
    y: str
    chance: float | str | None = None     # as Measure.chance


def chance_level(chance, params: Mapping | None) -> float | None:
    """A declared chance level: a number, or "1/SETTING" with the setting's value."""
    if chance is None or isinstance(chance, (int, float)):
        return chance
    name = str(chance).removeprefix("1/")
    try:
        return 1.0 / float((params or {})[name])
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return None


@dataclass(frozen=True)
class Pattern:
    """A published qualitative result to check: `measure` compared between two `levels`
    of `factor` within the groups given by `at`; `expect` is "greater" (first level
    higher), "less", or "none" (a published null, checked by equivalence: |d| < `sesoi`).
    See `infantsim.analysis.stats.pattern_check` for the verdicts."""

    measure: str
    factor: str
    levels: tuple[str, str]
    expect: str
    at: Mapping[str, Any]
    source: str
    status: str = "E"
    sesoi: float = 0.5      # smallest effect size of interest (Cohen's d) for equivalence
    alpha: float = 0.05


@dataclass(frozen=True)
class Contrast:
    """A planned comparison of two levels of a factor (Welch's t and d), within each
    level of the other factors."""

    measure: str
    factor: str
    levels: tuple[str, str]
    label: str = ""


@dataclass(frozen=True)
class MetaAnalysis:
    """A published meta-analytic dataset (analysis/data/<dataset>.csv, columns d, d_var)
    among which the simulated groups' `measure` effect sizes are placed (forest plot)."""

    dataset: str
    measure: str
    description: str = ""
    cluster: str | None = None     # pool within this column first (dependent effect sizes)


@dataclass(frozen=True)
class Design:
    measures: tuple[Measure, ...]
    between: tuple[str, ...] = ("condition", "age_months")
    study: str = ""
    published: tuple[Published, ...] = ()
    curves: tuple[Curve, ...] = ()
    patterns: tuple[Pattern, ...] = ()
    meta: MetaAnalysis | None = None
    contrasts: tuple[Contrast, ...] = ()
    plot_by_age: tuple[str, ...] = ()     # measures drawn against age, per condition
    # who the simulated participants are, for the Method: an infant, a robot, an arm
    participant: str = "infant"

    def check_measures(self, paradigm: str, measures: Mapping[str, Any], also=()) -> None:
        """A subject's measures are the design's (NaN where one does not apply), plus any
        of `also`: a missing or unknown measure is an error that names it."""
        declared = {m.name for m in self.measures}
        unknown = sorted(set(measures) - declared - set(also))
        missing = sorted(declared - set(measures))
        if unknown or missing:
            what = "; ".join(x for x in (f"unknown measure {', '.join(unknown)}" if unknown else "",
                                         f"missing measure {', '.join(missing)}" if missing else "") if x)
            raise InfantsimError(f"{paradigm}'s run_subject returned {what}; measures are "
                                 "declared in its Design (Measure(name, ...))")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping) -> Design:
        def published(p):
            p = dict(p)
            for k in ("age_range", "ci"):
                if p.get(k) is not None:
                    p[k] = tuple(p[k])
            return Published(**p)
        return cls(tuple(Measure(**m) for m in d["measures"]), tuple(d["between"]),
                   d.get("study", ""), tuple(published(p) for p in d.get("published", ())),
                   tuple(Curve(**c) for c in d.get("curves", ())),
                   tuple(Pattern(**{**x, "levels": tuple(x["levels"])}) for x in d.get("patterns", ())),
                   MetaAnalysis(**d["meta"]) if d.get("meta") else None,
                   tuple(Contrast(**{**c, "levels": tuple(c["levels"])}) for c in d.get("contrasts", ())),
                   tuple(d.get("plot_by_age", ())), str(d.get("participant", "infant")))


@dataclass(frozen=True)
class Subject:
    """Everything needed to run one simulated subject, reproducibly."""

    subject: int
    paradigm: str
    condition: str
    age_months: float
    stage: int | None         # the maturation account's stage; None: measured from experience
    seed: int
    params: Mapping[str, Any]
    position: int = 0         # its place in its cell (0, 1, ...), for counterbalancing


# the largest seed: numpy takes any whole number >= 0, but a seed must also survive the
# manifest, CSV readers and other tools as a 64-bit integer
MAX_SEED = 2**63 - 1


def check_seed(seed, what: str = "--seed") -> int:
    """A run, demo, replication or stimulus seed: a whole number 0 to MAX_SEED."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= MAX_SEED:
        raise InfantsimError(f"{what} must be a whole number between 0 and {MAX_SEED} (2**63 - 1), "
                             f"got {seed!r}")
    return int(seed)


def subject_seed(seed: int, paradigm: str, subject: int) -> int:
    """A 63-bit seed for one subject, derived from (seed, paradigm, subject)."""
    ss = np.random.SeedSequence(seed, spawn_key=(zlib.crc32(paradigm.encode()), subject))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


COUNTERBALANCING = ("none", "latin_square", "full")


def counterbalanced(items, scheme: str, position: int) -> list:
    """The order of a subject's trials or objects: as declared (none), the cyclic Latin
    square's row `position mod k`, or (full) the `position mod k!`-th of all k! orders in
    lexicographic order. Successive infants of a cell take successive rows, so every
    complete block of a cell is balanced."""
    import itertools
    items = list(items)
    if scheme == "none":
        return items
    if scheme == "latin_square":
        r = position % len(items)
        return items[r:] + items[:r]
    if scheme == "full":
        k = position % math.factorial(len(items))
        return list(next(itertools.islice(itertools.permutations(items), k, None)))
    raise InfantsimError(f"counterbalancing {scheme!r}: choose one of {', '.join(COUNTERBALANCING)}")


def counterbalance_setting(what: str, default: str = "none") -> "Setting":
    """The `counterbalance` key of a paradigm whose trials or objects have an order."""
    return Setting(default, parse_choice(*COUNTERBALANCING),
                   f"the order of {what} across the infants of a cell: none (as listed), "
                   "latin_square (cyclic rows) or full (every order in turn)")


@dataclass(frozen=True)
class SubjectResult:
    measures: dict[str, float]
    trials: list[dict] = field(default_factory=list)


@dataclass(frozen=True)
class Paradigm:
    name: str
    title: str
    reference: str
    conditions: Mapping[str, Mapping[str, Any]]   # condition -> parameter overrides
    default_conditions: tuple[str, ...]
    default_ages: tuple[float, ...]
    default_n: int                                # per cell; the published study's, if any
    settings: Mapping[str, Setting]
    design: Design
    run_subject: Callable[[Subject], SubjectResult]
    resolve: Callable[[dict], dict] = lambda p: p   # check and complete parameters
    age_range: tuple[float, float] | None = None     # ages the paradigm accepts
    replicate: Callable[..., Any] | str | None = None   # a callable or "module:attr",
    demo: Callable[..., Any] | str | None = None        # loaded only when used
    # measures not of what the infant did: read from the toolkit's own Learner (empty for
    # any other learner), a peer observer, or the paradigm's own perception (`infantsim
    # bench` leaves them out)
    internal_measures: tuple[str, ...] = ()
    # trials.csv's columns: name -> (type, unit, meaning), for the codebook
    # (`infantsim.codebook`)
    trial_columns: Mapping[str, tuple[str, str, str]] = field(default_factory=dict)

    def hook(self, name: str) -> Callable[..., Any] | None:
        """The `replicate` or `demo` function, importing it if given as "module:attr"."""
        h = getattr(self, name)
        if isinstance(h, str):
            import importlib
            module, attr = h.split(":")
            h = getattr(importlib.import_module(module), attr)
        return h

    @property
    def env_id(self) -> str:
        return f"infantsim/{self.name}-v0"

    @property
    def measures(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.design.measures)

    def record(self) -> dict:
        """What a run's manifest keeps of its paradigm, so that the analysis reads a
        results folder without the lab: the design, the settings' defaults, the ages."""
        return {"design": self.design.to_dict(),
                "defaults": {k: s.default for k, s in self.settings.items()},
                "age_range": list(self.age_range) if self.age_range else None}

    def parameters(self, overrides: Mapping[str, str], condition: str) -> dict:
        """Defaults, then `--set` text overrides, then the condition's own values."""
        if condition not in self.conditions:
            raise InfantsimError(f"unknown condition {condition!r} for {self.name}; "
                                 f"choose from {', '.join(self.conditions)}")
        params = {k: s.default for k, s in self.settings.items()}
        for key, text in overrides.items():
            if key not in self.settings:
                raise InfantsimError(f"unknown --set key {key!r} for {self.name}; "
                                     f"known keys: {', '.join(self.settings)}")
            if key in self.conditions[condition]:
                raise InfantsimError(f"--set {key} conflicts with condition {condition!r}, "
                                     f"which sets {key} itself; drop one of them")
            params[key] = self.settings[key].parse(key, text)
        params.update(self.conditions[condition])
        return self.resolve(params)
