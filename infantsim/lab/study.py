"""Study files: a design declared in TOML, run with `infantsim run study.toml`.

`infantsim init study.toml --paradigm NAME` writes a commented template with every field
and its default; `infantsim init study.toml --from results/NAME` turns a run's manifest
back into the study file that repeats it. A study file runs through exactly the code path
of the equivalent command line (`to_argv`), so the records are the same bytes.

    [study]      paradigm, seed, out, workers
    [design]     conditions, ages_months or ages_days, n_per_cell, caps (per age)
    [settings]   KEY = VALUE, as --set KEY=VALUE
    [[hypothesis]]  name, measure, factor, levels, at, direction, alpha, sesoi

A malformed file gets one line naming the field, its line and what is expected.
"""

from __future__ import annotations

import math
import re
import shlex
import tomllib
from pathlib import Path

from ..development import DAYS_PER_MONTH
from ..errors import InfantsimError
from ..records import check_nesting, read_input
from ..protocol import accepts

SECTIONS = ("study", "design", "settings", "hypothesis")
STUDY_KEYS = {"paradigm": str, "seed": int, "out": str, "workers": int}
DESIGN_KEYS = {"conditions": list, "ages_months": list, "ages_days": list, "n_per_cell": int,
               "caps": dict, "sample": str}
HYPOTHESIS_KEYS = {"name": str, "measure": str, "factor": str, "levels": list, "at": dict,
                   "direction": str, "alpha": float, "sesoi": float}
DIRECTIONS = ("greater", "less", "none")
MAX_AGES = 64                   # ages of one study ([design] ages_months or ages_days)
FACTORS = ("condition", "age_months")     # what a hypothesis may compare


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def template(paradigm, seed: int = 0, out: str = "results", conditions=None, ages=None,
             n: int | None = None, settings: dict | None = None, hypotheses=()) -> str:
    """A study file for `paradigm`: every field, commented, with its default; the values
    given are set."""
    settings = settings or {}
    conds = list(conditions or paradigm.default_conditions)
    ages = list(ages or paradigm.default_ages)
    lines = [f"# infantsim study file: {paradigm.title}",
             f"# {paradigm.reference}",
             "# Run it with `infantsim run THIS_FILE`. Every field is shown with its default.",
             "", "[study]", f"paradigm = {_toml(paradigm.name)}",
             f"seed = {seed}                  # every random number derives from it",
             f"out = {_toml(out)}         # results folder",
             "# workers = 2               # processes (default: all cores); the bytes do not change",
             "", "[design]",
             f"# conditions: any of {', '.join(paradigm.conditions)}",
             f"conditions = {_toml(conds)}",
             "# ages in months (or ages_days = [...] for neonates)"
             + (f"; accepted {paradigm.age_range[0]:g} to {paradigm.age_range[1]:g}"
                if paradigm.age_range else ""),
             f"ages_months = {_toml([float(a) for a in ages])}",
             f"n_per_cell = {n or paradigm.default_n}              # simulated infants per condition x age",
             '# caps = { "9.0" = 12 }     # at most N per cell at an age (the first N of the plan)',
             "", "[settings]",
             "# any setting, as --set KEY=VALUE; uncomment to change it (`infantsim list "
             f"{paradigm.name}` explains each)"]
    for k, st in paradigm.settings.items():
        note = f"  # {accepts(st.parse)}: {st.help}"
        if k in settings:
            lines.append(f'{_key(k)} = {_toml(settings[k])}{note}')
        elif st.default is None:
            lines.append(f"# {_key(k)} = (derived by the paradigm){note}")
        else:
            lines.append(f"# {_key(k)} = {_toml(st.default)}{note}")
    lines += ["", "# Hypotheses (for `infantsim power`): one [[hypothesis]] table each.",
              "# direction: greater (the first level higher), less, or none (an equivalence",
              "# test, TOST, against the smallest effect size of interest, sesoi, in d)."]
    hyps = list(hypotheses) or [None]
    for h in hyps:
        example = h or {"name": "first against second condition", "measure": paradigm.measures[0],
                        "factor": "condition", "levels": conds[:2] if len(conds) > 1 else conds * 2,
                        "at": {"age_months": float(ages[0])}, "direction": "greater",
                        "alpha": 0.05, "sesoi": 0.5}
        prefix = "" if h else "# "
        lines.append(f"{prefix}[[hypothesis]]")
        for key in HYPOTHESIS_KEYS:
            v = example[key]
            text = ("{ " + ", ".join(f"{a} = {_toml(b)}" for a, b in v.items()) + " }"
                    if isinstance(v, dict) else _toml(v))
            lines.append(f"{prefix}{key} = {text}")
    return "\n".join(lines) + "\n"


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml(k)


