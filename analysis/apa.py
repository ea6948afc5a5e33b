"""APA 7 prose for a paradigm: the Method, and the Results: the key effects, the planned
comparisons (a sweep of a setting in one sentence) and the published patterns, every number
as the tables print it."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import pandas as pd

from .notation import apa, p_text, statistic_text, sym
from .stats import CORRECTION_NAMES, fmt_level


def design_name(subjects: pd.DataFrame, conds: str, ages: str, design) -> str:
    """'a 5 (condition) between-subjects design', '2 (condition) x 3 (age)', the factors
    with one level left out, and the within-subjects contrasts where the measures are."""
    k_c, k_a = subjects["condition"].nunique(), subjects["age_months"].nunique()
    parts = ([f"{k_c} (condition: {conds})"] if k_c > 1 else []) + \
        ([f"{k_a} (age: {ages} months)"] if k_a > 1 else [])
    between = (f"a {' x '.join(parts)} between-subjects design" if parts else
               f"a single group (condition {conds}, age {ages} months)")
    within = [x.name for x in design.measures if x.kind == "contrast" and x.name in subjects]
    if within:
        between += " with the stimuli within subjects (each one's contrasts: " + ", ".join(within) + ")"
    return between


def method_paragraph(t: dict, subjects: pd.DataFrame) -> str:
    """The Method: simulated participants by cell, ages, design, measures, the model and
    its settings, with the version and the seed."""
    m = t["manifest"]
    cells = subjects.groupby(["condition", "age_months"]).size()
    ns = sorted(set(cells.tolist()))
    per = f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}-{ns[-1]}"
    ages = ", ".join(fmt_level(a) for a in sorted(subjects["age_months"].unique()))
    conds = ", ".join(m.get("conditions") or sorted(subjects["condition"].unique()))
    first = next(iter((m.get("params") or {}).values()), {})
    defaults = m.get("defaults") or {}
    changed = [f"{k} = {v}" for k, v in first.items() if k in defaults and defaults[k] is not None
               and v != defaults[k]]
    measures = ", ".join(x.name for x in t["design"].measures if x.name in subjects
                         and subjects[x.name].notna().any())
    # the schedule's account only where the paradigm lives the schedule (not the robot's
    # demonstrations, not the arm's babbling)
    dev = first.get("development") if any(k.startswith("experience.") for k in first) else None
    who = t["design"].participant
    account = (f"each {who} lived its age of the experience schedule before the test "
               "(development from experience)" if dev == "experience" else
               f"the paper's age timeline set each {who}'s stage (maturation)" if dev else
               f"each {who} went through the paradigm's own protocol before the test")
    order = {"none": " The order of trials was the same for every infant.",
             "latin_square": " The order of trials was counterbalanced within each cell by a "
                             "cyclic Latin square over the infants.",
             "full": " The order of trials was counterbalanced within each cell over all "
                     "possible orders in turn."}.get(first.get("counterbalance"), "")
    return (f"Method. Participants were {len(subjects)} simulated {who}s ({per} per cell) in "
            f"{design_name(subjects, conds, ages, t['design'])} "
            f"({t['design'].study}).{order} {account[0].upper() + account[1:]}. Measures: {measures}. "
            f"The model is infantsim {m.get('infantsim', '?')} (Shon, Storz, Meltzoff & Rao "
            f"2007), with its default settings"
            + (f" except {'; '.join(changed)}" if changed else "")
            + f"; run seed {m.get('seed')}; the records are the same bytes for any number "
            "of workers.")


def key_measures(t: dict) -> list[str]:
    """The measures a published value, pattern or meta-analysis names (else the first)."""
    key = ({r["pattern"].measure for r in t["patterns"]} | {r["measure"] for r in t["published"]}
           | ({t["meta"]["meta"].measure} if t.get("meta") else set()))
    order = [m.name for m in t["design"].measures]
    return sorted(key, key=order.index) if key else order[:1]


def key_tests(t: dict, k: int = 3) -> list:
    """The key measures' tests, the largest effect first: smallest p, then largest size."""
    key = set(key_measures(t))
    tests = [x for x in t["tests"] if x.measure in key and x.test != "none"]
    return sorted(tests, key=lambda x: (x.p if math.isfinite(x.p) else 1.0,
                                        -abs(x.effect) if math.isfinite(x.effect) else 0.0))[:k]


def _significant(x) -> bool:
    """Significant at .05, by the corrected p where the family was corrected."""
    p = x.p_adj if math.isfinite(x.p_adj) else x.p
    return p < 0.05


def _block(subjects: pd.DataFrame, within: str) -> pd.DataFrame:
    for part in within.split(", "):
        if " = " not in part:
            continue                 # a note, as a factorial's "type III, sum contrasts"
        k, v = part.split(" = ", 1)
        subjects = subjects[subjects[k].map(fmt_level) == v]
    return subjects


def _where(within: str) -> str:
    """' (age_months = 18)': the groups a test is within (a note such as 'type III' left out)."""
    parts = [x for x in within.split(", ") if " = " in x]
    return f" ({', '.join(parts)})" if parts else ""


def _stats(g) -> str:
    return f"{sym('M')} = {g.mean():.2f}, {sym('SD')} = {g.std(ddof=1):.2f}, {sym('n')} = {len(g)}"


def group_text(level: str, g) -> str:
    return f"{level} ({_stats(g)})"


def _factor(t: dict, x) -> str:
    return next((f for f in t["factors"] if f not in x.within), t["factors"][0])


