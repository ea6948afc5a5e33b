"""`infantsim replicate maze_world` (the paper's Figs. 3c, 4a, 4c, 4d, 5a, 5b) and
`infantsim demo maze_world` (an animated subject for teaching)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from infantsim.analysis import style  # noqa: E402
from infantsim.records import DemoTrial, write_csv, write_gif  # noqa: E402
from infantsim.protocol import subject_seed  # noqa: E402
from infantsim.stages import Stage  # noqa: E402
from infantsim.stimuli.mazes import Layout, random_maze  # noqa: E402

from .dynamics import ACTIONS, N_ACTIONS, ShortestPathInstructor, true_kernel  # noqa: E402
from .env import MazeWorldEnv, render_maze  # noqa: E402
from .protocol import (PARADIGM, _argmax, imitate, infer_intent, instructor_run,  # noqa: E402
                       make_learner, train)

EPOCH = 5
TARGET_LENGTH = 45       # "Total length of the trajectory is 45 simulation steps" (Fig. 4b)
SIZES = (5, 10, 15, 20, 25, 50, 100)
QUICK_SIZES = (5, 10, 20)


def _params() -> dict:
    return PARADIGM.parameters({}, "standard")



def epoch_means(post: np.ndarray, epoch: int = EPOCH) -> np.ndarray:
    """Average a (steps x goals) posterior over consecutive epochs of `epoch` steps."""
    n = math.ceil(len(post) / epoch)
    return np.array([post[i * epoch:(i + 1) * epoch].mean(axis=0) for i in range(n)])


def fig4c_trial(seed: int, p: dict | None = None):
    """Train a stage-4 subject, then watch one trajectory to goal 1 of about 45 steps.

    Trajectories are drawn from the subject's generator until one is 40-50 steps long
    (at most 200 draws; otherwise the one closest to 45). Returns everything Fig. 4c needs.
    """
    p = p or _params()
    rng = np.random.default_rng(subject_seed(seed, "maze_world/replicate", 1))
    learner, env, instructor, _ = train(p, Stage.INFERRING_INTENT, rng)
    best = None
    for _ in range(200):
        (states, actions), ok = instructor_run(env, instructor, 0, rng)
        if ok and (best is None or abs(len(actions) - TARGET_LENGTH) < abs(len(best[1]) - TARGET_LENGTH)):
            best = (states, actions)
        if ok and abs(len(actions) - TARGET_LENGTH) <= 5:
            break
    states, actions = best
    per, acc = infer_intent(learner, states, actions, observed=True)
    epochs = epoch_means(per)
    holds = bool((epochs.argmax(axis=1) == 0).all())
    return {"learner": learner, "env": env, "instructor": instructor, "rng": rng,
            "states": states, "actions": actions, "per_step": per, "accumulated": acc,
            "epochs": epochs, "holds": holds}


def fig4c_claim_rate(n_seeds: int = 30, first_seed: int = 0) -> tuple[int, int]:
    """How often goal 1 is the argmax in every epoch, over seeds first_seed.."""
    hits = sum(fig4c_trial(s)["holds"] for s in range(first_seed, first_seed + n_seeds))
    return hits, n_seeds


def _maze_axes(ax, layout: Layout) -> None:
    walls = matplotlib.colors.ListedColormap(["white", style.WALL])
    ax.imshow(~layout.free, cmap=walls, origin="lower", vmin=0, vmax=1,
              extent=(0.5, layout.width + 0.5, 0.5, layout.height + 0.5))
    for i, (x, y) in enumerate(layout.goals):
        ax.add_patch(matplotlib.patches.Ellipse((x, y), 0.9, 0.7, fc="#F0E442", ec="k", zorder=5))
        ax.text(x, y, str(i + 1), ha="center", va="center", fontsize=7, weight="bold", zorder=6)
    ax.plot(*layout.start, "k*", ms=9, label="start")
    ax.set_xticks([1, layout.width]); ax.set_yticks([1, layout.height])
    ax.set_xlabel("x (cells)"); ax.set_ylabel("y (cells)")


def _path(ax, layout: Layout, states, ls, colour, label, offset: float = 0.0) -> None:
    xy = np.array([layout.xy(s) for s in states], dtype=float) + offset
    ax.plot(xy[:, 0], xy[:, 1], ls, color=colour, lw=2, label=label)
    ax.plot(*xy[-1], "o", color=colour, ms=5)


def scaling(sizes=SIZES, mazes: int = 10, trajectories: int = 50, seed: int = 0):
    """Fig. 5a: seconds to learn P(a|s,g), P(s|g), P(g) from 50 trajectories, per maze."""
    rows = []
    p = _params()
    for size in sizes:
        for m in range(mazes):
            rng = np.random.default_rng(subject_seed(seed, f"maze_world/scaling/{size}", m))
            layout = random_maze(size, size, 3, rng)
            env = MazeWorldEnv(layout, p["p_success"], max_cycles=40 * layout.n_states)
            instructor = ShortestPathInstructor(layout, p["epsilon"])
            demos = []
            for _ in range(trajectories):
                g = int(rng.choice(3, p=p["goal_prior"]))
                (states, actions), ok = instructor_run(env, instructor, g, rng)
                demos.append((states, actions, g))
            learner = make_learner(layout, Stage.INFERRING_INTENT, p)
            t0 = time.perf_counter()
            for states, actions, g in demos:
                learner.watch(states, actions, g)
                learner.observe_goal(g)
            rows.append((layout.n_states, time.perf_counter() - t0,
                         sum(len(a) for _, a, _ in demos)))
    return rows


def loglog_slope(rows, lo: int = 100, hi: int = 10_000) -> float:
    """Slope of log(mean seconds) against log(states) for lo <= states <= hi."""
    sizes = sorted({n for n, *_ in rows if lo <= n <= hi})
    means = [np.mean([t for n, t, *_ in rows if n == s]) for s in sizes]
    return float(np.polyfit(np.log(sizes), np.log(means), 1)[0])


def _fig3c(out: Path, learner, p: dict) -> list:
    """Fig. 3c: true and learned kernels; the figure's numbers."""
    numbers = []
    k_true, k_learned = true_kernel(p["p_success"]), learner.forward.kernel()
    fig, axes = style.figure(1, 2, figsize=(7.5, 3.2))
    for ax, k, title in zip(axes, (k_true, k_learned), ("true", "learned (500 babbling steps)")):
        im = ax.imshow(k, cmap="gray", vmin=0, vmax=1)
        ax.set_xticks(range(5), ACTIONS); ax.set_yticks(range(5), ACTIONS)
        ax.set_xlabel("effect (displacement)"); ax.set_ylabel("motor command"); ax.set_title(title)
    fig.colorbar(im, ax=axes, label="P(effect | command)")
    fig.suptitle("Fig. 3c: the forward model's action-outcome kernel")
    style.save(fig, out / "fig3c_kernel.png")
    for a in range(N_ACTIONS):
        for e in range(N_ACTIONS):
            numbers.append(("3c", f"true P({ACTIONS[e]}|{ACTIONS[a]})", f"{k_true[a, e]:.4f}"))
            numbers.append(("3c", f"learned P({ACTIONS[e]}|{ACTIONS[a]})", f"{k_learned[a, e]:.4f}"))
    numbers.append(("3c", "mean absolute error", f"{np.abs(k_true - k_learned).mean():.4f}"))
    return numbers