def _line(text: str, section: str, key: str | None) -> int:
    """The line of `key` in `[section]` (or of the section), for messages; 0 if not found."""
    current = None
    for i, line in enumerate(text.splitlines(), 1):
        s = line.split("#", 1)[0].strip()
        m = re.fullmatch(r"\[\[?\s*([A-Za-z_]+)\s*\]?\]", s)
        if m:
            current = m.group(1)
            if key is None and current == section:
                return i
            continue
        if current == section and key is not None and re.match(
                rf'^\s*(?:{re.escape(key)}|"{re.escape(key)}")\s*=', line):
            return i
    return 0


def load(path: Path) -> dict:
    """Read and check a study file; InfantsimError (one line) when it is malformed."""
    path = Path(path)
    return parse(read_input(path, "study file"), path)


def parse(text: str, path) -> dict:
    """A study file's text, checked as `load` checks it; `path` names it in messages."""
    check_nesting(text, f"study file {path}", toml=True)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InfantsimError(f"{path}: not valid TOML: {e}") from None
    except RecursionError:                    # a safety net: check_nesting bounds it
        raise InfantsimError(f"{path}: nests too deeply") from None

    def bad(section, key, expected):
        line = _line(text, section, key)
        where = f"[{section}] {key}" if key else f"[{section}]"
        raise InfantsimError(f"{path}{f', line {line}' if line else ''}: {where}: expected {expected}")

    study, design = _check_tables(data, bad)
    from ..protocol import MAX_SEED
    if study.get("seed", 0) > MAX_SEED:
        bad("study", "seed", f"a whole number 0 to {MAX_SEED} (2**63 - 1)")
    from . import registry
    try:
        paradigm = registry.get(study["paradigm"])
    except InfantsimError as e:
        bad("study", "paradigm", str(e).split("; ", 1)[-1])
    conds, ages, caps = _check_design(design, paradigm, bad)
    sample = None
    if "sample" in design:        # twins of real infants (`run --sample`): the file is the design
        others = [k for k in ("conditions", "ages_months", "ages_days", "n_per_cell", "caps")
                  if k in design]
        if others:
            bad("design", "sample", f"a sample file alone; leave out {', '.join(others)}")
        sample = Path(path).parent / design["sample"]
    settings = _check_settings(data.get("settings", {}), paradigm, bad)
    hyps = _check_hypotheses(data.get("hypothesis", []), paradigm, bad)
    return {"paradigm": paradigm, "seed": study.get("seed", 0), "out": study.get("out", "results"),
            "workers": study.get("workers"), "conditions": conds, "ages": ages,
            "n": design.get("n_per_cell"), "caps": caps, "sample": sample,
            "settings": settings, "hypotheses": hyps,
            "text": text}


