"""Every constant that shapes an age curve, with its provenance (`infantsim list PARADIGM`).

A paradigm declares its constants in `paradigms/<name>/constants.py`, read from the live
module objects (never a copied literal, so the table cannot drift from the code); its
settings come from its settings dict with their defaults. This module holds the
declaration type, the constants every paradigm shares (the experience schedule, the
Learner's pseudocounts, the infant's acuity) and the provenance of the shared settings,
in one place.

Provenance is one of:
* published: a value from the literature (the source cites it);
* ours: chosen by us before any result was seen (the source says why);
* calibrated: fitted or chosen on named data (the source names the data and the command);
* unknown: not stated where it lives, and the history does not show it predates results.

`changed_after_result` is True for a constant changed after a result was seen (the note
says what changed), False if it is unchanged since it was introduced (`git log -S`), and
None if it changed and the history does not say whether a result was seen first.
"""

from __future__ import annotations

import inspect
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from . import development, histogram, perception, stages
from .errors import InfantsimError
from .learner import Learner

PROVENANCES = ("published", "ours", "calibrated", "unknown")
COLUMNS = ("paradigm", "kind", "name", "value", "provenance", "source", "changed_after_result")
UNDECLARED = "not stated where it lives"


@dataclass(frozen=True)
class Constant:
    """One constant (or a setting's default) and where its value comes from."""

    name: str
    value: Any
    provenance: str
    source: str
    changed_after_result: bool | None = False
    note: str = ""
    kind: str = "constant"          # or "setting" (a --set key, at its default)

    def __post_init__(self):
        if self.provenance not in PROVENANCES:
            raise ValueError(f"{self.name}: provenance {self.provenance!r} is not one of "
                             f"{', '.join(PROVENANCES)}")
        if not self.source:
            raise ValueError(f"{self.name}: a provenance needs its source or reason")

    @property
    def mark(self) -> str:
        """'yes' (changed after a result), '' (unchanged since introduced) or '?' (changed;
        whether after a result is not recorded)."""
        return {True: "yes", False: "", None: "?"}[self.changed_after_result]


def show(value) -> str:
    """A value as `infantsim list` prints it."""
    if isinstance(value, Derived):
        return f"{show(value.value)} (derived)"
    if isinstance(value, Mapping):
        return ", ".join(f"{k} {show(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ",".join(f"({show(v)})" if isinstance(v, (list, tuple)) else show(v)
                        for v in value)
    if isinstance(value, bool) or value is None:
        return "(derived)" if value is None else str(value).lower()
    return f"{value:g}" if isinstance(value, float) else str(value)


# ---- the settings every paradigm shares (development.MODE_SETTINGS, SETTINGS) --------
# key -> (provenance, source, changed_after_result); experience.* covers every kind
SHARED_SETTINGS = {
    "development": ("ours", "the default account is the paper's thesis (Shon et al. 2007, "
                    "section 2.2): models grow with data; maturation is the paper's age "
                    "timeline", False),
    "usable_evidence": ("ours", "at least one effective observation per free parameter "
                        "(Learner docstring); under gate=evidence its step is the step of "
                        "every age curve (issue 26)", False),
    "gate": ("ours", "which rule weighs the terms of Eq. 5 and Eq. 8 (Learner docstring)", False),
    "prior_odds": ("ours", "equal prior odds, the conventional default for Bayesian model "
                   "comparison (Kass & Raftery 1995); set before any result", False),
    "experience.*": ("ours", "a factor on the schedule as declared (1: as declared; "
                     "infantsim/development.py)", False),
}


def shared_setting(key: str) -> tuple | None:
    if key in SHARED_SETTINGS:
        return SHARED_SETTINGS[key]
    head = key.partition(".")[0]
    return SHARED_SETTINGS.get(f"{head}.*") if "." in key else None


@dataclass(frozen=True)
class Derived:
    """A setting's default that the paradigm derives (from its layout, its account)."""

    value: Any


def settings_rows(settings: Mapping, own: Mapping,
                  resolved: Mapping | None = None) -> list[Constant]:
    """A row per setting at its default (a derived default as the paradigm resolves it):
    its provenance from the paradigm's own declarations (`own`), else the shared one, else
    unknown."""
    rows, resolved = [], resolved or {}
    for key, st in settings.items():
        decl = own.get(key) or shared_setting(key) or ("unknown", UNDECLARED, False)
        prov, source, changed = (tuple(decl) + (False,))[:3]
        value = st.default
        if value is None and resolved.get(key) is not None:
            value = Derived(resolved[key])
        rows.append(Constant(key, value, prov, source, changed, kind="setting"))
    return rows


