"""The hypotheses a study file states (`[[hypothesis]]`), tested on the run it made: as
APA paragraphs, with the power a power run found, and as a tidy table."""

from __future__ import annotations

import io
import math
import warnings
from pathlib import Path

import pandas as pd

from infantsim.errors import InfantsimError

from .apa import group_text
from .notation import apa, apa_p, sym
from .patterns import tost
from .stats import compare, fmt_level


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


def hypothesis_results(t: dict, subjects: pd.DataFrame) -> list[dict]:
    """Each hypothesis of the study file the run came from, tested: its groups, the test
    and, for a predicted null, the equivalence test; `supported` by its own alpha."""
    text = t["manifest"].get("study")
    if not text:
        return []
    out = []
    for h in _manifest_hypotheses(text, t, subjects):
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
        row = {"paradigm": t["paradigm"], "hypothesis": name, "measure": h["measure"],
               "factor": h["factor"], "direction": h["direction"],
               "at": ", ".join(f"{k} = {fmt_level(v)}" for k, v in (h.get("at") or {}).items()),
               "levels": [str(v) for v in h["levels"]], "groups": (a, b), "test": x,
               "p_tost": math.nan, "sesoi_d": float(h.get("sesoi", 0.5)), "supported": None}
        alpha = float(h.get("alpha", 0.05))
        if x.test != "none" and h["direction"] == "none":
            row["p_tost"] = tost(a, b, row["sesoi_d"])
            row["supported"] = bool(row["p_tost"] < alpha)
        elif x.test != "none":
            right = x.statistic > 0 if h["direction"] == "greater" else x.statistic < 0
            row["supported"] = bool(right and x.p < alpha)
        out.append(row)
    return out


def hypothesis_paragraphs(t: dict, subjects: pd.DataFrame, power_dir: Path | None = None) -> list[str]:
    """A Results paragraph per hypothesis of the study file the run came from, and the
    power statement when a power run exists."""
    powers = None if power_dir is None else read_power_summary(Path(power_dir))
    out = []
    for r in hypothesis_results(t, subjects):
        x, (a, b), name = r["test"], r["groups"], r["hypothesis"]
        if x.test == "none":
            out.append(f"{name}: not tested ({x.note}).")
            continue
        res = apa(x)
        if r["direction"] == "none":
            res += (f"; equivalence test against |{sym('d')}| < {r['sesoi_d']:g}: "
                    f"{apa_p(r['p_tost'])}")
        held = "supported" if r["supported"] else "not supported"
        line = (f"{name} ({held}). {r['measure']} for {group_text(r['levels'][0], a)} against "
                f"{group_text(r['levels'][1], b)}: {res}.")
        if powers is not None:
            row = powers[(powers.hypothesis == name)]
            if len(row):
                p = row.iloc[0]
                line += (f" By simulation ({p['method']}), 80% power needs "
                         f"{p['N for 80%']} infants per cell, 90% {p['N for 90%']}, 95% "
                         f"{p['N for 95%']}.")
        out.append(line)
    return out


def hypothesis_frame(t: dict, subjects: pd.DataFrame) -> pd.DataFrame:
    """The hypotheses as a tidy table (`hypotheses.csv`)."""
    rows = []
    for r in hypothesis_results(t, subjects):
        x, (a, b) = r["test"], r["groups"]
        df = list(x.df) + [math.nan]
        rows.append({"paradigm": r["paradigm"], "hypothesis": r["hypothesis"], "measure": r["measure"],
                     "factor": r["factor"], "at": r["at"], "level_a": r["levels"][0],
                     "level_b": r["levels"][1], "direction": r["direction"],
                     "mean_a": a.mean() if len(a) else math.nan, "n_a": len(a),
                     "mean_b": b.mean() if len(b) else math.nan, "n_b": len(b), "test": x.test,
                     "df": df[0], "statistic": x.statistic, "p": x.p, "effect_size": x.effect_name,
                     "effect_size_value": x.effect, "sesoi_d": r["sesoi_d"], "p_tost": r["p_tost"],
                     "supported": r["supported"]})
    return pd.DataFrame(rows)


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