def _check_tables(data: dict, bad) -> tuple[dict, dict]:
    """The sections, and the keys and types of [study] and [design]."""
    for sec in data:
        if sec not in SECTIONS:
            bad(sec, None, f"one of the sections {', '.join('[' + s + ']' for s in SECTIONS)}")
    study, design = data.get("study", {}), data.get("design", {})
    for sec, table, keys in (("study", study, STUDY_KEYS), ("design", design, DESIGN_KEYS)):
        if not isinstance(table, dict):
            bad(sec, None, "a table")
        for k, v in table.items():
            if k not in keys:
                bad(sec, k, f"one of the keys {', '.join(keys)}")
            want = keys[k]
            if want is int and (not isinstance(v, int) or isinstance(v, bool) or v < 0):
                bad(sec, k, "a whole number >= 0")
            if want is str and not isinstance(v, str):
                bad(sec, k, "a quoted text")
            if want is list and (not isinstance(v, list) or not v):
                bad(sec, k, "a non-empty list")
            if want is dict and not isinstance(v, dict):
                bad(sec, k, 'a table of age = N, e.g. caps = { "9" = 12 }')
    if "paradigm" not in study:
        bad("study", "paradigm", 'the paradigm\'s name, e.g. paradigm = "gaze_following"')
    return study, design


def _check_design(design: dict, paradigm, bad) -> tuple[list | None, list | None, dict]:
    """Conditions, ages (in months) and per-age caps of [design]."""
    conds = design.get("conditions")
    for c in conds or []:
        if not isinstance(c, str) or c not in paradigm.conditions:
            bad("design", "conditions", f"conditions of {paradigm.name}: "
                f"{', '.join(paradigm.conditions)}; got {c!r}")
    if "ages_months" in design and "ages_days" in design:
        bad("design", "ages_days", "ages_months or ages_days, not both")
    ages = None
    for k, scale in (("ages_months", 1.0), ("ages_days", 1.0 / DAYS_PER_MONTH)):
        if k in design:
            vals = design[k]
            if len(vals) > MAX_AGES:
                bad("design", k, f"at most {MAX_AGES} ages; got {len(vals):,}")
            if not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                       and math.isfinite(a) for a in vals):
                bad("design", k, "a list of numbers")
            ages = [round(float(a) * scale, 6) if scale != 1.0 else float(a) for a in vals]
    if design.get("n_per_cell") == 0:
        bad("design", "n_per_cell", "a whole number >= 1")
    caps = {}
    for a, c in (design.get("caps") or {}).items():
        try:
            age = float(a)
        except ValueError:
            bad("design", "caps", f'ages in months as keys, e.g. "9" = 12; got {a!r}')
        if not isinstance(c, int) or isinstance(c, bool) or c < 1:
            bad("design", "caps", f"a whole number >= 1 for age {a}")
        caps[age] = c
    return conds, ages, caps


def _check_settings(settings, paradigm, bad) -> dict:
    if not isinstance(settings, dict):
        bad("settings", None, "a table of KEY = VALUE")
    for k, v in settings.items():
        if k not in paradigm.settings:
            bad("settings", k, f"a setting of {paradigm.name} (see `infantsim list {paradigm.name}`)")
        if isinstance(v, dict):
            bad("settings", k, accepts(paradigm.settings[k].parse))
        try:
            paradigm.settings[k].parse(k, _setting_text(v))
        except InfantsimError:
            bad("settings", k, f"{accepts(paradigm.settings[k].parse)}; got {v!r}")
    return settings


