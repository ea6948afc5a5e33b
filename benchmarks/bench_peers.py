"""infantsim against its peers, side by side in one run; every comparison is a ratio.

1. Intent inference: the paper's greedy learner (per-step Eq. 8) against Bayesian inverse
   planning (Baker, Saxe & Tenenbaum 2009, M1 and M2) on the same watched trajectories:
   accuracy, and time per observed step. Inverse planning's one-off planning (value
   iteration for every goal) is included, spread over the steps it watches in that maze:
   `--trajectories` (default 10, one subject's intent phase). The greedy learner's time is
   its inference from models it has already learned by watching (its learning time is
   reported too). The paper maze, then random perfect mazes of 10x10 to 100x100.
2. Maze env steps per second against Minigrid's MiniGrid-Empty-16x16-v0 (random actions,
   reset at episode end). minigrid is only needed here: pip install minigrid.
3. Batches through the real command line: a 1,000-subject maze batch with 1 and 2 local
   workers and on a Dask LocalCluster of 2; peak memory for 1,000 and 10,000 subjects.

    python benchmarks/bench_peers.py [--quick] [--json peers.json]
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from infantsim.protocol import subject_seed
from infantsim.stages import Stage
from infantsim.paradigms.maze_world.dynamics import ShortestPathInstructor, inverse_planner
from infantsim.paradigms.maze_world.env import MazeWorldEnv
from infantsim.paradigms.maze_world.protocol import (PARADIGM, babble, instructor_run, make_learner,
                                           train)
from infantsim.stimuli.mazes import random_maze
from targets import best_of, print_targets, timed

SIZES = (10, 20, 50, 100)


# ---- 1. intent inference ------------------------------------------------------------
def _watch(env, instructor, p, rng, n):
    out = []
    for _ in range(n):
        g = int(rng.choice(len(p["goal_prior"]), p=p["goal_prior"]))
        (states, actions), _ = instructor_run(env, instructor, g, rng)
        out.append((states, actions, g))
    return out


def compare(learner, layout, p, tests, learn_seconds: float, repeats: int = 3) -> dict:
    """Both observers on the same trajectories: accuracy (MAP goal = true goal, per step)
    and seconds, the best of `repeats` (planning: one run when it takes over 2 s). Each
    greedy repeat starts from a fresh copy of the learner, so the one-off freeze of its
    histograms for vectorised reads is timed every time."""
    steps = sum(len(a) for _, a, _ in tests)
    t_greedy = t_plan = t_m1 = float("inf")
    for r in range(repeats):
        fresh = copy.deepcopy(learner)
        t0 = time.perf_counter()
        greedy = [fresh.intent_trajectory(s, a) for s, a, _ in tests]
        t_greedy = min(t_greedy, time.perf_counter() - t0)
        if r == 0 or t_plan < 2.0:
            t0 = time.perf_counter()
            bip = inverse_planner(layout, p["p_success"], goal_prior=p["goal_prior"])
            t_plan = min(t_plan, time.perf_counter() - t0)
        t0 = time.perf_counter()
        m1 = [bip.posteriors(s, a, "M1") for s, a, _ in tests]
        t_m1 = min(t_m1, time.perf_counter() - t0)
    m2 = [bip.posteriors(s, a, "M2") for s, a, _ in tests]

    def acc(posts):
        return float(sum(int((x.argmax(1) == g).sum()) for x, (_, _, g) in zip(posts, tests)) / steps)
    return {"n_states": layout.n_states, "steps": steps, "greedy_accuracy": acc(greedy),
            "bip_m1_accuracy": acc(m1), "bip_m2_accuracy": acc(m2),
            "greedy_us_per_step": t_greedy / steps * 1e6,
            "greedy_learning_ms": learn_seconds * 1e3,
            "bip_planning_ms": t_plan * 1e3,
            "bip_us_per_step": (t_plan + t_m1) / steps * 1e6}


def paper_maze(subjects: int, trajectories: int) -> list[dict]:
    """The shipped paper maze, trained as the protocol trains a subject (3/4/3 demos)."""
    p = PARADIGM.parameters({}, "standard")
    rows = []
    for k in range(subjects):
        rng = np.random.default_rng(subject_seed(0, "bench/peers/paper", k))
        t0 = time.perf_counter()
        learner, env, instructor, _ = train(p, Stage.INFERRING_INTENT, rng)
        learn = time.perf_counter() - t0
        rows.append(compare(learner, env.layout, p, _watch(env, instructor, p, rng,
                                                          trajectories), learn))
    return rows


def random_mazes(size: int, mazes: int, trajectories: int, demos: int = 50) -> list[dict]:
    """Random perfect mazes with 3 goals; the learner babbles, then watches `demos`
    trajectories (Fig. 5a's 50), then both observers read `trajectories` new ones."""
    p = PARADIGM.parameters({}, "standard")
    rows = []
    for m in range(mazes):
        rng = np.random.default_rng(subject_seed(0, f"bench/peers/{size}", m))
        layout = random_maze(size, size, 3, rng)
        env = MazeWorldEnv(layout, p["p_success"], max_cycles=40 * layout.n_states)
        instructor = ShortestPathInstructor(layout, p["epsilon"])
        learner = make_learner(layout, Stage.INFERRING_INTENT, p)
        babble(learner, layout, p, rng)
        watched = _watch(env, instructor, p, rng, demos)
        t0 = time.perf_counter()
        for states, actions, g in watched:
            learner.watch(states, actions, g)
            learner.observe_goal(g)
        learn = time.perf_counter() - t0
        rows.append(compare(learner, layout, p, _watch(env, instructor, p, rng, trajectories),
                            learn))
    return rows


def summarise(rows: list[dict]) -> dict:
    out = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    ratios = [r["bip_us_per_step"] / r["greedy_us_per_step"] for r in rows]
    out.update(mazes=len(rows), speed_ratio_median=float(np.median(ratios)),
               speed_ratio_min=float(np.min(ratios)),
               speed_ratio_pooled=out["bip_us_per_step"] / out["greedy_us_per_step"])
    return out


# ---- 2. env steps per second ----------------------------------------------------------
def maze_env_sps(steps: int) -> float:
    env = MazeWorldEnv("paper", max_cycles=10**9)
    acts = np.random.default_rng(0).integers(0, 5, (steps, 2)).tolist()

    def run():
        env.reset(seed=0)
        for a, b in acts:
            if not env.agents:
                env.reset()
            env.step({"instructor": a, "learner": b})
    return steps / best_of(run, 3)


def minigrid_sps(steps: int) -> float | None:
    try:
        import gymnasium as gym
        import minigrid  # noqa: F401  (registers the MiniGrid envs)
    except ImportError:
        return None
    env = gym.make("MiniGrid-Empty-16x16-v0")
    acts = np.random.default_rng(0).integers(0, 3, steps).tolist()   # left, right, forward

    def run():
        env.reset(seed=0)
        for a in acts:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
    return steps / best_of(run, 3)


# ---- 3. batches through the command line -------------------------------------------
WRAPPER = """import resource, subprocess, sys
r = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
print(r.returncode, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)"""


def batch(n: int, out: Path, extra: list[str]) -> dict:
    """One `infantsim run maze_world` of n subjects: wall seconds, the largest process's
    peak RSS, and the peak total RSS of the process tree (sampled, if psutil is there)."""
    cmd = [sys.executable, "-m", "infantsim.lab.cli", "run", "maze_world", "--condition",
           "standard", "--age", "18", "--subjects", str(n), "--seed", "0", "--no-progress",
           "--out", str(out), *extra]
    proc = subprocess.Popen([sys.executable, "-c", WRAPPER, *cmd], stdout=subprocess.PIPE,
                            text=True)
    peak_tree = [0]

    def sample():
        try:
            import psutil
        except ImportError:
            return
        try:
            root = psutil.Process(proc.pid)
            while proc.poll() is None:
                tree = [root] + root.children(recursive=True)
                total = 0
                for q in tree:
                    try:
                        total += q.memory_info().rss
                    except psutil.Error:
                        pass
                peak_tree[0] = max(peak_tree[0], total)
                time.sleep(0.2)
        except psutil.Error:
            pass
    t = time.perf_counter()
    watcher = threading.Thread(target=sample, daemon=True)
    watcher.start()
    stdout, _ = proc.communicate()
    seconds = time.perf_counter() - t
    watcher.join(timeout=1)
    status, maxrss_kib = (int(x) for x in stdout.split())
    if status != 0:
        raise SystemExit(f"benchmark batch failed: {' '.join(cmd)}")
    return {"subjects": n, "seconds": seconds, "subjects_per_second": n / seconds,
            "peak_process_mib": maxrss_kib / 1024,
            "peak_tree_mib": peak_tree[0] / 2**20 if peak_tree[0] else None}


def compute_scaling(n: int = 200) -> float:
    """The machine's own ceiling: the same maze subjects computed in 1 process and in a
    pool of 2, with no records, files or start-up (run_chunk only)."""
    from concurrent.futures import ProcessPoolExecutor

    from infantsim.lab.runner import plan, run_chunk
    subjects = plan(PARADIGM, n, 0, ages=[18])
    jobs = [subjects[i:i + 10] for i in range(0, n, 10)]
    with ProcessPoolExecutor(1) as one, ProcessPoolExecutor(2) as two:
        list(one.map(run_chunk, jobs[:1]))                # warm: imports, caches
        list(two.map(run_chunk, jobs[:2]))
        t1 = timed(lambda: list(one.map(run_chunk, jobs)))
        t2 = timed(lambda: list(two.map(run_chunk, jobs)))
    return t1 / t2


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true",
                    help="small sizes and batches (a smoke test; the targets need the full run)")
    ap.add_argument("--mazes", type=int, default=5, help="random mazes per size (default 5)")
    ap.add_argument("--trajectories", type=int, default=10,
                    help="watched trajectories per maze (default 10)")
    ap.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    ap.add_argument("--skip-batches", action="store_true", help="only parts 1 and 2")
    ap.add_argument("--repeats", type=int, default=3,
                    help="interleaved repeats of each 1,000-subject batch (default 3)")
    args = ap.parse_args(argv)
    sizes = (10, 20) if args.quick else SIZES
    mazes = 2 if args.quick else args.mazes
    n_small, n_large = (100, 400) if args.quick else (1000, 10_000)

    print("1. intent inference, the paper's greedy learner against inverse planning (BST 2009)")
    intent = {"paper": summarise(paper_maze(2 if args.quick else 5, args.trajectories))}
    for size in sizes:
        intent[f"{size}x{size}"] = summarise(random_mazes(size, mazes, args.trajectories))
    head = (f"{'maze':>8} {'states':>6} {'steps':>6} {'greedy':>7} {'BIP M1':>7} {'BIP M2':>7}"
            f" {'greedy us':>10} {'learn ms':>9} {'plan ms':>9} {'BIP us':>9} {'ratio':>7}")
    print(head)
    for name, r in intent.items():
        print(f"{name:>8} {r['n_states']:>6.0f} {r['steps']:>6.0f} {r['greedy_accuracy']:>7.3f}"
              f" {r['bip_m1_accuracy']:>7.3f} {r['bip_m2_accuracy']:>7.3f}"
              f" {r['greedy_us_per_step']:>10.2f} {r['greedy_learning_ms']:>9.1f}"
              f" {r['bip_planning_ms']:>9.1f} {r['bip_us_per_step']:>9.1f}"
              f" {r['speed_ratio_median']:>6.0f}x")
    print("   (accuracy: steps whose most probable goal is the true one; us: per observed "
          "step; BIP us includes planning; ratio: BIP / greedy time, median over mazes)\n")

    print("2. env steps per second (random actions)")
    ours = maze_env_sps(20_000 if args.quick else 100_000)
    theirs = minigrid_sps(20_000 if args.quick else 100_000)
    print(f"   infantsim/maze_world-v0 (PettingZoo parallel, 2 agents): {ours:,.0f}")
    print(f"   MiniGrid-Empty-16x16-v0 (gymnasium): "
          f"{'not installed (pip install minigrid)' if theirs is None else f'{theirs:,.0f}'}\n")

    batches = {}
    if not args.skip_batches:
        print(f"3. maze batches through `infantsim run` ({n_small:,} and {n_large:,} subjects)")
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            runs = {"local_1": (n_small, ["--workers", "1"]),
                    "local_2": (n_small, ["--workers", "2"]),
                    "dask_2": (n_small, ["--workers", "2", "--backend", "dask"])}
            # interleaved repeats, the fastest kept: this machine's neighbours are noisy
            ceilings, seconds = [], {k: [] for k in runs}
            for r in range(args.repeats):
                ceilings.append(compute_scaling(50 if args.quick else 200))
                for label, (n, extra) in runs.items():
                    out = tmp / f"{label}-{r}"
                    b = batch(n, out, extra)
                    seconds[label].append(b["seconds"])
                    if label not in batches or b["seconds"] < batches[label]["seconds"]:
                        batches[label] = b
            batches["local_2_large"] = batch(n_large, tmp / "large", ["--workers", "2"])
            for label, b in batches.items():
                tree = "" if b["peak_tree_mib"] is None else f", tree {b['peak_tree_mib']:.0f} MiB"
                print(f"   {label:<14} {b['subjects']:>6} subjects {b['seconds']:>7.1f} s "
                      f"({b['subjects_per_second']:.0f}/s), peak process "
                      f"{b['peak_process_mib']:.0f} MiB{tree}")
            print(f"   ({n_small:,}-subject batches: the fastest of {args.repeats} interleaved runs; "
                  "all runs, s: " + "; ".join(f"{k} " + ", ".join(f"{x:.1f}" for x in v)
                                             for k, v in seconds.items()) + ")")
            print("   the machine's own 2-process compute scaling (no I/O), each repeat: "
                  + ", ".join(f"{c:.2f}" for c in ceilings))
            same = all((tmp / f"{k}-{r}" / "maze_world/subjects.csv").read_bytes()
                       == (tmp / "local_1-0/maze_world/subjects.csv").read_bytes()
                       for k in runs for r in range(args.repeats))
            print(f"   subjects.csv byte-identical across every local 1, local 2 and dask run: {same}\n")
        batches["identical"] = same
        batches["all_seconds"] = seconds
        batches["compute_scaling"] = ceilings

    rows = []
    at50 = intent.get("50x50")
    if at50:
        rows.append(("greedy vs BIP time per step at 50x50, x", f"{at50['speed_ratio_median']:.0f}",
                     ">= 100", at50["speed_ratio_median"] >= 100))
    pm = intent["paper"]
    gap = pm["bip_m1_accuracy"] - pm["greedy_accuracy"]
    rows.append(("paper maze: BIP M1 - greedy accuracy", f"{gap:+.3f}", "<= 0.1", gap <= 0.1))
    rows.append(("maze env / Minigrid steps per second",
                 "n/a" if theirs is None else f"{ours / theirs:.2f}", ">= 1",
                 None if theirs is None else ours >= theirs))
    if batches:
        sp = batches["local_1"]["seconds"] / batches["local_2"]["seconds"]
        ov = batches["dask_2"]["seconds"] / batches["local_2"]["seconds"] - 1
        mem = batches["local_2_large"]["peak_process_mib"] / batches["local_2"]["peak_process_mib"]
        rows += [("2 workers / 1 worker speed-up", f"{sp:.2f}", ">= 1.7", sp >= 1.7),
                 ("  the machine's compute scaling (median)",
                  f"{np.median(batches['compute_scaling']):.2f}", "", None),
                 ("Dask overhead over the local pool", f"{ov:+.0%}", "<= 20%", ov <= 0.2),
                 (f"peak memory {n_large:,} / {n_small:,} subjects", f"{mem:.2f}", "<= 1.5",
                  mem <= 1.5),
                 ("byte-identical subjects.csv", str(batches["identical"]), "True",
                  batches["identical"])]
        if batches["local_2"]["peak_tree_mib"]:
            tm = batches["local_2_large"]["peak_tree_mib"] / batches["local_2"]["peak_tree_mib"]
            rows.append((f"peak tree memory {n_large:,} / {n_small:,}", f"{tm:.2f}", "<= 1.5",
                         tm <= 1.5))
    status = print_targets(rows)
    if args.json:
        Path(args.json).write_text(json.dumps({
            "intent": intent, "env_steps_per_second": {"infantsim_maze": ours,
                                                       "minigrid_empty_16x16": theirs},
            "batches": batches, "quick": args.quick, "trajectories": args.trajectories,
            "python": sys.version.split()[0], "machine": platform.machine(),
            "cores": len(__import__("os").sched_getaffinity(0))}, indent=2) + "\n")
    return status


