"""The accounts of development, compared against the infant data (issue 26).

An account is a set of run settings, defined here and nowhere else (`ACCOUNTS`):

| account | settings | what it says |
| --- | --- | --- |
| experience (graded) | development = experience, gate = bayes | each term is used as far as the evidence says it is informative |
| experience (threshold) | development = experience, gate = evidence | a term is used once its evidence passes `usable_evidence` |
| maturation | development = maturation | the paper's age timeline switches the terms on |

Where the data come from. `infantsim run` runs, beside each paradigm that takes these
settings, the same design under the other accounts: the same subjects (the same numbers,
so the same seeds), the same conditions, ages and settings, with only the account's
settings changed. It runs them only in the groups that a published cell mean applies to,
so that the comparison costs what it needs and no more (a paradigm with no published cell
mean, such as the maze, runs nothing more and its report says so). Each account's records
are a results folder of their own, `OUT/<paradigm>.accounts/<account>/<paradigm>/`,
written, resumed and refused like every other (its part store, its manifest with the
SHA-256 of its tables), and listed in the main manifest under "accounts"; an account
whose settings are the main run's is the main run's records. The main records are the
same bytes with or without the accounts. We chose this over a separate command so that
the main job's report holds the comparison; the cost is measured in docs/development.md.

The statistics (`compare_accounts`), for each account against the published cell means
(`Design.published` on the scale "M": a group mean, with its N and SD where the source
gives them):
- the RMSE of the simulated cell means against the published ones, with a 95% percentile
  bootstrap interval over the simulated infants (resampled within each group, seeded from
  the run seed and the paradigm), and the difference from the default account's RMSE
  with its paired interval (the same resampled infants under every account);
- where every cell gives its N, the log-likelihood of the infant cell means under the
  account: a published mean of N infants is normal around the account's mean with
  variance SD^2 / N + s^2 / n (SD the published SD, or the account's own spread s where
  the source gives none; n the simulated infants). The accounts are run, not fitted to
  the infant data, so this is already a score on data they never saw: there is nothing
  to cross-validate, and with no fitted parameter dAIC = -2 dlogL and the Bayes factor
  against the default account is exp(dlogL).
A paradigm whose cells give no N shows the RMSE only and says so; a published value with
no simulated group in the run, or on another scale, is listed, not dropped.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.errors import InfantsimError

from .stats import BOOTSTRAP, fmt_level


@dataclass(frozen=True)
class Account:
    name: str
    slug: str                       # its folder under OUT/<paradigm>.accounts/
    settings: Mapping[str, str]     # --set KEY=VALUE texts


ACCOUNTS = (
    Account("experience (graded)", "graded", {"development": "experience", "gate": "bayes"}),
    Account("experience (threshold)", "threshold", {"development": "experience", "gate": "evidence"}),
    Account("maturation", "maturation", {"development": "maturation"}),
)


def defined(settings: Mapping) -> bool:
    """Whether a paradigm takes every account's settings (its settings or their defaults)."""
    return bool(ACCOUNTS) and all(k in settings for a in ACCOUNTS for k in a.settings)


