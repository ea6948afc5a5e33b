"""`infantsim replicate object_lift` (Figs. 8 and 9) and `infantsim demo object_lift`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from infantsim.histogram import SparseHistogram  # noqa: E402
from infantsim.analysis import style  # noqa: E402
from infantsim.records import DemoTrial, write_csv, write_gif  # noqa: E402
from infantsim.protocol import subject_seed
from infantsim.threads import single_threaded  # noqa: E402
from infantsim.protocol import Subject  # noqa: E402

from .motions import PUSH_SHOULDER, PUSHES, fk, push_program, shift  # noqa: E402
from .physics import PushScene  # noqa: E402
from .protocol import PARADIGM, run_subject  # noqa: E402

CELL = 0.01            # 1 cm cells, as in Fig. 9
HALF = 0.2             # displacement images span +-20 cm



def push_displacements(n: int, rng: np.random.Generator, p: dict) -> SparseHistogram:
    """P(displacement cell | push) from n physical pushes of each kind (Fig. 9, right)."""
    side = int(round(2 * HALF / CELL))
    hist = SparseHistogram(side * side, alpha=0.0)
    for k, d in enumerate(PUSHES):
        base = push_program(d)
        for _ in range(n):
            prog = shift(np.concatenate([base, base], axis=1), (rng.normal(0, p["human_timing_noise"]),) * 2,
                         (rng.normal(1, 0.05),) * 2)[:, :2]
            hand = np.array([fk(a, b, PUSH_SHOULDER) for a, b in prog])
            dx, dy = PushScene().run(hand)
            ix = min(side - 1, max(0, int((dx + HALF) / CELL)))
            iy = min(side - 1, max(0, int((dy + HALF) / CELL)))
            hist.add(k, iy * side + ix)
    return hist


def run_one(seed: int):
    p = PARADIGM.parameters({}, "frames_differ")
    s = Subject(1, PARADIGM.name, "frames_differ", 18.0, 4,
                subject_seed(seed, "object_lift/replicate", 1), p)
    return p, run_subject(s)


def _fig8(out: Path, robot, res) -> list:
    """Fig. 8: Eq. 9's score per iteration of every action the robot chose (the one it
    picks is the highest at that iteration; filled marks show the choice)."""
    numbers = []
    chosen = list(dict.fromkeys(robot[robot.chosen].sort_values("iteration").action))
    fig, ax = style.figure(figsize=(8, 3.8))
    for k, a in enumerate(chosen):
        r = robot[robot.action == a]
        kind = "two-handed" if r.two_handed.iloc[0] else "one-handed"
        c = style.COLOURS[k % len(style.COLOURS)]
        ax.plot(r.iteration, r.score, "-", color=c, lw=1.2, label=f"action {a} ({kind})")
        pick = r[r.chosen]
        ax.plot(pick.iteration, pick.score, "o", color=c, ms=4)
        for it, sc in zip(r.iteration, r.score):
            numbers.append(("8", f"iteration {it} action {a} log P(goal|a,s) + log P(a|s)", f"{sc:.3f}"))
    sw = res.measures["switch_iteration"]
    if sw == sw:
        ax.axvline(sw, color="k", ls="--", lw=1, label=f"first two-handed choice (iteration {int(sw)})")
    ax.plot([], [], "ko", ms=4, label="chosen at that iteration")
    ax.set_xlabel("robot iteration"); ax.set_ylabel("log P(goal | a, s) + log P(a | s) (Eq. 9)")
    ax.set_title(f"Fig. 8: the {len(chosen)} actions the robot chose, and its switch to two hands")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    style.save(fig, out / "fig8_switch.png")
    return numbers


def _fig9_left(out: Path, robot, top) -> list:
    """Fig. 9, left: prior against forward-model likelihood at the first and last iteration."""
    numbers = []
    last = int(robot.iteration.max())
    fig, axes = style.figure(1, 2, figsize=(7.5, 3.4), sharey=True)
    for ax, it in zip(axes, (1, last)):
        r = robot[(robot.iteration == it) & robot.action.isin(top)].set_index("action").loc[top]
        x = np.arange(len(top))
        ax.bar(x - 0.2, r.prior_loglik, 0.4, color="k", label="prior log P(a|s)")
        ax.bar(x + 0.2, r.forward_loglik, 0.4, color="0.6", label="forward log P(goal|a,s)")
        ax.set_xticks(x, [f"a{a}" + (" (2h)" if th else " (1h)") for a, th in zip(top, r.two_handed)])
        ax.set_title(f"iteration {it}")
        for a, pr, fw in zip(top, r.prior_loglik, r.forward_loglik):
            numbers.append(("9 left", f"iteration {it} action {a} prior / forward", f"{pr:.3f} / {fw:.3f}"))
    axes[0].legend(fontsize=7); axes[0].set_ylabel("log likelihood")
    for ax in axes:
        ax.set_xlabel("action (1h: one-handed, 2h: two-handed)")
    fig.suptitle("Fig. 9, left: prior against forward model, first and last iteration")
    style.save(fig, out / "fig9_left_prior_forward.png")
    return numbers


def _fig9_right(out: Path, res, p: dict, seed: int, quick: bool) -> list:
    """Fig. 9, right: sparse histograms of box displacement per push."""
    numbers = []
    rng = np.random.default_rng(subject_seed(seed, "object_lift/pushes", 1))
    hist = push_displacements(5 if quick else 20, rng, p)
    side = int(round(2 * HALF / CELL))
    fig, axes = style.figure(1, 3, figsize=(10, 3.4))
    vmax = max(hist.probs(k).max() for k in range(len(PUSHES)))
    for k, (ax, d) in enumerate(zip(axes, PUSHES)):
        img = hist.probs(k).reshape(side, side)
        im = ax.imshow(img, cmap="gray_r", origin="lower", vmin=0, vmax=vmax,
                       extent=(-HALF * 100, HALF * 100, -HALF * 100, HALF * 100))
        ax.set_title(f"push {d}"); ax.set_xlabel("dx (cm)")
        cells = hist.seen(k)
        numbers.append(("9 right", f"push {d}: occupied 1 cm cells", str(len(cells))))
        mean = np.mean([[(c % side + 0.5) * CELL - HALF, (c // side + 0.5) * CELL - HALF]
                        for c, n in cells.items() for _ in range(int(n))], axis=0)
        numbers.append(("9 right", f"push {d}: mean displacement (cm)", f"{mean[0] * 100:.1f}, {mean[1] * 100:.1f}"))
    axes[0].set_ylabel("dy (cm)")
    fig.colorbar(im, ax=axes, label="P(box displacement in 1 cm cell | push)", shrink=0.9)
    fig.suptitle("Fig. 9, right: where each push moves the box")
    style.save(fig, out / "fig9_right_pushes.png")
    numbers.append(("9 right", "push classification accuracy", f"{res.measures['push_classification_accuracy']:.3f}"))
    return numbers


def replicate(out: Path, seed: int = 0, quick: bool = False) -> None:
    single_threaded()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    p, res = run_one(seed)
    import pandas as pd
    t = pd.DataFrame(res.trials)
    robot = t[t.phase == "robot"].copy()
    robot["score"] = robot.prior_loglik + robot.forward_loglik
    prior = robot[robot.iteration == 1].sort_values("prior_loglik", ascending=False)
    top = prior.action.tolist()[:2]
    switched = robot[robot.chosen & robot.two_handed].action.tolist()
    if switched and switched[0] not in top:      # also show the action the robot switches to
        top.append(switched[0])
    numbers = [("8", "actions discovered", str(res.measures["actions_discovered"])),
               ("8", "switch iteration", str(res.measures["switch_iteration"])),
               ("8", "robot success, last 20 iterations", f"{res.measures['robot_success_rate']:.2f}")]
    numbers += (_fig8(out, robot, res) + _fig9_left(out, robot, top)
                + _fig9_right(out, res, p, seed, quick))

    write_csv(out / "figures_object_lift.csv", ["figure", "quantity", "value"], numbers)
    for f, q, v in numbers:
        if not q.startswith("iteration"):
            print(f"Fig. {f}  {q}: {v}")
    print(f"wrote {out}/fig8_switch.png fig9_left_prior_forward.png fig9_right_pushes.png figures_object_lift.csv")


def demo(out: Path, seed: int = 0) -> DemoTrial:
    """A GIF of the robot's tries: its first one-handed try, then its two-handed lifts."""
    from PIL import Image
    import cv2
    from .env import render_scene
    from .protocol import make_env, motor_program, new_learner, try_lifts, watch, frames_for
    from infantsim.actions import ActionLibrary
    single_threaded()
    p = PARADIGM.parameters({}, "frames_differ")
    rng = np.random.default_rng(subject_seed(seed, "object_lift/demo", 1))
    env = make_env(p)
    fh, fr = frames_for(env, p)
    learner = new_learner(p, 4)
    lib = ActionLibrary(p["epsilon"], p["hmm_states"], p["normalise"], seed=1,
                        warm_start=p["hmm_warm_start"])
    watch(env, learner, lib, p, fh, rng)
    rows, chosen, success, hands2 = try_lifts(env, learner, lib, p, fr, rng)
    frames = []
    shown = [0] + [i for i, a in enumerate(chosen) if hands2[a]][:2]
    for i in shown:
        prog = motor_program(lib, chosen[i], p["smoothing"])
        env.reset(seed=int(rng.integers(2**31)), options={"learner_start": prog[0]})
        for row in prog[::2]:
            env.step({"learner": row})
            env.step({"learner": row})
            img = render_scene(env.scenes["learner"], env.frames["learner"])
            cv2.putText(img, f"robot try {i + 1}: action {chosen[i] + 1} "
                        f"({'two' if hands2[chosen[i]] else 'one'}-handed)", (4, 14),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
            frames.append(Image.fromarray(img))
    return DemoTrial(write_gif(out, frames, 60,
              caption="Object lift (Shon et al. 2007, section 4.3), condition frames_differ: "
              "the robot's first try (one-handed, learned from watching) fails; after it "
              "switches to a two-handed action the box lifts.",
              legend="Top text: the robot's try and the action it chose. Grey shapes: the two "
              "arms and the box."))