# ---- shared constants ------------------------------------------------------------------
def _ramp(kind: str) -> tuple[float, float, float]:
    """(onset, age at full share, full share) of a linear ramp in `development.share`, read
    off the live function at two ages inside the ramp."""
    a, b = 6.0, 9.0
    sa, sb = development.share(kind, a), development.share(kind, b)
    slope = (sb - sa) / (b - a)
    top = development.share(kind, development.SCHEDULE_END)
    onset = a - sa / slope
    return onset, onset + top / slope, top


def schedule() -> list[Constant]:
    """The experience schedule every paradigm that lives it shares."""
    d, share = development, development.share
    op_on, op_full, op_top = _ramp("object_play")
    wa0, wa24 = share("watched_actions", 0.0), share("watched_actions", 24.0)
    rows = [
        Constant("development.PRENATAL_START", d.PRENATAL_START, "published",
                 "babbling onset: fetal movements are established by 14 weeks' gestation "
                 "(de Vries, Visser & Prechtl 1982)"),
        Constant("development.share(babbling)", {"before birth": share("babbling", -1.0),
                                                 "after": share("babbling", 1.0)}, "ours",
                 "after birth most waking time holds spontaneous movement"),
        Constant("development.share(watched_actions)", {"birth": wa0, "24 months": wa24},
                 "ours", "linear; hands acting come to dominate faces in head-camera views "
                 "(Fausey, Jayaraman & Smith 2016; the shares are ours)"),
        Constant("development.share(object_play)",
                 {"onset": op_on, "full at": op_full, "share": op_top}, "ours",
                 "onset: reaching begins at about 3-5 months (Thelen et al. 1993); the "
                 "share is ours (Karasik, Tamis-LeMonda & Adolph 2011)"),
        Constant("development.share(watched_goals)", "as watched_actions", "ours",
                 "a goal choice is seen at the end of a watched action"),
        Constant("development._SLEEP", d._SLEEP, "published",
                 "(age in months, mean hours of sleep) at the midpoints of the age bands of "
                 "Galland, Taylor, Elder & Herbison (2012, Sleep Med Rev 16:213)"),
        Constant("development.PRENATAL_ACTIVE_HOURS", d.PRENATAL_ACTIVE_HOURS, "ours",
                 "active hours a day before birth"),
        Constant("development.EXPERIENCE_CV", d.EXPERIENCE_CV, "ours",
                 "coefficient of variation of each infant's amount of a kind of experience"),
    ]
    for kind, rate in d.EPISODES_PER_HOUR.items():
        changed, note = False, ""
        if kind == "object_play":       # git log -S: 0.5 -> 0.05 in 1cb21b9, no reason given
            changed, note = None, ("0.5 until 1cb21b9 (failed intent from experience), "
                                   "which gives no reason")
        rows.append(Constant(f"development.EPISODES_PER_HOUR[{kind}]", rate, "ours",
                             "simulated episodes per hour, to make a lifetime tractable; the "
                             "report's sensitivity table halves and doubles it", changed, note))
    return rows


def learner() -> list[Constant]:
    """The Learner's own defaults (its docstring: ours; the paper does not state them)."""
    sig = inspect.signature(Learner.__init__).parameters
    why = {"alpha_prior": "pseudocount per action of P(a|s,g): a state seen once puts ~70% "
                          "on the demonstrated action (|A| = 5)",
           "alpha_state": "pseudocount per state of P(s|g); derived: 1/n_states, one "
                          "observation's worth over all states",
           "alpha_goal": "pseudocount per goal of P(g) (Laplace)"}
    rows = [Constant(f"Learner({k})", sig[k].default, "ours", v) for k, v in why.items()
            if k in sig]
    runs = getattr(histogram, "runs", None)
    if runs is not None:
        rows.append(Constant(
            "evidence unit", f"effective observations ({runs.__module__}.{runs.__name__})",
            "ours", "a frame that repeats the one before counts once, so the evidence does "
            "not depend on the frame rate", True,
            "adopted in d07f04b, the change that delivered failed intent's 12 < 18 months "
            "DI (issue 26)"))
    return rows


def acuity() -> list[Constant]:
    """The infant's visual acuity (infantsim/perception.py), the only function of age in
    the gaze paradigm's perception."""
    p = perception
    return [
        Constant("perception.NEWBORN_CPD", p.NEWBORN_CPD, "published",
                 "acuity cards at 39-40 weeks' gestation (Brown & Yamamoto 1986)"),
        Constant("perception.CPD_PER_MONTH", p.CPD_PER_MONTH, "published",
                 "Teller Acuity Card studies pooled, binocular (Gilmore et al. 2025)"),
        Constant("perception.ADULT_CPD", p.ADULT_CPD, "unknown",
                 f"{UNDECLARED}; 30 cycles/degree is 20/20 Snellen acuity (a 1-arcmin "
                 "detail), the cap of the linear growth"),
        Constant("perception.VIEWING_DISTANCE_CM", p.VIEWING_DISTANCE_CM, "ours",
                 "the adult sits across a table (Brooks & Meltzoff 2002)"),
        Constant("perception.FACE_RADIUS_CM", p.FACE_RADIUS_CM, "ours",
                 "an adult head's half-width"),
        Constant("acuity_sigma_px(face_radius_px)",
                 inspect.signature(p.acuity_sigma_px).parameters["face_radius_px"].default,
                 "unknown", f"{UNDECLARED}: the face radius in pixels that FACE_RADIUS_CM maps "
                 "to (the renderer draws 30-44 px)"),
    ]