def _fig4a(out: Path, trial: dict, learner, env, layout) -> list:
    """Fig. 4a: an instructor trajectory beside the observer's imitation; the figure's numbers."""
    numbers = []
    rng = trial["rng"]
    (demo_states, demo_actions), _ = instructor_run(env, trial["instructor"], 0, rng)
    ok, n, path = imitate(learner, env, 0, rng)
    fig, ax = style.figure(figsize=(7.2, 5))
    _maze_axes(ax, layout)
    _path(ax, layout, demo_states, "--", style.INSTRUCTOR, f"instructor ({len(demo_actions)} steps)")
    _path(ax, layout, path, "-", style.LEARNER,
          f"observer ({n} steps, {'reached' if ok else 'did not reach'} goal 1)", offset=0.18)
    ax.plot([], [], "o", color="#F0E442", mec="k", label="goals 1-3 (numbered)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    ax.set_title("Fig. 4a: imitation of a route to goal 1 (brown: walls; dots: where each ended)")
    style.save(fig, out / "fig4a_imitation.png")
    numbers += [("4a", "instructor steps", str(len(demo_actions))), ("4a", "observer steps", str(n)),
                ("4a", "observer reached goal 1", str(ok))]
    return numbers


def _fig4c(out: Path, trial: dict, quick: bool) -> list:
    """Fig. 4c: goal posterior in 5-step epochs; the figure's numbers."""
    numbers = []
    epochs, acc = trial["epochs"], epoch_means(trial["accumulated"])
    fig, axes = style.figure(1, 2, figsize=(9, 3.4), sharey=True)
    for ax, e, title in zip(axes, (epochs, acc), ("per step (Eq. 8, the paper's)",
                                                  "accumulated (our variant)")):
        for g in range(e.shape[1]):
            ax.plot(range(1, len(e) + 1), e[:, g], "o-", label=f"goal {g + 1}")
        ax.set_xlabel(f"epoch ({EPOCH} steps)"); ax.set_title(title)
    axes[0].set_ylabel("P(goal | observed steps)"); axes[0].legend(title="goal")
    fig.suptitle("Fig. 4c: the instructor's goal inferred while she walks to goal 1")
    style.save(fig, out / "fig4c_intent.png")
    numbers.append(("4c", "trajectory steps", str(len(trial["actions"]))))
    for i, row in enumerate(epochs):
        numbers.append(("4c", f"epoch {i + 1} per-step posterior",
                        " ".join(f"{x:.3f}" for x in row)))
    for i, row in enumerate(acc):
        numbers.append(("4c", f"epoch {i + 1} accumulated posterior",
                        " ".join(f"{x:.3f}" for x in row)))
    numbers.append(("4c", "goal 1 argmax in every epoch (this seed)", str(trial["holds"])))
    hits, total = fig4c_claim_rate(10 if quick else 30)
    numbers.append(("4c", f"goal 1 argmax in every epoch (seeds 0-{total - 1})", f"{hits}/{total}"))
    return numbers


def _fig4d(out: Path, learner, layout) -> list:
    """Fig. 4d: prior maps P(a|s, goal 2); the figure's numbers."""
    numbers = []
    fig, axes = style.figure(1, 4, figsize=(13, 3.4))
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad=style.WALL)   # walls
    for a, ax in zip(range(4), axes):
        m = np.zeros((layout.height, layout.width))
        for s in range(layout.n_states):
            x, y = layout.xy(s)
            m[y - 1, x - 1] = learner.policy(s, 1)[a] if layout.free[y - 1, x - 1] else np.nan
        im = ax.imshow(m, cmap=cmap, origin="lower", vmin=0, vmax=1,
                       extent=(0.5, layout.width + 0.5, 0.5, layout.height + 0.5))
        ax.set_title(f"P({ACTIONS[a]} | s, goal 2)"); ax.set_xlabel("x (cells)")
    axes[0].set_ylabel("y (cells)")
    fig.colorbar(im, ax=axes, label="P(action | state, goal 2); brown: wall", shrink=0.9)
    fig.suptitle("Fig. 4d: the learned prior model for goal 2")
    style.save(fig, out / "fig4d_prior.png")
    start = layout.start_state
    numbers.append(("4d", "P(a | start, goal 2) N S E W X",
                    " ".join(f"{x:.3f}" for x in learner.policy(start, 1))))
    return numbers


