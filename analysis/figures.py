"""The figures a design declares, drawn beside the paradigm's records."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from infantsim.learner import TERMS
from infantsim.protocol import chance_level

from .stats import describe, fmt_level


def write_figures(t: dict, subjects: pd.DataFrame, folder: Path) -> None:
    """The figures a design declares, beside the paradigm's records (skipped if read-only)."""
    params = next(iter((t["manifest"].get("params") or {}).values()), {})
    try:
        if t["meta"] is not None:
            from .meta import forest_by_age, forest_plot
            forest_plot(t["meta"], Path(folder) / "forest_plot.png")
            if t["meta"].get("by_age"):
                forest_by_age(t["meta"]["by_age"], Path(folder) / "forest_by_age.png")
        if t.get("trajectory", ([], []))[0] and subjects["age_months"].nunique() > 1:
            plot_development(subjects, Path(folder) / "development.png",
                             None if params.get("gate") == "bayes" else params.get("usable_evidence", 1.0))
        for cv, head, body in t.get("curves", []):
            plot_curve(cv, head, body, Path(folder) / f"curve_{cv.y}.png",
                       chance_level(cv.chance, params))
        if subjects["age_months"].nunique() > 1:
            measures = {m.name: m for m in t["design"].measures}
            for m in t["design"].plot_by_age:
                if m in subjects:
                    plot_by_age(subjects, measures.get(m, m), Path(folder) / f"{m}_by_age.png",
                                int(t["manifest"].get("seed") or 0),
                                chance_level(getattr(measures.get(m), "chance", None), params))
    except OSError:
        pass


def _chance(ax, chance: float | None) -> list[float]:
    """The chance line (a random responder's level), if the design declares one."""
    if chance is None:
        return []
    ax.axhline(chance, color="grey", ls=":", lw=1.2, label=f"chance ({chance:.2g})")
    return [chance]


def plot_curve(curve, head: list, body: list, path: Path, chance: float | None = None) -> list[float]:
    """A learning curve (`Design.curves`): the mean of curve.y at each curve.x, one line
    per condition x age group, as the curve table gives it; returns the chance line drawn."""
    from . import style
    fig, ax = style.figure(figsize=(7, 3.6))
    xs = [float(r[0]) for r in body]
    # the table's columns are "condition age" (the design's between factors, in order)
    groups = [g.rsplit(" ", 1) if " " in g else [g, ""] for g in head[1:]]
    one_age = len({a for _, a in groups}) == 1
    for k, (cond, age) in enumerate(groups):
        ys = [float(r[k + 1]) if r[k + 1] else float("nan") for r in body]
        ax.plot(xs, ys, "-", marker="o", ms=3, color=style.COLOURS[k % len(style.COLOURS)],
                label=style.words(cond) + ("" if one_age else f", {age} months"))
    ax.set_xlabel(style.words(curve.x)); ax.set_ylabel(f"mean {style.words(curve.y)}")
    ax.set_title(f"Learning curve: {style.words(curve.y)} by {style.words(curve.x)}")
    drawn = _chance(ax, chance)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    style.save(fig, path)
    return drawn


def plot_by_age(subjects: pd.DataFrame, measure, path: Path, seed: int = 0,
                chance: float | None = None) -> list[float]:
    """Mean and 95% CI (the measure's own interval) against age, one line per condition,
    the error bars offset so that they do not overlap; N per point in the legend."""
    from . import style
    name = getattr(measure, "name", measure)
    conds = sorted(subjects["condition"].unique())
    ages = sorted(subjects["age_months"].unique())
    gap = min(b - a for a, b in zip(ages, ages[1:])) if len(ages) > 1 else 1.0
    width = min(0.4 * gap, 0.08 * (ages[-1] - ages[0])) if len(ages) > 1 else 0.0
    fig, ax = style.figure(figsize=(9, 4))
    for k, (cond, dx) in enumerate(zip(conds, style.offsets(len(conds), width))):
        g = subjects[subjects["condition"] == cond]
        here = [a for a in ages if (g["age_months"] == a).any()]
        d = [describe(g.loc[g["age_months"] == a, name], measure if not isinstance(measure, str) else None,
                      f"{name}|{cond}|{a}", seed) for a in here]
        ns = sorted({x.n for x in d})
        n_text = f"n = {ns[0]}" if len(ns) == 1 else f"n = {ns[0]}-{ns[-1]}"
        ax.errorbar([a + dx for a in here], [x.mean for x in d],
                    yerr=[[x.mean - x.ci_low if x.n > 1 else 0 for x in d],
                          [x.ci_high - x.mean if x.n > 1 else 0 for x in d]],
                    fmt="o-", ms=4, capsize=3, color=style.COLOURS[k % len(style.COLOURS)],
                    label=f"{style.words(cond)} ({n_text} per age)")
    ax.set_xlabel(style.words("age_months")); ax.set_ylabel(style.words(name))
    ax.set_xticks(ages, [fmt_level(a) for a in ages])
    ax.set_title(f"{style.words(name)} by age: mean and 95% CI")
    drawn = _chance(ax, chance)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    style.save(fig, path)
    return drawn


def plot_development(subjects: pd.DataFrame, path: Path, criterion: float | None = 1.0) -> None:
    """Left: each term's evidence against age (symmetric log scale: linear below 1, so
    that no evidence is drawn at 0, not at an invented floor), with the usable-evidence
    criterion where the gate uses one (gate bayes uses model comparison). Right: the mean
    stage reached, with the range over infants."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from infantsim.records import save_figure
    ages = sorted(subjects["age_months"].unique())
    g = subjects.groupby("age_months")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    for t, mark in zip(TERMS, "osD^"):
        m = g[f"evidence_{t}"].mean().reindex(ages)
        a1.plot(ages, m, marker=mark, label=f"P term: {t}")
    if criterion is not None:        # gate bayes: usable by model comparison, no criterion
        a1.axhline(criterion, color="grey", ls="--", lw=1, label="usable (criterion)")
    a1.set_yscale("symlog", linthresh=1.0); a1.set_ylim(bottom=0.0); a1.set_xlabel("age (months)")
    a1.set_ylabel("evidence (effective observations per free parameter)"); a1.legend(fontsize=7)
    st = g["stage"].agg(["mean", "min", "max"]).reindex(ages).astype(float)
    a2.fill_between(ages, st["min"], st["max"], alpha=0.2, label="range over infants")
    a2.plot(ages, st["mean"], "o-", label="mean stage reached")
    a2.set_ylim(-0.2, 4.2); a2.set_xlabel("age (months)"); a2.set_ylabel("stage reached (0-4)")
    a2.legend(fontsize=7)
    save_figure(fig, path)