def timeline() -> list[Constant]:
    """The maturation account's age timeline (infantsim/stages.py)."""
    return [Constant("stages.DEFAULT_TIMELINE", {"onsets": stages.DEFAULT_TIMELINE.onsets,
                                                "end": stages.DEFAULT_TIMELINE.end},
                     "published", "development=maturation only: approximate ages of the infant "
                     "studies (imitation at birth, deferred object imitation from 9-14 months, "
                     "re-enactment of intended acts at 18 months, Meltzoff 1995); stage 1 "
                     "before birth is ours")]


SHARED = {"schedule": schedule, "learner": learner, "acuity": acuity, "timeline": timeline}


def paradigm_rows(paradigm, declared=None) -> list[Constant]:
    """One paradigm's table: its settings at their defaults, its own constants, then the
    shared groups it names. `declared` is its `constants` module (None: none declared),
    with `SETTINGS` (key -> (provenance, source[, changed_after_result])), `SHARED` (the
    shared groups it uses) and `constants()` (its own rows, read from the live modules)."""
    try:
        resolved = paradigm.parameters({}, paradigm.default_conditions[0])
    except InfantsimError:
        resolved = {}
    rows = settings_rows(paradigm.settings, getattr(declared, "SETTINGS", {}), resolved)
    if declared is not None:
        rows += list(declared.constants())
        for group in getattr(declared, "SHARED", ()):
            rows += SHARED[group]()
    return rows


# ---- rendering -------------------------------------------------------------------------
def _source(c: Constant) -> str:
    return f"{c.source} ({c.note})" if c.note else c.source


def text(rows: Iterable[Constant]) -> list[str]:
    """The section of `infantsim list PARADIGM`."""
    out = ["  constants that shape its results (name = value; provenance; source or why; "
           "marked if changed after a result was seen):"]
    flag = {"yes": " [changed after a result]", "?": " [changed; after a result? not recorded]",
            "": ""}
    for c in rows:
        what = "setting " if c.kind == "setting" else ""
        out.append(f"    {what}{c.name} = {show(c.value)}; {c.provenance}; {_source(c)}"
                   f"{flag[c.mark]}")
    return out


def records(table: Iterable[tuple[str, Constant]]) -> list[dict]:
    """(paradigm, row) pairs as flat records, the CSV's rows."""
    return [{"paradigm": name, "kind": c.kind, "name": c.name, "value": show(c.value),
             "provenance": c.provenance, "source": _source(c),
             "changed_after_result": c.mark} for name, c in table]


def grouped(tables: Mapping[str, list[Constant]]) -> list[tuple[str, Constant]]:
    """One table over paradigms: a row that several paradigms share identically appears
    once, naming them ("all" for every one), shared rows first."""
    seen: dict[tuple, tuple[Constant, list[str]]] = {}
    for name, rows in tables.items():
        for c in rows:
            key = (c.kind, c.name, show(c.value), c.provenance, _source(c), c.mark)
            users = seen.setdefault(key, (c, []))[1]
            if name not in users:
                users.append(name)
    def label(users: list[str]) -> str:
        rest = [n for n in tables if n not in users]
        if len(users) > 1 and len(rest) < len(users):
            return "all" + (" but " + ", ".join(rest) if rest else "")
        return ", ".join(users)

    label = {k: label(u) for k, (c, u) in seen.items()}
    ordered = ([k for k, (c, u) in seen.items() if len(u) > 1]
               + [k for k, (c, u) in seen.items() if len(u) == 1])
    return [(label[k], seen[k][0]) for k in ordered]


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def markdown(table: Iterable[tuple[str, Constant]]) -> list[str]:
    """The table of docs/model.md."""
    out = ["| paradigm | name | value | provenance | source or why | changed after a result |",
           "| --- | --- | --- | --- | --- | --- |"]
    for r in records(table):
        name = f"`{r['name']}`" + (" (setting)" if r["kind"] == "setting" else "")
        out.append("| " + " | ".join(_cell(x) for x in (
            r["paradigm"], name, r["value"], r["provenance"], r["source"],
            r["changed_after_result"])) + " |")
    return out