def _fig5a(out: Path, quick: bool, seed: int) -> list:
    """Fig. 5a: learning time against the number of states; the figure's numbers."""
    numbers = []
    rows = scaling(QUICK_SIZES if quick else SIZES, mazes=3 if quick else 10, seed=seed)
    write_csv(out / "scaling.csv", ["n_states", "seconds"], [(n, f"{t:.6g}") for n, t, _ in rows])
    sizes = sorted({n for n, *_ in rows})
    means = [np.mean([t for n, t, _ in rows if n == s]) for s in sizes]
    sds = [np.std([t for n, t, _ in rows if n == s]) for s in sizes]
    slope = loglog_slope(rows, 100, 10_000)
    slope_all = loglog_slope(rows, 0, 10**9)
    fig, ax = style.figure(figsize=(4.5, 3.5))
    ax.errorbar(sizes, means, yerr=sds, fmt="o-")
    ax.set_xscale("log"); ax.set_yscale("log")
    ax.set_xlabel("number of states"); ax.set_ylabel("learning time (s)")
    ax.set_title(f"Fig. 5a: slope {slope:.2f} (10x10-100x100)")
    style.save(fig, out / "fig5a_scaling.png")
    for s, m_, sd in zip(sizes, means, sds):
        steps = np.mean([k for n, _, k in rows if n == s])
        numbers.append(("5a", f"{s} states: mean seconds (SD)", f"{m_:.6f} ({sd:.6f})"))
        numbers.append(("5a", f"{s} states: mean observed steps in 50 trajectories", f"{steps:.0f}"))
    numbers += [("5a", "log-log slope, 100-10000 states", f"{slope:.3f}"),
                ("5a", "log-log slope, all sizes", f"{slope_all:.3f}"),
                ("5a", "paper's slope (5x5-50x50)", "0.97")]
    return numbers


