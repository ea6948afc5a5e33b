"""`infantsim teach`: a static site for a class, one explorable page per paradigm.

Each page asks for a prediction, runs (from a grid precomputed here, N and seed stated),
plays one infant's trial frame by frame, sets the prediction, the model and the published
infants side by side, pools a class's predictions, and prints the command that gives the
same numbers. Everything the page needs is in the folder (plain SVG and a few lines of
script, no library, nothing fetched): it opens from a USB stick.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import InfantsimError
from ..records import DemoTrial, atomic_write


@dataclass(frozen=True)
class Spec:
    """What a page varies: the key measure, one setting of the schedule (or of the
    paradigm, where it has no schedule) and the ages. Ours, chosen for teaching before any
    page was seen: a factor of 1 is the schedule as declared, 0.25 and 4 a quarter and four
    times the experience."""
    measure: str
    setting: str
    values: tuple
    ages: tuple | None = None
    conditions: tuple | None = None
    question: str = ""
    citation: str = ""


SPECS = {
    "maze_world": Spec(
        "imitation_success", "experience.watched_actions", (0.25, 1, 4), (0, 3, 6, 12, 24), None,
        "Can a learner that has only watched an instructor walk a maze reach her goals itself? "
        "It learns its own body by babbling, the instructor's moves by watching, and picks its "
        "actions by Bayes' rule. How does success grow with what it has watched?",
        "Shon, Storz, Meltzoff & Rao (2007), section 4.1"),
    "body_babbling": Spec(
        "prediction_accuracy", "babbling_steps", (250, 1000, 4000), None, None,
        "An infant's arm moves at random (or tries what it has tried least) and learns what "
        "each motor command does. How well does it then predict its own next posture?",
        "Shon et al. (2007), section 3.1; Meltzoff & Moore (1997)"),
    "object_lift": Spec(
        "robot_success_rate", "demos", (5, 25, 50), None, None,
        "A robot with a weak grip watches a human lift a box, first tries the lift it has seen "
        "most (one hand), and learns from its failures to use two. How often does it then "
        "succeed, and how does that depend on how many lifts it watched?",
        "Shon, Storz, Meltzoff & Rao (2007), section 4.3"),
    "facial_imitation": Spec(
        "matching_contrast", "experience.babbling", (0.25, 1, 4), (0, 0.69, 1.38), None,
        "An adult shows a newborn tongue protrusion, mouth opening, lip protrusion and finger "
        "movement. Does the newborn produce each gesture more after seeing it than after the "
        "others? With a supramodal map at birth (AIM) or one learned by association?",
        "Meltzoff & Moore (1977, 1983)"),
    "gaze_following": Spec(
        "prop_correct", "experience.watched_goals", (0.25, 1, 4), (9, 10, 12, 18), None,
        "An adult turns her head to one of two toys, with her eyes open or closed. Do infants "
        "look where she looks only when she can see? When does that appear?",
        "Brooks & Meltzoff (2002, 2005)"),
    "failed_intent": Spec(
        "target_acts", "experience.watched_actions", (0.25, 1, 4), (12, 18),
        ("demonstration_target", "demonstration_intention", "baseline"),
        "An adult tries to pull a dumbbell apart and fails. An 18-month-old who has never seen "
        "the act succeed is then given the toy. Does the infant do what the adult meant?",
        "Meltzoff (1995)"),
}
# ours, set before any page was seen: the default grid's N per cell keeps `teach` of all six
# under its 5-minute budget on 2 cores (the page states N beside every interval); the quick
# grid is for tests; FRAMES only thins the trial a page steps through (no number shown)
QUICK = {"n": 2, "values": 2, "ages": 2}
DEFAULT_N = 6
FRAMES = 24


def _grid_points(spec: Spec, quick: bool) -> tuple[list, list | None]:
    values = list(spec.values)
    ages = None if spec.ages is None else list(spec.ages)
    if quick:
        values = [values[0], values[len(values) // 2]]
        ages = None if ages is None else ages[:QUICK["ages"]]
    return values, ages


def _num(x: float) -> float | None:
    """A number for the page's JSON (no NaN: a cell without a value is null)."""
    return round(float(x), 4) if x is not None and math.isfinite(x) else None