def _text(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def default_account(defaults: Mapping) -> Account:
    """The account the paradigm's default settings are (the first if none is)."""
    for a in ACCOUNTS:
        if all(_text(defaults.get(k)) == v for k, v in a.settings.items()):
            return a
    return ACCOUNTS[0]


def _where(pub) -> str:
    return ", ".join(x for x in (
        pub.condition or "",
        f"age {fmt_level(pub.age_months)}" if pub.age_months is not None else "",
        f"ages {fmt_level(pub.age_range[0])}-{fmt_level(pub.age_range[1])}" if pub.age_range else "")
        if x) or "all groups"


def published_cells(design, groups, params: Mapping) -> tuple[list, list]:
    """(cells, unused): each numeric published group mean with the run's groups
    (condition, age) it applies to, and every other published value with why it is not
    compared (a description, another scale, or no simulated group in this run)."""
    cells, unused = [], []
    for pub in design.published:
        label = f"{pub.measure}: {_where(pub)}"
        if not isinstance(pub.value, (int, float)):
            unused.append((label, "a description, not a number"))
            continue
        if pub.scale != "M":
            unused.append((label, f"on the {pub.scale} scale, not a group mean"))
            continue
        match = [(c, a) for c, a in groups if pub.applies(c, a, params.get(c, {}))]
        if not match:
            unused.append((label, "no simulated group of this run"))
            continue
        cells.append((pub, label, match))
    return cells, unused


def groups_to_run(design, groups, params: Mapping) -> list:
    """The run's groups that some published cell mean applies to (the accounts run these)."""
    cells, _ = published_cells(design, groups, params)
    need = {g for _, _, match in cells for g in match}
    return [g for g in groups if g in need]


# ---- the comparison -------------------------------------------------------------------
def _rng(seed: int, paradigm: str) -> np.random.Generator:
    return np.random.default_rng([int(seed) & 0xFFFFFFFF, zlib.crc32(f"accounts|{paradigm}".encode())])


def _norm_logpdf(y, m, var):
    """log N(y; m, var); with no variance, -inf where y != m (the account rules the
    published mean out) and NaN where y == m (no density)."""
    m, var = np.asarray(m, dtype=float), np.asarray(var, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ll = -0.5 * (np.log(2 * np.pi * var) + (y - m) ** 2 / var)
    return np.where(var > 0, ll, np.where(y != m, -np.inf, np.nan))


def _cell_stats(df: pd.DataFrame, cells, numbers, idx, boot: int) -> list[dict]:
    """One account's pooled mean and variance in each published cell, and their
    bootstrap replicates (the resampled subject positions `idx` of each group)."""
    out = []
    s = df.set_index("subject")
    for pub, _, match in cells:
        xs = [pd.to_numeric(s.reindex(numbers[g])[pub.measure], errors="coerce").to_numpy(dtype=float)
              for g in match]
        flat = np.concatenate(xs)
        flat = flat[~np.isnan(flat)]
        bs, bss, bn = np.zeros(boot), np.zeros(boot), np.zeros(boot)
        for g, x in zip(match, xs):
            r = x[idx[g]]
            bs += np.nansum(r, axis=1)
            bss += np.nansum(r * r, axis=1)
            bn += np.sum(~np.isnan(r), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            bm = bs / bn
            bvar = (bss - bn * bm * bm) / (bn - 1)
        out.append({"n": len(flat), "mean": float(flat.mean()) if len(flat) else math.nan,
                    "var": float(flat.var(ddof=1)) if len(flat) > 1 else math.nan,
                    "boot_mean": bm, "boot_var": bvar})
    return out


def _loglik(cells, means, variances, nsim):
    """log L of the published cell means: each normal around the account's mean with
    variance SD^2 / N + s^2 / n (module text); arrays of replicates give arrays."""
    total = 0.0
    for (pub, _, _), m, v, k in zip(cells, means, variances, nsim):
        spread = float(pub.sd) ** 2 if pub.sd is not None else v
        total = total + _norm_logpdf(float(pub.value), m, spread / float(pub.n) + v / k)
    return total


def _score(pc: list[dict], cells, y, has_lik: bool) -> dict:
    """One account's RMSE (and log-likelihood) with their bootstrap replicates."""
    means = np.array([c["mean"] for c in pc])
    row = {"n": int(sum(c["n"] for c in pc)), "cells": len(pc),
           "rmse": float(np.sqrt(np.mean((means - y) ** 2))),
           "rmse_boot": np.sqrt(np.mean((np.stack([c["boot_mean"] for c in pc]) - y[:, None]) ** 2, axis=0))}
    if has_lik:
        nsim = [c["n"] for c in pc]
        ll = _loglik(cells, [c["mean"] for c in pc], [c["var"] for c in pc], nsim)
        row["loglik"] = float(ll)
        row["loglik_boot"] = _loglik(cells, [c["boot_mean"] for c in pc], [c["boot_var"] for c in pc], nsim)
        flat = [label for c, (pub, label, _) in zip(pc, cells) if pub.sd is None and not c["var"] > 0]
        row["undefined"] = ("no spread among the simulated infants and no published SD in "
                            + "; ".join(flat) + (": the account rules the published mean out"
                                                 if ll == -np.inf else "")) if flat else ""
    return row


def compare_accounts(design, records: Mapping[str, pd.DataFrame], default: str, seed: int = 0,
                     paradigm: str = "", params: Mapping | None = None,
                     boot: int = BOOTSTRAP) -> dict:
    """Each account's agreement with the published cell means. `records` maps an
    account's name to its subjects (columns subject, seed, condition, age_months and the
    measures); the groups are the default account's. Returns {"rows", "cells", "unused",
    "likelihood", "note", "default"}."""
    base = records[default]
    groups = sorted({(str(c), float(a)) for c, a in zip(base["condition"], base["age_months"])})
    cells, unused = published_cells(design, groups, params or {})
    out = {"cells": [], "unused": unused, "rows": [], "likelihood": False, "note": "",
           "default": default}
    if not cells:
        out["note"] = ("no published group mean applies to this run"
                       + (f" (its published values: {'; '.join(f'{u} ({w})' for u, w in unused)})"
                          if unused else " (the design cites none)"))
        return out
    # the paired bootstrap: within each group, the same resampled subject numbers for all
    rng, idx, numbers = _rng(seed, paradigm), {}, {}
    for g in sorted({g for _, _, match in cells for g in match}):
        block = base[(base["condition"].astype(str) == g[0]) & (base["age_months"].astype(float) == g[1])]
        numbers[g] = np.sort(block["subject"].to_numpy())
        idx[g] = rng.integers(0, len(numbers[g]), size=(boot, len(numbers[g])))
    stats_by = {name: _cell_stats(df, cells, numbers, idx, boot) for name, df in records.items()}
    y = np.array([float(pub.value) for pub, _, _ in cells])
    out["likelihood"] = has_lik = all(pub.n for pub, _, _ in cells)
    summary = {name: {"account": name, **_score(pc, cells, y, has_lik)} for name, pc in stats_by.items()}
    out["cells"] = [{"cell": label, "published": float(pub.value), "n": pub.n, "sd": pub.sd,
                     "status": pub.status, "source": pub.source,
                     "groups": "; ".join(f"{c}, age {fmt_level(a)}" for c, a in match),
                     **{name: stats_by[name][i]["mean"] for name in records}}
                    for i, (pub, label, match) in enumerate(cells)]
    d = summary[default]
    for name, row in summary.items():
        row["rmse_ci"] = _ci(row["rmse_boot"])
        row["d_rmse"] = row["rmse"] - d["rmse"]
        row["d_rmse_ci"] = _ci(row["rmse_boot"] - d["rmse_boot"]) if name != default else (0.0, 0.0)
        if has_lik:
            row["loglik_ci"] = _ci(row["loglik_boot"], "inverted_cdf")  # no interpolation to -inf
            with np.errstate(invalid="ignore"):
                dl = float(np.float64(row["loglik"]) - np.float64(d["loglik"]))
            row["d_aic"] = -2.0 * dl
            row["log10_bf"] = dl / math.log(10)
        out["rows"].append({k: v for k, v in row.items() if not k.endswith("_boot")})
    if not has_lik:
        out["note"] = ("RMSE only: no likelihood, as the source gives no N for "
                       + "; ".join(label for pub, label, _ in cells if not pub.n))
    return out


def _ci(x, method: str = "linear") -> tuple[float, float]:
    """The 95% percentile interval of bootstrap values (NaN ones left out)."""
    x = np.asarray(x, dtype=float)
    x = x[~np.isnan(x)]
    if not len(x):
        return (math.nan, math.nan)
    lo, hi = np.quantile(x, [0.025, 0.975], method=method)
    return float(lo), float(hi)


# ---- reading the records of a run ------------------------------------------------------
def _account_records(folder: Path, entry: Mapping):
    """An account's subjects from its entry in the main manifest, or (None, why)."""
    from infantsim.records import load_paradigm
    rec = entry.get("records")
    if rec is None:
        return None, str(entry.get("note") or "not run")
    if not isinstance(rec, str):
        return None, "its records entry in the manifest is not a folder name"
    if rec == ".":
        return "main", ""
    path = Path(folder) / rec
    home = Path(folder).resolve().parent
    try:
        inside = path.resolve().is_relative_to(home)
    except (OSError, RuntimeError):
        inside = False
    if not inside:
        return None, f"its records {rec} are outside {home}; rerun `infantsim run`"
    if not (path / "manifest.json").exists():
        return None, (f"its records {path} are missing (a stopped run? run the same "
                      "`infantsim run` command again)")
    try:
        _, subjects, _ = load_paradigm(path, trials=False)
    except InfantsimError as e:
        return None, str(e)
    return subjects, ""


def account_table(folder: Path, manifest: Mapping, subjects: pd.DataFrame) -> dict | None:
    """The accounts table of one paradigm folder, from the account records its manifest
    lists; None for a paradigm that does not take the accounts' settings."""
    from infantsim.protocol import Design
    if not defined(manifest.get("defaults") or {}):
        return None
    design = Design.from_dict(manifest["design"])
    entries = manifest.get("accounts")
    default = default_account(manifest.get("defaults") or {}).name
    paradigm = str(manifest.get("paradigm"))
    seed = int(manifest.get("seed") or 0)
    learner = manifest.get("learner")
    if isinstance(learner, Mapping):      # the accounts are settings of the toolkit's own learner
        return {"rows": [], "cells": [], "unused": [], "likelihood": False, "default": default,
                "accounts": [], "note": "the accounts of development are the toolkit's own "
                f"learner's; not run with learner {learner.get('spec', '?')}"}
    if not isinstance(entries, list):
        groups = sorted({(str(c), float(a)) for c, a in zip(subjects["condition"], subjects["age_months"])})
        cells, unused = published_cells(design, groups, manifest.get("params") or {})
        if not cells:
            return compare_accounts(design, {default: subjects}, default, seed, paradigm,
                                    manifest.get("params") or {}) | {"accounts": []}
        return {"rows": [], "cells": [], "unused": unused, "likelihood": False, "default": default,
                "accounts": [], "note": "the accounts were not run with this run (its manifest "
                "lists none: --no-accounts, or an earlier version); run the same `infantsim run` "
                "command without --no-accounts"}
    records, skipped = {}, []
    main = subjects
    for e in entries:
        if not isinstance(e, Mapping) or not isinstance(e.get("name"), str):
            continue
        got, why = _account_records(folder, e)
        if got is None:
            skipped.append((e["name"], why))
            continue
        got = main if isinstance(got, str) else got
        records[e["name"]] = got
    ref = default if default in records else next(iter(records), None)
    if ref is None:
        return {"rows": [], "cells": [], "unused": [], "likelihood": False, "default": default,
                "accounts": entries, "note": "no account's records: "
                + "; ".join(f"{n}: {w}" for n, w in skipped)}
    # paired: each account's infants are the reference's (the same numbers and seeds)
    base = records[ref][["subject", "seed"]].set_index("subject")["seed"]
    for name in list(records):
        s = records[name].set_index("subject")["seed"]
        common = s.index.intersection(base.index)
        if len(common) == 0 or (s.loc[common] != base.loc[common]).any():
            skipped.append((name, "its infants are not the same as the default account's "
                            "(other seeds); rerun `infantsim run`"))
            del records[name]
    # the groups compared are those the default account ran; the others ran those only
    res = compare_accounts(design, records, ref, seed, paradigm, manifest.get("params") or {})
    res["accounts"] = entries
    res["skipped"] = skipped
    res["settings"] = {a.name: a.settings for a in ACCOUNTS}
    return res