def _check_hypotheses(hyps, paradigm, bad) -> list:
    if not isinstance(hyps, list):
        bad("hypothesis", None, "[[hypothesis]] tables")
    measures = set(paradigm.measures)
    for h in hyps:
        if not isinstance(h, dict):
            bad("hypothesis", None, "[[hypothesis]] tables, each with a measure, factor, "
                "levels and direction")
        for k in h:
            if k not in HYPOTHESIS_KEYS:
                bad("hypothesis", k, f"one of the keys {', '.join(HYPOTHESIS_KEYS)}")
        for k in ("measure", "factor", "levels", "direction"):
            if k not in h:
                bad("hypothesis", None, f"a {k} in every [[hypothesis]]")
        for k, want in HYPOTHESIS_KEYS.items():     # each field of its type
            if k in h and want in (str, list, dict) and not isinstance(h[k], want):
                bad("hypothesis", k, {str: "a quoted text", list: "a list",
                                      dict: 'a table, e.g. { age_months = 9 }'}[want])
        if h["measure"] not in measures:
            bad("hypothesis", "measure", f"a measure of {paradigm.name}: {', '.join(sorted(measures))}")
        if h["factor"] not in FACTORS:
            bad("hypothesis", "factor", f"{' or '.join(FACTORS)}; got {h['factor']!r}")
        if h["direction"] not in DIRECTIONS:
            bad("hypothesis", "direction", " | ".join(DIRECTIONS))
        if len(h["levels"]) != 2:
            bad("hypothesis", "levels", "two levels of the factor")
        for k, v in [*(("levels", lev) for lev in h["levels"]),
                     *((f, v) for f, v in (h.get("at") or {}).items())]:
            factor = h["factor"] if k == "levels" else k
            if factor not in FACTORS:
                bad("hypothesis", "at", f"a table of {' and/or '.join(FACTORS)}; got {factor!r}")
            if factor == "condition" and (not isinstance(v, str) or v not in paradigm.conditions):
                bad("hypothesis", k, f"conditions of {paradigm.name}: "
                    f"{', '.join(paradigm.conditions)}; got {v!r}")
            if factor == "age_months" and not (isinstance(v, (int, float)) and not isinstance(v, bool)
                                               and math.isfinite(v)):
                bad("hypothesis", k, f"ages in months (numbers); got {v!r}")
        for k in ("alpha", "sesoi"):
            if k in h and not (isinstance(h[k], (int, float)) and 0 < h[k] < (1 if k == "alpha" else 100)):
                bad("hypothesis", k, "a number between 0 and 1" if k == "alpha" else "a d > 0")
    return hyps


def _setting_text(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, list):
        return ",".join(_setting_text(x) for x in v)
    return str(v)


def to_argv(s: dict) -> list[str]:
    """The equivalent command line of a loaded study file (after `infantsim`)."""
    argv = ["run", s["paradigm"].name, "--seed", str(s["seed"]), "--out", str(s["out"])]
    if s["workers"] is not None:
        argv += ["--workers", str(s["workers"])]
    if s["n"] is not None:
        argv += ["--subjects", str(s["n"])]
    if s["ages"]:
        argv += ["--age"] + [repr(a) for a in s["ages"]]
    if s["conditions"]:
        argv += ["--condition"] + list(s["conditions"])
    for age, cap in s.get("caps", {}).items():
        argv += ["--cap", f"{age!r}={cap}"]
    if s.get("sample"):
        argv += ["--sample", str(s["sample"])]
    for k, v in s["settings"].items():
        argv += ["--set", f"{k}={_setting_text(v)}"]
    return argv


def from_manifest(manifest: dict) -> str:
    """The study file that repeats a run: its own file if it came from one, otherwise
    the file of its command line."""
    if manifest.get("study"):
        return manifest["study"]
    from . import registry
    from .parser import build
    p = registry.get(manifest["paradigm"])
    for c in manifest.get("conditions") or []:
        if c not in p.conditions:
            raise InfantsimError(f"the manifest's condition {c!r} is not one of {p.name}'s "
                                 f"({', '.join(p.conditions)}); give the manifest.json a run wrote")
    command = list(manifest.get("command") or [])[1:]
    try:
        args = build().parse_args(command)
    except (InfantsimError, SystemExit):
        args = None
    sets = {}
    for item in getattr(args, "set", None) or []:
        k, _, v = item.partition("=")
        k = k.split(".", 1)[1] if k.split(".", 1)[0] == p.name else k
        try:                                  # a number or true/false stays one in the file
            sets[k] = tomllib.loads(f"x = {v}")["x"]
        except tomllib.TOMLDecodeError:
            sets[k] = v
    out = getattr(args, "out", None) or "results"
    return template(p, seed=int(manifest.get("seed") or 0), out=out,
                    conditions=manifest.get("conditions"), ages=manifest.get("ages"),
                    n=manifest.get("subjects_per_group"), settings=sets) \
        + f"# made from the manifest of: infantsim {shlex.join(command)}\n"