def command(name: str, spec: Spec, value, ages, conditions, n: int, seed: int) -> str:
    """The `infantsim run` command that gives one slider value's numbers."""
    parts = ["infantsim", "run", name, "--subjects", str(n), "--seed", str(seed)]
    if ages is not None:
        parts += ["--age", *[f"{a:g}" for a in ages]]
    parts += ["--condition", *conditions, "--set", f"{spec.setting}={value:g}",
              "--no-accounts", "--out", f"teach_{name}"]
    return " ".join(parts)


def grid(name: str, spec: Spec, quick: bool, seed: int, workers: int | None, bar=None) -> dict:
    """The simulated infants' mean of the key measure for every condition x age x value,
    each value's batch planned as its `infantsim run` command plans it."""
    from infantsim.analysis.stats import describe

    from . import registry
    from .runner import batch
    p = registry.get(name)
    n = QUICK["n"] if quick else DEFAULT_N
    values, ages = _grid_points(spec, quick)
    conditions = list(spec.conditions or p.default_conditions)
    measure = next(m for m in p.design.measures if m.name == spec.measure)
    cells = []
    for v in values:
        over = {spec.setting: f"{v:g}"}
        subjects, _ = batch(name, n, seed, ages=ages, conditions=conditions, workers=workers, **over)
        for (cond, age), g in subjects.groupby(["condition", "age_months"], sort=True):
            # the report's key, so that the interval is the report's for the same command
            d = describe(g[spec.measure], measure, f"{spec.measure}|{cond}|{age}", seed)
            cells.append({"value": v, "condition": cond, "age": float(age), "n": d.n,
                          "mean": _num(d.mean), "low": _num(d.ci_low), "high": _num(d.ci_high),
                          "published": published(p, measure, cond, float(age),
                                                 p.parameters(over, cond))})
        if bar is not None:
            bar.update(1)
    ages_run = sorted({c["age"] for c in cells})
    return {"paradigm": name, "title": p.title, "measure": spec.measure,
            "measure_text": measure.description, "low": measure.bounds({})[0],
            "high": measure.bounds({})[1], "setting": spec.setting, "values": values,
            "ages": ages_run, "conditions": conditions, "n": n, "seed": seed, "cells": cells,
            "question": spec.question, "citation": spec.citation,
            "commands": {f"{v:g}": command(name, spec, v, ages, conditions, n, seed)
                         for v in values}}


def published(p, measure, condition: str, age: float, params: dict) -> list[dict]:
    """The published group means that describe this cell (as the report matches them),
    each with its 95% CI where the source gives what it takes (`published_ci`)."""
    from infantsim.analysis.stats import published_ci
    out = []
    for pub in p.design.published:
        if pub.measure != measure.name or pub.scale != "M" or \
                not isinstance(pub.value, (int, float)) or not pub.applies(condition, age, params):
            continue
        ci = published_ci(pub.value, pub.n, pub.sd, pub.ci, measure.kind, measure.bounds(params))
        out.append({"value": pub.value, "low": None if ci is None else _num(ci[0]),
                    "high": None if ci is None else _num(ci[1]), "n": pub.n,
                    "source": pub.source, "status": pub.status})
    return out


