"""Simulated groups among published effect sizes: a random-effects pooled estimate and a
forest plot. The data come from analysis/data/ (with their provenance in its README)."""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.development import DAYS_PER_MONTH
from infantsim.errors import InfantsimError

from .stats import dz_with_variance


def published(dataset: str) -> pd.DataFrame:
    res = resources.files("infantsim.analysis").joinpath("data", f"{dataset}.csv")
    if not res.is_file():
        raise InfantsimError(f"no published dataset {dataset!r} in analysis/data")
    with res.open("rb") as f:
        df = pd.read_csv(f)
    return df[np.isfinite(df["d"]) & np.isfinite(df["d_var"])].reset_index(drop=True)


def simulated(subjects: pd.DataFrame, measure: str, factors) -> list[dict]:
    out = []
    for key, g in subjects.groupby(factors, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        d, v = dz_with_variance(g[measure])
        parts = dict(zip(factors, key))
        label = "simulated " + ", ".join(
            f"{v:g} months" if f == "age_months" else str(v) for f, v in parts.items())
        out.append({"label": label, "d": d, "d_var": v, "n": len(g),
                    "group": str(parts.get("condition", key[0]))})
    return out


METHODS = {"DerSimonian-Laird": "dl", "Paule-Mandel": "pm"}


def pool(d, v, method: str = "dl") -> dict:
    """The random-effects pooled estimate of effect sizes d with variances v
    (statsmodels `combine_effects`; method "dl" DerSimonian-Laird or "pm" Paule-Mandel)."""
    from statsmodels.stats.meta_analysis import combine_effects
    d, v = np.asarray(d, dtype=float), np.asarray(v, dtype=float)
    keep = np.isfinite(d) & np.isfinite(v) & (v > 0)
    d, v = d[keep], v[keep]
    if len(d) == 1:
        e = 1.96 * math.sqrt(v[0])
        return {"k": 1, "d": float(d[0]), "ci_low": float(d[0] - e), "ci_high": float(d[0] + e),
                "tau2": 0.0, "Q": 0.0}
    r = combine_effects(d, v, method_re=method, use_t=False)
    lo, hi = r.conf_int(alpha=0.05, use_t=False)[1]      # row 1: random effects
    return {"k": int(len(d)), "d": float(r.mean_effect_re), "ci_low": float(lo),
            "ci_high": float(hi), "tau2": float(r.tau2), "Q": float(r.q)}


def pooled_both(d, v) -> dict:
    return {name: pool(d, v, m) for name, m in METHODS.items()}


def study_level(pub: pd.DataFrame, cluster: str) -> pd.DataFrame:
    """One effect per study: the mean d and the mean variance of its effect sizes (a simple
    and conservative treatment of dependent effect sizes), with its largest sample."""
    n = pub["n_1"] if "n_1" in pub else pd.Series(np.nan, index=pub.index)
    cite = pub["short_cite"] if "short_cite" in pub else pub[cluster].astype(str)
    age = pub["mean_age_1"] if "mean_age_1" in pub else pd.Series(np.nan, index=pub.index)
    return (pd.DataFrame({cluster: pub[cluster], "d": pub["d"], "d_var": pub["d_var"], "_n": n,
                          "_cite": cite, "_age": age}).groupby(cluster)
            .agg(d=("d", "mean"), v=("d_var", "mean"), k=("d", "size"), n=("_n", "max"),
                 cite=("_cite", "first"), age=("_age", "mean")).reset_index())


def summary(meta, subjects: pd.DataFrame, factors) -> dict:
    """Pooled estimates by DerSimonian-Laird and Paule-Mandel: over the effect sizes as they
    stand, and, when the design names a cluster, over study means (`study_level`)."""
    pub = published(meta.dataset)
    out = {"published": pub, "pooled_all": pooled_both(pub["d"], pub["d_var"]),
           "simulated": simulated(subjects, meta.measure, factors), "meta": meta}
    if meta.cluster and meta.cluster in pub:
        st = study_level(pub, meta.cluster)
        out["studies"] = st
        out["pooled"] = pooled_both(st["d"], st["v"])
    else:
        out["pooled"] = out["pooled_all"]
    return out


def forest_plot(s: dict, path: Path) -> None:
    """One labelled row per study (N, d and its 95% CI), the pooled literature estimate,
    then the simulated groups, set apart, with each account's pooled estimate."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    st = s.get("studies")
    if st is None:
        pub = s["published"]
        st = pd.DataFrame({"d": pub["d"], "v": pub["d_var"], "k": 1, "n": np.nan,
                           "cite": [f"effect {i + 1}" for i in range(len(pub))], "age": np.nan})
    st = st.sort_values(["age", "cite"]).reset_index(drop=True)
    sims = s["simulated"]
    rows = []          # (label, d, lo, hi, kind)
    for r in st.itertuples():
        e = 1.96 * math.sqrt(r.v)
        n = "" if not np.isfinite(r.n) else f", N = {int(r.n)}"
        rows.append((f"{r.cite} (k = {r.k}{n})", r.d, r.d - e, r.d + e, "study"))
    pl = s["pooled"]["DerSimonian-Laird"]
    rows.append((f"Published, random effects (DL), {pl['k']} studies", pl["d"], pl["ci_low"],
                 pl["ci_high"], "pooled"))
    rows.append(("", math.nan, math.nan, math.nan, "gap"))
    by_cond: dict[str, list] = {}
    for sm in sims:
        e = 1.96 * math.sqrt(sm["d_var"])
        rows.append((f"{sm['label']} (n = {sm['n']})", sm["d"], sm["d"] - e, sm["d"] + e, "sim"))
        by_cond.setdefault(sm["group"], []).append(sm)
    for cond, group in by_cond.items():
        if len(group) > 1:
            p = pool([g["d"] for g in group], [g["d_var"] for g in group])
            rows.append((f"Simulated {cond}, pooled over ages (DL)", p["d"], p["ci_low"], p["ci_high"],
                         "simpooled"))
    fig, ax = plt.subplots(figsize=(8.5, 0.26 * len(rows) + 1.6))
    y = np.arange(len(rows))[::-1]
    for (label, d, lo, hi, kind), yy in zip(rows, y):
        if kind == "gap":
            ax.axhline(yy, color="0.7", lw=0.6, ls=":")
            continue
        if kind in ("pooled", "simpooled"):
            c = "k" if kind == "pooled" else "C3"
            ax.fill([lo, d, hi, d], [yy, yy + 0.35, yy, yy - 0.35], color=c, zorder=3)
        else:
            c = "0.3" if kind == "study" else "C0"
            ax.errorbar([d], [yy], xerr=[[d - lo], [hi - d]], fmt="s" if kind == "sim" else "o",
                        color=c, ms=4, lw=1.0, capsize=2)
        ax.text(1.02, yy, f"{d:.2f} [{lo:.2f}, {hi:.2f}]", transform=ax.get_yaxis_transform(),
                va="center", fontsize=7)
    ax.set_yticks(y, [r[0] for r in rows], fontsize=7)
    lo = min(r[2] for r in rows if np.isfinite(r[2]))
    hi = max(r[3] for r in rows if np.isfinite(r[3]))
    pad = 0.05 * (hi - lo)
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(-1, len(rows))
    ax.axvline(0, color="k", lw=0.6)
    ax.set_xlabel("Cohen's d, matching vs non-matching gestures (95% CI)")
    ax.set_title(f"{s['meta'].description or s['meta'].dataset}: study means (grey), "
                 "simulated groups (blue, d_z)", fontsize=9)
    save_figure(fig, Path(path))


# ---- by age: each simulated account beside the infants of that age -------------------
AGE_WINDOW_DAYS = 10.0     # a published sample joins the nearest simulated age within this


def _age_bins(pub: pd.DataFrame, ages_days: list[float]) -> pd.Series:
    """The simulated age (days) nearest each published sample's mean age, or NaN."""
    a = np.asarray(ages_days, dtype=float)
    age = pub["mean_age_1"].to_numpy(dtype=float)
    near = a[np.abs(age[:, None] - a[None, :]).argmin(axis=1)]
    return pd.Series(np.where(np.abs(near - age) <= AGE_WINDOW_DAYS, near, np.nan), index=pub.index)


def by_age(s: dict, subjects: pd.DataFrame) -> list[dict]:
    """Per simulated age: each account's predicted d_z, beside the published effect sizes of
    infants of that age (per study, and pooled over the studies by random effects).

    Which account the data favour, by how much and how certain: each account predicts the
    published estimate as Normal(d_account, v_published + v_account); the Bayes factor is
    the ratio of those densities at the published d (favoured account : the next best),
    and P(favoured) is its posterior probability with equal prior odds."""
    from scipy.stats import norm
    meta = s["meta"]
    cluster = meta.cluster or "short_cite"
    days = {a: a * DAYS_PER_MONTH for a in sorted(subjects["age_months"].unique())}
    pub = s["published"].copy()
    pub["bin"] = _age_bins(pub, list(days.values()))
    out = []
    for age, day in days.items():
        sims = {}
        for c, g in subjects[subjects.age_months == age].groupby("condition", sort=True):
            d, v = dz_with_variance(g[meta.measure])
            sims[c] = (d, v, len(g))
        rows = pub[pub["bin"] == day]
        if rows.empty or not sims:
            continue
        studies = study_level(rows, cluster).sort_values("age")
        groups = [(r.cite, r.k, r.d, r.v) for r in studies.itertuples()]
        if len(studies) > 1:
            pl = pool(studies["d"], studies["v"])
            se = (pl["ci_high"] - pl["d"]) / 1.96
            groups.append((f"all {len(studies)} studies (random effects)", int(studies["k"].sum()),
                           pl["d"], se * se))
        for label, k, d, v in groups:
            ll = {c: float(norm.logpdf(d, sd, math.sqrt(v + sv))) for c, (sd, sv, _) in sims.items()}
            order = sorted(ll, key=ll.get, reverse=True)
            bf = math.exp(ll[order[0]] - ll[order[1]]) if len(order) > 1 else float("nan")
            out.append({"age_months": age, "age_days": day, "published": label, "k": int(k),
                        "d": d, "d_var": v, "simulated": sims, "favoured": order[0], "bf": bf,
                        "p_favoured": bf / (1.0 + bf) if math.isfinite(bf) else float("nan")})
    return out


def by_age_rows(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    if not rows:
        return [], []
    accounts = list(rows[0]["simulated"])
    head = (["age (days)", "published", "k", "published d [95% CI]"]
            + [f"{c} d_z [95% CI]" for c in accounts] + ["data favour", "Bayes factor", "P(favoured)"])
    body = []
    for r in rows:
        e = 1.96 * math.sqrt(r["d_var"])
        cells = [f"{r['age_days']:.0f}", r["published"], str(r["k"]),
                 f"{r['d']:.2f} [{r['d'] - e:.2f}, {r['d'] + e:.2f}]"]
        for c in accounts:
            d, v, _ = r["simulated"].get(c, (float("nan"), float("nan"), 0))
            se = 1.96 * math.sqrt(v)
            cells.append(f"{d:.2f} [{d - se:.2f}, {d + se:.2f}]")
        bf = r["bf"]
        cells += [r["favoured"], f"{bf:.3g}" if bf < 1e6 else f"{bf:.1e}", f"{r['p_favoured']:.3f}"]
        body.append(cells)
    return head, body


def forest_by_age(rows: list[dict], path: Path) -> None:
    """One panel per simulated age: the published studies of infants that age (study means,
    95% CIs), their pooled estimate, and each simulated account."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    ages = sorted({r["age_days"] for r in rows})
    if not ages:
        return
    accounts = list(rows[0]["simulated"])
    fig, axes = plt.subplots(1, len(ages), figsize=(4.2 * len(ages), 3.8), sharex=True, squeeze=False)
    for ax, day in zip(axes[0], ages):
        here = [r for r in rows if r["age_days"] == day]
        labels, y = [], 0
        for r in here:
            e = 1.96 * math.sqrt(r["d_var"])
            pooled = r["published"].startswith("all ")
            ax.errorbar([r["d"]], [y], xerr=[e], fmt="D" if pooled else "o", color="k" if pooled else "0.45",
                        ms=6 if pooled else 4, lw=1.0)
            labels.append(f"{r['published']} (k = {r['k']})")
            y += 1
        for j, c in enumerate(accounts):
            d, v, n = here[0]["simulated"][c]
            ax.errorbar([d], [y], xerr=[1.96 * math.sqrt(v)], fmt="s", color=f"C{j}", ms=6, lw=1.2)
            labels.append(f"simulated {c} (n = {n})")
            y += 1
        ax.set_yticks(range(y), labels, fontsize=7)
        ax.invert_yaxis()
        ax.axvline(0, color="k", lw=0.6)
        ax.set_title(f"{day:.0f} days ({day / 7:.0f} weeks)", fontsize=9)
        ax.set_xlabel("Cohen's d (matching vs non-matching)", fontsize=8)
    fig.suptitle("Neonatal imitation by age: MetaLab (Davis et al. 2021) and the two accounts", fontsize=9)
    fig.tight_layout()
    save_figure(fig, Path(path))
