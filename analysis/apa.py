"""APA 7 prose for a paradigm: the Method, the hypotheses of the study file, and Results
paragraphs for the planned comparisons and published patterns, numbers from the tables."""

from __future__ import annotations

import io
import math
import warnings
from dataclasses import replace
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError

from .notation import apa, p_text
from .patterns import tost
from .stats import compare, fmt_level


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


def _manifest_hypotheses(text, t: dict, subjects: pd.DataFrame) -> list[dict]:
    """The [[hypothesis]] tables of the study file a run came from (its manifest's copy,
    checked when the run was made; checked again here, as a manifest may be edited)."""
    import tomllib

    from infantsim.records import check_nesting
    what = f"{t['manifest'].get('paradigm')}'s manifest.json (its study)"
    try:
        check_nesting(str(text), what, toml=True)
        hyps = tomllib.loads(str(text)).get("hypothesis", [])
    except (tomllib.TOMLDecodeError, RecursionError):
        raise InfantsimError(f"{what} is not valid TOML; rerun `infantsim run`") from None
    ok = isinstance(hyps, list) and all(
        isinstance(h, dict) and h.get("measure") in subjects.columns
        and h.get("factor") in ("condition", "age_months") and h.get("direction") in
        ("greater", "less", "none") and isinstance(h.get("levels"), list)
        and len(h["levels"]) == 2 and isinstance(h.get("at") or {}, dict)
        and all(k in ("condition", "age_months") for k in (h.get("at") or {}))
        and all(isinstance(v, (str, int, float)) and not isinstance(v, bool)
                for v in [*h["levels"], *(h.get("at") or {}).values()])
        for h in hyps)
    if not ok:
        raise InfantsimError(f"{what} has a malformed [[hypothesis]]; rerun `infantsim run`")
    return hyps


def hypothesis_paragraphs(t: dict, subjects: pd.DataFrame, power_dir: Path | None = None) -> list[str]:
    """A Results paragraph per hypothesis of the study file the run came from, and the
    power statement when a power run exists."""
    text = t["manifest"].get("study")
    if not text:
        return []
    hyps = _manifest_hypotheses(text, t, subjects)
    out = []
    powers = None if power_dir is None else read_power_summary(Path(power_dir))
    for h in hyps:
        block = subjects
        for k, v in (h.get("at") or {}).items():
            block = block[block[k] == v]
        col = block[h["factor"]]
        a, b = (block.loc[(col == float(lev)) if h["factor"] == "age_months" else (col == lev),
                          h["measure"]].dropna().to_numpy(dtype=float) for lev in h["levels"])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)      # a group without variance
            x = compare(h["measure"], "continuous", h["factor"], "", [str(v) for v in h["levels"]],
                        [a, b])
        name = h.get("name", "hypothesis")
        if x.test == "none":
            out.append(f"{name}: not tested ({x.note}).")
            continue
        alpha = float(h.get("alpha", 0.05))
        if h["direction"] == "none":
            p_eq = tost(a, b, float(h.get("sesoi", 0.5)))
            held = "supported" if p_eq < alpha else "not supported"
            res = f"{apa(x)}; equivalence test against |d| < {h.get('sesoi', 0.5)}: {p_text(p_eq).replace('= ', 'p = ').replace('< ', 'p < ')}"
        else:
            right = x.statistic > 0 if h["direction"] == "greater" else x.statistic < 0
            held = "supported" if right and x.p < alpha else "not supported"
            res = apa(x)
        line = (f"{name} ({held}). {h['measure']} for {h['levels'][0]} (M = {a.mean():.2f}, "
                f"SD = {a.std(ddof=1):.2f}, n = {len(a)}) against {h['levels'][1]} (M = "
                f"{b.mean():.2f}, SD = {b.std(ddof=1):.2f}, n = {len(b)}): {res}.")
        if powers is not None:
            row = powers[(powers.hypothesis == name)]
            if len(row):
                r = row.iloc[0]
                line += (f" By simulation ({r['method']}), 80% power needs "
                         f"{r['N for 80%']} infants per cell, 90% {r['N for 90%']}, 95% "
                         f"{r['N for 95%']}.")
        out.append(line)
    return out


POWER_COLUMNS = ("hypothesis", "method", "N for 80%", "N for 90%", "N for 95%")


def read_power_summary(folder: Path) -> pd.DataFrame:
    """`power_summary.csv` of a power run's folder (`infantsim power --out DIR`), checked."""
    from infantsim.records import read_input
    path = folder / "power_summary.csv"
    if not (path.exists() or path.is_symlink()):
        raise InfantsimError(f"no power results in {folder}: expected {path}; run `infantsim "
                             f"power STUDY.toml --out {folder}` first")
    try:
        df = pd.read_csv(io.StringIO(read_input(path, "power summary")))
    except (ValueError, pd.errors.ParserError) as e:
        raise InfantsimError(f"{path} is not a readable CSV: {str(e).splitlines()[0]}") from None
    missing = [c for c in POWER_COLUMNS if c not in df.columns]
    if missing:
        raise InfantsimError(f"{path} lacks {', '.join(missing)}; rerun `infantsim power`")
    return df


def apa_paragraphs(t: dict, subjects: pd.DataFrame) -> list[str]:
    """One APA 7 paragraph per planned comparison (and published pattern), with the
    descriptives and the test the tables give."""
    out = []
    items = [(x, x.note or "") for x in t["contrasts"]] + [
        (r["test"], f"{r['pattern'].source}: {r['verdict']}") for r in t["patterns"] if r["test"] is not None]
    for x, label in items:
        if x.test == "none" or " - " not in x.factor:
            continue
        a, b = x.factor.split(" - ", 1)
        desc = []
        factor = next((f for f in t["factors"] if f not in x.within), t["factors"][0])
        block = subjects
        for part in filter(None, x.within.split(", ")):
            k, v = part.split(" = ")
            block = block[block[k].map(fmt_level) == v]
        for lev in (a, b):
            g = block.loc[block[factor].map(fmt_level) == lev, x.measure].dropna()
            desc.append(f"{lev} (M = {g.mean():.2f}, SD = {g.std(ddof=1):.2f}, n = {len(g)})")
        where = f" ({x.within})" if x.within else ""
        # a direction only for a difference that is significant (corrected where it is)
        p = x.p_adj if math.isfinite(x.p_adj) else x.p
        if p < 0.05:
            said = (f"was {'higher' if x.statistic > 0 else 'lower'} for {desc[0]} than for "
                    f"{desc[1]}")
        else:
            said = f"did not differ significantly between {desc[0]} and {desc[1]}"
        out.append(f"{label + '. ' if label else ''}{x.measure}{where} {said}, "
                   f"{apa(replace(x, note=''))}.")
    return out