def _two_levels(t: dict, subjects: pd.DataFrame, x, label: str = "", factor: str | None = None) -> str:
    """'{measure} was higher for A (M, SD, n) than for B, t(...)' or, not significant,
    'did not differ significantly between A and B' (never a direction)."""
    a, b = x.factor.split(" - ", 1)
    block, factor = _block(subjects, x.within), factor or _factor(t, x)
    groups = [block.loc[block[factor].map(fmt_level) == lev, x.measure].dropna() for lev in (a, b)]
    desc = [group_text(lev, g) for lev, g in zip((a, b), groups)]
    where = _where(x.within)
    if _significant(x):
        # the direction from the means (a chi-square's statistic has no sign)
        said = (f"was {'higher' if groups[0].mean() > groups[1].mean() else 'lower'} for {desc[0]} "
                f"than for {desc[1]}")
    else:
        said = f"did not differ significantly between {desc[0]} and {desc[1]}"
    return f"{label + '. ' if label else ''}{x.measure}{where} {said}, {apa(replace(x, note=''))}."


def _omnibus(t: dict, subjects: pd.DataFrame, x) -> str:
    """An omnibus effect or an interaction, significant or not, with the lowest and the
    highest group where each group is one cell of the descriptives."""
    what = f"the {x.factor} interaction" if " x " in x.factor else f"the effect of {x.factor}"
    where = _where(x.within)
    said = "was significant" if _significant(x) else "was not significant"
    text = f"For {x.measure}{where}, {what} {said}, {apa(replace(x, note=''))}"
    block, factor = _block(subjects, x.within), x.factor
    cells = " x " not in factor and all(
        block[f].nunique() == 1 for f in t["factors"] if f != factor)
    if cells and factor in block:
        means = block.groupby(factor)[x.measure].mean().dropna()
        if len(means) > 1:
            lo, hi = means.idxmin(), means.idxmax()
            g = {v: block.loc[block[factor] == v, x.measure].dropna() for v in (lo, hi)}
            text += (f"; the lowest mean at {factor} = {fmt_level(lo)} ({_stats(g[lo])}), the "
                     f"highest at {factor} = {fmt_level(hi)} ({_stats(g[hi])})")
    return text + "."


def _contrast(t: dict, subjects: pd.DataFrame, x) -> str:
    """A within-subject contrast against 0 in one group."""
    g = _block(subjects, x.within)[x.measure].dropna()
    where = _where(x.within)
    said = (f"was {'above' if x.statistic > 0 else 'below'} 0" if _significant(x)
            else "did not differ significantly from 0")
    return f"{x.measure}{where} ({_stats(g)}) {said}, {apa(replace(x, note=''))}."


def effect_sentence(t: dict, subjects: pd.DataFrame, x, label: str = "") -> str:
    if x.factor == "contrast vs 0":
        return _contrast(t, subjects, x)
    return (_two_levels(t, subjects, x, label) if " - " in x.factor and " x " not in x.factor
            else _omnibus(t, subjects, x))


_SWEEP = re.compile(r"^(?P<base>.+), (?P<name>[a-z][a-z _]*) (?P<value>-?\d+(?:\.\d+)?)$")


def sweeps(tests) -> list:
    """Planned comparisons with a setting swept ('Exp. 2, threshold 0.3', '..., threshold
    0.4'): the points of one sweep within one group as (base label, setting, [(value,
    test)]), at the place of its first point; any other comparison as it is."""
    out, runs = [], {}
    for x in tests:
        m = _SWEEP.match((x.note or "").split("; ")[0])
        if not m:
            out.append(x)
            continue
        key = (m["base"], m["name"], x.factor, x.within)
        if key not in runs:
            runs[key] = (m["base"], m["name"], [])
            out.append(runs[key])
        runs[key][2].append((m["value"], x))
    return [o if not isinstance(o, tuple) or len(o[2]) > 1 else o[2][0][1] for o in out]


def _adjusted(x) -> str:
    return ("" if x.correction in ("", "none") else
            f" ({CORRECTION_NAMES.get(x.correction, x.correction)}-adjusted)")


def sweep_sentence(base: str, name: str, points: list) -> str:
    """A threshold sweep in one sentence: the range of the statistic and of the p values."""
    tested = [x for _, x in points if x.test != "none"]
    head = f"{base}, {name} {points[0][0]} to {points[-1][0]} ({len(points)} values)"
    if not tested:
        return f"{head}: not tested."
    x = tested[0]
    stats = sorted(x.statistic for x in tested)
    ps = sorted((x.p_adj if math.isfinite(x.p_adj) else x.p) for x in tested)
    sig = sum(_significant(x) for x in tested)
    letter = statistic_text(x).split("(")[0]
    return (f"{head}: {x.factor}{_where(x.within)}, "
            f"{letter} from {stats[0]:.2f} to {stats[-1]:.2f}, {sym('p')} from "
            f"{p_text(ps[0]).removeprefix('= ')} to {p_text(ps[-1]).removeprefix('= ')}{_adjusted(x)}; "
            f"significant at {sig} of {len(tested)}.")


def results_paragraphs(t: dict, subjects: pd.DataFrame) -> list[str]:
    """The Results: the key effects (largest first), each planned comparison (a sweep in one
    sentence), each published pattern with its verdict."""
    key = [effect_sentence(t, subjects, x) for x in key_tests(t)]
    out = ["Results. " + " ".join(key)] if key else []
    for item in sweeps(t["contrasts"]):
        if isinstance(item, tuple):
            out.append(sweep_sentence(*item))
        elif item.test != "none":
            out.append(_two_levels(t, subjects, item, item.note or ""))
    for r in t["patterns"]:
        x = r["test"]          # with the p adjusted over the patterns, as the verdict uses it
        if x is not None and x.test != "none":
            x = replace(x, p_adj=r["p_adj"], correction=t["correction"])
            out.append(_two_levels(t, subjects, x, f"{r['pattern'].source}: {r['verdict']}",
                                   r["pattern"].factor))
    return out

