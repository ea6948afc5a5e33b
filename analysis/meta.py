"""Simulated groups among published effect sizes: a random-effects pooled estimate and a
forest plot. The data come from analysis/data/ (with their provenance in its README)."""

from __future__ import annotations

import io
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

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