def trial(name: str, seed: int) -> dict:
    """One infant's trial from the paradigm's demo (the GIF renderer): up to FRAMES frames
    as PNG data URIs, held frames dropped, each with its index `at` in the whole trial; and
    the learner's belief at every frame of the trial (None where the demo records none)."""
    import numpy as np

    from . import registry
    p = registry.get(name)
    if p.demo is None:
        return {"frames": [], "at": [], "belief": None}
    with tempfile.TemporaryDirectory() as d:
        shown = p.hook("demo")(Path(d) / "demo.gif", seed=seed)
    if not isinstance(shown, DemoTrial) or (shown.belief and len(shown.belief) != len(shown.frames)):
        raise InfantsimError(f"{name}'s demo must return a DemoTrial with one belief per frame "
                             "(infantsim.records.DemoTrial)")
    images = [np.asarray(im.convert("RGB")) for im in shown.frames]
    # a belief with no value yet is none (a toy not yet watched holds its place as None)
    beliefs = [None if b is None or all(x is None for x in b) else b for b in shown.belief] \
        or [None] * len(images)
    # a held frame (same picture, same belief) is one step, not several
    kept = [k for k in range(len(images)) if k == 0 or beliefs[k] != beliefs[k - 1]
            or not np.array_equal(images[k], images[k - 1])]
    m = min(FRAMES, len(kept))             # m frames spread evenly from the first to the last
    picks = sorted({kept[round(i * (len(kept) - 1) / max(1, m - 1))] for i in range(m)})
    belief = None if not shown.labels else {
        "title": shown.title, "labels": list(shown.labels),
        "values": [None if b is None else [_num(x) for x in b] for b in beliefs]}
    return {"frames": [_png(images[k]) for k in picks], "at": picks, "belief": belief}


def _png(rgb) -> str:
    """An RGB frame, at most 640 px a side, as a PNG data URI."""
    from PIL import Image
    frame = Image.fromarray(rgb)
    frame.thumbnail((640, 640))
    buf = io.BytesIO()
    frame.save(buf, "PNG")      # zlib's default level: as small as level 9 for these noisy
                                # frames (within 1%), 8 times faster
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def page(data: dict, shown: dict) -> str:
    """One paradigm's page: the data and the trial inline, the shared script and style beside."""
    frames = shown["frames"]
    blob = json.dumps({**data, **shown}, separators=(",", ":"))
    title = html.escape(data["title"])
    return PAGE.format(title=title, name=data["paradigm"], question=html.escape(data["question"]),
                       citation=html.escape(data["citation"]), data=blob.replace("</", "<\\/"),
                       first=frames[0] if frames else "", measure=html.escape(data["measure_text"]))


def index(datas: list[dict]) -> str:
    items = "\n".join(f'<li><a href="{d["paradigm"]}.html">{html.escape(d["title"])}</a>: '
                      f'{html.escape(d["question"].split("?")[0])}?</li>' for d in datas)
    return INDEX.format(items=items)


def build(names: list[str], out: Path, quick: bool = False, seed: int = 0,
          workers: int | None = None, progress: bool = True) -> list[Path]:
    """Write the site: an index, one page per paradigm, the shared script and style."""
    from .runner import progress_bar
    unknown = [n for n in names if n not in SPECS]
    if unknown:
        raise InfantsimError(f"no teaching page for {unknown[0]}; choose from {', '.join(SPECS)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    total = sum(len(_grid_points(SPECS[n], quick)[0]) for n in names)
    written, datas = [], []
    with progress_bar(total, "teach", progress) as bar:
        for name in names:
            data = grid(name, SPECS[name], quick, seed, workers, bar)
            datas.append(data)
            path = out / f"{name}.html"
            atomic_write(path, page(data, trial(name, seed)).encode())
            written.append(path)
    for fname, text in (("index.html", index(datas)), ("teach.js", SCRIPT), ("teach.css", STYLE)):
        atomic_write(out / fname, text.encode())
        written.append(out / fname)
    return written


def _asset(name: str) -> str:
    """A file of the site's template (infantsim/lab/teach_site/)."""
    return (Path(__file__).with_name("teach_site") / name).read_text(encoding="utf-8")


PAGE, INDEX, SCRIPT, STYLE = (_asset(n) for n in ("page.html", "index.html", "teach.js", "teach.css"))