def _fig5b(out: Path, trial: dict, env, layout, p: dict) -> list:
    """Fig. 5b: entropy of P(a|s, goal 1) after one training trajectory; the figure's numbers."""
    numbers = []
    one = make_learner(layout, Stage.INFERRING_INTENT, p)
    (s1, a1), _ = instructor_run(env, trial["instructor"], 0, trial["rng"])
    one.watch(s1, a1, 0)
    ent = np.full((layout.height, layout.width), np.nan)
    for s in range(layout.n_states):
        x, y = layout.xy(s)
        if layout.free[y - 1, x - 1]:
            ent[y - 1, x - 1] = one.action_entropy(s, 0)
    fig, ax = style.figure(figsize=(6.2, 5))
    im = ax.imshow(ent, cmap=matplotlib.colormaps["viridis"].with_extremes(bad=style.WALL),
                   origin="lower", vmin=0, vmax=math.log(N_ACTIONS),
                   extent=(0.5, layout.width + 0.5, 0.5, layout.height + 0.5))
    fig.colorbar(im, ax=ax, label="entropy of P(a | s, goal 1) (nats)")
    ax.set_xlabel("x (cells)"); ax.set_ylabel("y (cells)")
    ax.set_title("Fig. 5b: criticality after one trajectory\n(dark: low entropy, critical; "
                 "yellow: unvisited; brown: wall)")
    style.save(fig, out / "fig5b_entropy.png")
    visited = sorted(set(s1))
    numbers += [("5b", "states on the training trajectory", str(len(visited))),
                ("5b", "mean entropy on the trajectory (nats)",
                 f"{np.mean([one.action_entropy(s, 0) for s in visited]):.3f}"),
                ("5b", "entropy off the trajectory (nats)", f"{math.log(N_ACTIONS):.3f}")]
    return numbers


def replicate(out: Path, seed: int = 0, quick: bool = False) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    p = _params()
    trial = fig4c_trial(seed, p)
    learner, env, layout = trial["learner"], trial["env"], trial["env"].layout
    numbers = (_fig3c(out, learner, p) + _fig4a(out, trial, learner, env, layout)
               + _fig4c(out, trial, quick) + _fig4d(out, learner, layout)
               + _fig5a(out, quick, seed) + _fig5b(out, trial, env, layout, p))
    write_csv(out / "figures_maze_world.csv", ["figure", "quantity", "value"], numbers)
    for fig_, q, v in numbers:
        if fig_ in ("4c", "5a", "4a") or q == "mean absolute error":
            print(f"Fig. {fig_}  {q}: {v}")
    print(f"wrote {out}/fig3c_kernel.png fig4a_imitation.png fig4c_intent.png fig4d_prior.png "
          "fig5a_scaling.png fig5b_entropy.png figures_maze_world.csv scaling.csv")


