"""`infantsim replicate gaze_following` (Fig. 7b) and `infantsim demo gaze_following`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from infantsim.perception import PAN_GRID, TILT_GRID, estimate_pose, find_face, pose_likelihood  # noqa: E402
from infantsim.analysis import style  # noqa: E402
from infantsim.records import DemoTrial, write_csv, write_gif  # noqa: E402
from infantsim.protocol import subject_seed  # noqa: E402
from infantsim.stimuli.faces import render_face, sample_face  # noqa: E402



def replicate(out: Path, seed: int = 0, quick: bool = False) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(subject_seed(seed, "gaze_following/replicate", 1))
    f = sample_face(rng, eyes_open=True, gesture="neutral")
    img = render_face(f, rng)
    face = find_face(img)
    L = pose_likelihood(img, face, sigma_px=2.0)
    pan, tilt = estimate_pose(L)
    fig, axes = style.figure(1, 2, figsize=(10, 3.8), gridspec_kw={"width_ratios": [1, 1.8]})
    axes[0].imshow(img[..., ::-1])
    axes[0].set_title("the face (c)"); axes[0].axis("off")
    im = axes[1].imshow(L, origin="lower", cmap="viridis", aspect="auto",
                        extent=(PAN_GRID[0], PAN_GRID[-1], TILT_GRID[0], TILT_GRID[-1]))
    fig.colorbar(im, ax=axes[1], label="likelihood (relative)")
    axes[1].plot(f.pan, f.tilt, "o", ms=14, mfc="none", mec="white", mew=2.5,
                 label=f"true pose ({f.pan:.1f}, {f.tilt:.1f})")
    axes[1].plot(pan, tilt, "+", color=style.TRUE, ms=14, mew=2,
                 label=f"peak, the estimate ({pan:.1f}, {tilt:.1f})")
    axes[1].set_xlabel("pan (degrees)"); axes[1].set_ylabel("tilt (degrees)")
    axes[1].set_title("Fig. 7b: likelihood over head pan and tilt")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.25, 1.0), frameon=False)
    style.save(fig, out / "fig7b_pose_likelihood.png")
    rows = [("7b", "true pan, tilt", f"{f.pan:.2f}, {f.tilt:.2f}"),
            ("7b", "peak pan, tilt", f"{pan:.2f}, {tilt:.2f}"),
            ("7b", "error (degrees, larger of pan and tilt)", f"{max(abs(pan - f.pan), abs(tilt - f.tilt)):.2f}")]
    write_csv(out / "figures_gaze_following.csv", ["figure", "quantity", "value"], rows)
    for r in rows:
        print(f"Fig. {r[0]}  {r[1]}: {r[2]}")
    print(f"wrote {out}/fig7b_pose_likelihood.png figures_gaze_following.csv")


def demo(out: Path, seed: int = 0) -> DemoTrial:
    """A GIF: trials of one 18-month-old who has lived the experience schedule, with the
    eyes open, closed, under a blindfold and under a headband, with its first looks;
    returned with its P(follow) in each of them, as of each frame."""
    import cv2
    from PIL import Image

    from infantsim.histogram import SparseHistogram
    from infantsim.perception import acuity_sigma_px

    from .env import GazeFollowingEnv
    from .protocol import N_FEATURES, N_WHERE, PARADIGM, live, new_learner, perceive_and_look
    rng = np.random.default_rng(seed)
    p = {k: v.default for k, v in PARADIGM.settings.items()}
    learner = new_learner(p, None)
    where = SparseHistogram(N_WHERE) if p["geometry"] == "learned" else None
    live(p, 18.0, learner, rng, where)
    env = GazeFollowingEnv(render_mode="rgb_array")
    prior = SparseHistogram(N_FEATURES, alpha=1.0)
    kinds = [(True, "none"), (False, "none"), (True, "blindfold"), (True, "headband")]
    labels = ("eyes open", "eyes closed", "blindfold", "headband")
    frames, belief, now = [], [], [None] * len(kinds)
    for k, (eyes, occ) in enumerate(kinds * 2):
        env.reset(seed=int(rng.integers(2**31)), options={"eyes_open": eyes, "occluder": occ})
        target = int(rng.integers(env.n_objects))
        obs, *_ = env.step({"instructor": target})
        look, latency, cue, w, _, objs = perceive_and_look(obs["learner"], learner, prior,
                                                           acuity_sigma_px(18.0), rng, p, where)
        order = np.argsort([o.x for o in env.objects])
        if look >= 0:
            env.step({"learner": int(order[look])})
        img = env.render().copy()
        t = env.objects[target]
        cv2.drawMarker(img, (t.x, t.y - t.size - 12), (220, 40, 40), cv2.MARKER_TRIANGLE_DOWN, 14, 2)
        seen = ("no shift" if look < 0 else
                ("target" if order[look] == target else "distractor")
                + (f" after {latency:.1f} s" if np.isfinite(latency) else ""))
        cap = f"eyes seen {cue}, P(follow) {w:.2f}: {seen}"
        cv2.putText(img, cap, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1)
        frames += [Image.fromarray(img)] * 4
        now[k % len(kinds)] = float(w)
        belief += [tuple(now)] * 4
    shown = write_gif(out, frames, 300,
              caption="Gaze following (Brooks & Meltzoff 2002, 2005): one 18-month-old who has "
              "lived 18 months of the experience schedule watches the adult turn to a target "
              "with her eyes open, closed, under a blindfold and under a headband.",
              legend="Red triangle: the object she turned to (the target). Green ring: the "
              "infant's first look (none: no shift within the response window). Top text: the "
              "eyes as the infant read them from the image, its P(she acts on what she turned "
              "to), and whether (and how soon) it looked at the target.")
    return DemoTrial(shown, "P(follow): the expected share of first looks that follow her "
                     "turn, per condition (its latest trial)", labels, tuple(belief))