if __name__ == "__main__":
    sys.exit(main())


def _g(x: float, digits: int = 3) -> str:
    """A time in the README's style: 3 significant figures, thousands separated."""
    return f"{x:,.0f}" if x >= 1000 else f"{x:.{digits}g}"


def readme_tables(res: dict) -> list[str]:
    """The README's two tables of this benchmark, from its JSON (`--json FILE`):
    tests/test_readme.py checks that the README quotes exactly these."""
    b = res["batches"]
    l1, l2, dk, big = b["local_1"], b["local_2"], b["dask_2"], b["local_2_large"]
    rows = [("1,000-subject maze batch, 1 worker",
             f"{l1['seconds']:.1f} s ({l1['subjects_per_second']:.0f} subjects/s)", ""),
            ("the same, 2 workers", f"{l2['seconds']:.1f} s: **{l1['seconds'] / l2['seconds']:.2f}×** faster",
             "≥ 1.7×"),
            ("the same, Dask LocalCluster of 2",
             f"{dk['seconds']:.1f} s: **+{100 * (dk['seconds'] / l2['seconds'] - 1):.0f}%** over the "
             "local pool", "≤ 20%"),
            (f"{big['subjects']:,} subjects, 2 workers",
             f"{big['seconds']:.0f} s ({big['subjects_per_second']:.0f} subjects/s)", ""),
            ("peak memory, largest process, 10,000 against 1,000",
             f"{big['peak_process_mib']:.0f} / {l2['peak_process_mib']:.0f} MiB: "
             f"**{big['peak_process_mib'] / l2['peak_process_mib']:.2f}×**", "≤ 1.5×"),
            ("peak memory, whole process tree (sampled)",
             f"{big['peak_tree_mib']:.0f} / {l2['peak_tree_mib']:.0f} MiB: "
             f"**{big['peak_tree_mib'] / l2['peak_tree_mib']:.2f}×**", "≤ 1.5×"),
            ("`subjects.csv` of every local-1, local-2 and Dask run",
             "byte-identical" if b["identical"] else "DIFFERENT", "identical")]
    first = "| quantity | measured | target |\n| --- | --- | --- |\n" + "".join(
        f"| {a} | {m} | {t} |\n" for a, m, t in rows)
    head = ("| maze | states | steps watched | greedy accuracy | BIP M1 | BIP M2 | greedy µs/step | "
            "greedy learning, ms | BIP planning, ms | BIP µs/step, planning included | BIP / greedy time |\n"
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n")
    body = ""
    for name, r in res["intent"].items():
        ratio = f"{r['speed_ratio_median']:.0f}×"
        if name == "50x50":
            ratio = f"**{ratio}**"
        body += (f"| {name.replace('x', '×')} | {r['n_states']:,.0f} | {r['steps']:,.0f} | "
                 f"{r['greedy_accuracy']:.3f} | {r['bip_m1_accuracy']:.3f} | {r['bip_m2_accuracy']:.3f} | "
                 f"{r['greedy_us_per_step']:.2f} | {r['greedy_learning_ms']:.1f} | "
                 f"{_g(r['bip_planning_ms'])} | {_g(r['bip_us_per_step'])} | {ratio} |\n")
    return [first, head + body]