# ---- demo ----------------------------------------------------------------------------
def _bars(post, height: int, width: int) -> np.ndarray:
    import cv2
    img = np.full((height, width, 3), 255, dtype=np.uint8)
    k = len(post)
    bw = width // (k + 1)
    for g, v in enumerate(post):
        x0 = (g + 0.5) * bw
        top = int(height - 30 - v * (height - 60))
        cv2.rectangle(img, (int(x0), top), (int(x0 + bw * 0.7), height - 30), (90, 90, 200), -1)
        cv2.putText(img, f"g{g + 1}", (int(x0), height - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (0, 0, 0), 1)
        cv2.putText(img, f"{v:.2f}", (int(x0), max(top - 5, 12)), cv2.FONT_HERSHEY_SIMPLEX, 0.4,
                    (0, 0, 0), 1)
    cv2.putText(img, "P(goal | watched steps)", (5, 15), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1)
    return img


def _frame(layout, positions, trails, caption, post=None) -> np.ndarray:
    import cv2
    maze = render_maze(layout, positions, cell=16, trails=trails, numbers=True)
    h = maze.shape[0]
    side = _bars(post if post is not None else np.full(len(layout.goals), np.nan), h, 200) \
        if post is not None else np.full((h, 200, 3), 255, dtype=np.uint8)
    img = np.concatenate([maze, side], axis=1)
    bar = np.full((24, img.shape[1], 3), 255, dtype=np.uint8)
    cv2.putText(bar, caption, (5, 17), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
    return np.concatenate([bar, img], axis=0)


def demo(out: Path, seed: int = 0) -> DemoTrial:
    """An animated GIF of one subject: a demonstration, its imitation, and intent inference;
    returned with the goal posterior (Eq. 8) at each frame of the inference."""
    p = _params()
    rng = np.random.default_rng(subject_seed(seed, "maze_world/demo", 1))
    learner, env, instructor, _ = train(p, Stage.INFERRING_INTENT, rng)
    layout = env.layout
    frames = []
    (demo_states, _), _ = instructor_run(env, instructor, 0, rng)
    for i in range(len(demo_states)):
        frames.append(_frame(layout, {"instructor": demo_states[i]},
                             {"instructor": demo_states[:i + 1]},
                             "1. the instructor demonstrates a route to goal 1"))
    ok, n, path = imitate(learner, env, 0, rng)
    for i in range(len(path)):
        frames.append(_frame(layout, {"learner": path[i]}, {"learner": path[:i + 1]},
                             f"2. the learner imitates ({'reached' if ok else 'not reached'} in {n} steps)"))
    g = int(rng.choice(len(layout.goals), p=p["goal_prior"]))
    (states, actions), _ = instructor_run(env, instructor, g, rng)
    tracker = learner.intent_tracker()
    post = np.exp(np.array(learner.goal_logprior()))
    post /= post.sum()
    belief = [None] * len(frames) + [tuple(float(x) for x in post)]
    frames.append(_frame(layout, {"instructor": states[0]}, {}, "3. whose goal? (prior)", post))
    for i, (s, a, s2) in enumerate(zip(states[:-1], actions, states[1:])):
        post = tracker.update(s, a, s2)
        guess = _argmax(post, rng) + 1
        frames.append(_frame(layout, {"instructor": s2}, {"instructor": states[:i + 2]},
                             f"3. inferring intent: best guess goal {guess} (true goal {g + 1})", post))
        belief.append(tuple(float(x) for x in post))
    shown = write_gif(
        out, frames, 120,
        caption="Maze world (Shon et al. 2007, Fig. 4), condition standard, the paper's "
        "protocol (stage 4): 1. the instructor walks to goal 1; 2. the learner imitates "
        "the route; 3. the learner infers the goal of a new walk (Eq. 8).",
        legend="Numbered ellipses: goals 1-3. Star: start. Red dot and line: the "
        "instructor and her path. Blue dot and line: the learner and its path. Black "
        "cells: walls. Bars (part 3): P(goal) after each step.")
    return DemoTrial(shown, "P(goal | the walk so far), Eq. 8",
                     tuple(f"goal {k + 1}" for k in range(len(layout.goals))), tuple(belief))
