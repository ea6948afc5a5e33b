"""Perception on freshly rendered faces: head-pose error, eyes-open and gesture accuracy,
and images per second. Prints a table; --json FILE writes the numbers too."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from infantsim.perception import estimate_pose, eyes_open, find_face, pose_likelihood, recognise_gesture
from infantsim.stimuli.faces import render_face, sample_face


def measure(n: int = 500, seed: int = 2026) -> dict:
    """Render n random faces and read them back; failures to find a face count as errors."""
    rng = np.random.default_rng(seed)
    errors, eyes, gestures = [], 0, 0
    t0 = time.perf_counter()
    for _ in range(n):
        f = sample_face(rng)
        img = render_face(f, rng)
        face = find_face(img)
        L = pose_likelihood(img, face) if face is not None else None
        if L is None:
            errors.append(180.0)
            continue
        pan, tilt = estimate_pose(L)
        errors.append(max(abs(pan - f.pan), abs(tilt - f.tilt)))
        eyes += eyes_open(img, face) == f.eyes_open
        gestures += recognise_gesture(img, face) == f.gesture
    dt = time.perf_counter() - t0
    return {"faces": n, "median_pose_error_deg": float(np.median(errors)),
            "p90_pose_error_deg": float(np.percentile(errors, 90)),
            "eyes_open_accuracy": eyes / n, "gesture_accuracy": gestures / n,
            "images_per_second": n / dt}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--faces", type=int, default=500)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args(argv)
    m = measure(args.faces)
    rows = [("median head-pose error (deg)", f"{m['median_pose_error_deg']:.2f}", "<= 5", m["median_pose_error_deg"] <= 5),
            ("90th percentile head-pose error (deg)", f"{m['p90_pose_error_deg']:.2f}", "", None),
            ("eyes-open detection", f"{m['eyes_open_accuracy']:.3f}", ">= 0.95", m["eyes_open_accuracy"] >= 0.95),
            ("gesture recognition", f"{m['gesture_accuracy']:.3f}", ">= 0.95", m["gesture_accuracy"] >= 0.95),
            ("images per second (render + read)", f"{m['images_per_second']:.0f}", "", None)]
    from targets import print_targets
    status = print_targets(rows, f"quantity ({args.faces} fresh faces)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(m, f, indent=2)
    return status


if __name__ == "__main__":
    sys.exit(main())
