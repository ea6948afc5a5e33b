"""Simulated groups among published effect sizes: a random-effects pooled estimate and a
forest plot. The data come from analysis/data/ (with their provenance in its README)."""

from __future__ import annotations

import io
import math
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from infantsim.development import DAYS_PER_MONTH
from infantsim.errors import InfantsimError

from .stats import dz_with_variance, random_effects


def published(dataset: str) -> pd.DataFrame:
    res = resources.files("analysis").joinpath("data", f"{dataset}.csv")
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
        label = "simulated " + " ".join(str(k) for k in key)
        out.append({"label": label, "d": d, "d_var": v, "n": len(g)})
    return out


def summary(meta, subjects: pd.DataFrame, factors) -> dict:
    """Pooled estimates: over the effect sizes as they stand, and, when the design names a
    cluster, over cluster means (mean d and mean variance within each cluster, a simple
    and conservative treatment of dependent effect sizes)."""
    pub = published(meta.dataset)
    out = {"published": pub, "pooled_all": random_effects(pub["d"], pub["d_var"]),
           "simulated": simulated(subjects, meta.measure, factors), "meta": meta}
    if meta.cluster and meta.cluster in pub:
        g = pub.groupby(meta.cluster).agg(d=("d", "mean"), v=("d_var", "mean"))
        out["pooled"] = random_effects(g["d"], g["v"])
    else:
        out["pooled"] = out["pooled_all"]
    return out


def forest_plot(s: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import atomic_write
    pub = s["published"].sort_values("d").reset_index(drop=True)
    sims = s["simulated"]
    n = len(pub) + len(sims) + 1
    fig, ax = plt.subplots(figsize=(7, 9))
    y = np.arange(len(pub))
    se = np.sqrt(pub["d_var"].to_numpy())
    ax.errorbar(pub["d"], y, xerr=1.96 * se, fmt="o", ms=1.5, lw=0.4, color="0.55", label="published effect sizes")
    base = len(pub) + 1
    for k, sm in enumerate(sims):
        e = 1.96 * np.sqrt(sm["d_var"])
        ax.errorbar([sm["d"]], [base + k], xerr=[e], fmt="s", ms=5, color=f"C{k}",
                    label=f"{sm['label']} (n = {sm['n']}): d = {sm['d']:.2f}")
    pl = s["pooled"]
    ax.errorbar([pl["d"]], [-2], xerr=[[pl["d"] - pl["ci_low"]], [pl["ci_high"] - pl["d"]]], fmt="D",
                color="k", ms=6, label=f"random-effects pooled d = {pl['d']:.2f} [{pl['ci_low']:.2f}, "
                f"{pl['ci_high']:.2f}], k = {pl['k']}" + (f" {s['meta'].cluster} means" if s['meta'].cluster else ""))
    ax.axvline(0, color="k", lw=0.6)
    ax.set_ylim(-4, n + 1)
    ax.set_yticks([])
    ax.set_xlim(-3, 7)
    ax.set_xlabel("Cohen's d (matching vs non-matching)")
    ax.set_title(f"{s['meta'].description or s['meta'].dataset}\nand the simulated groups")
    ax.legend(fontsize=6, loc="lower right")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write(Path(path), buf.getvalue())


# ---- by age: each simulated account beside the infants of that age -------------------
AGE_WINDOW_DAYS = 10.0     # a published sample joins the nearest simulated age within this


def _age_bins(pub: pd.DataFrame, ages_days: list[float]) -> pd.Series:
    """The simulated age (days) nearest each published sample's mean age, or NaN."""
    a = np.asarray(ages_days, dtype=float)
    age = pub["mean_age_1"].to_numpy(dtype=float)
    near = a[np.abs(age[:, None] - a[None, :]).argmin(axis=1)]
    return pd.Series(np.where(np.abs(near - age) <= AGE_WINDOW_DAYS, near, np.nan), index=pub.index)


def _study_means(rows: pd.DataFrame, cluster: str) -> pd.DataFrame:
    """One effect per study: the mean d and the mean variance of its effect sizes (the same
    conservative treatment of dependent effect sizes as the pooled estimate)."""
    return (rows.groupby(cluster).agg(d=("d", "mean"), v=("d_var", "mean"), k=("d", "size"),
                                      cite=("short_cite", "first"), age=("mean_age_1", "mean"))
            .reset_index().sort_values("age"))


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
        studies = _study_means(rows, cluster)
        groups = [(r.cite, r.k, r.d, r.v) for r in studies.itertuples()]
        if len(studies) > 1:
            pl = random_effects(studies["d"], studies["v"])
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

    from infantsim.records import atomic_write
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
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write(Path(path), buf.getvalue())
