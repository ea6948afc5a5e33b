"""Issue 15's speed targets, each measured as a ratio against a base commit in the same run.

    python benchmarks/bench_speed.py [--base 38249e8] [--json FILE] [--skip-battery]

The base commit is checked out into a temporary git worktree with its own virtual
environment (pip, from the package index); then the base, then this tree:
- the default battery, `infantsim run` on 2 workers (target < 60 s), and how many
  subjects it ran; for this tree also the same battery with every paradigm whose
  default N per cell differs from the base's at the base's N (like for like per cell;
  failed intent and gaze following now take the published studies' N);
- one decision (Eq. 5) plus one intent update (Eq. 8, per-step and accumulated) in the
  paper maze, `bench_maze.decision_and_intent` (target <= 20 µs per step);
- `pettingzoo.test.parallel_api_test` on gaze following, 1,000 cycles (target <= 10 s).
It prints a table and, with --json, writes the numbers.

    python benchmarks/bench_speed.py --per-subject

prints instead, for this tree only, each paradigm's mean time per subject on one core
(24 subjects spread over its default plan) and the battery's CPU-seconds it implies.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parent.parent

DECISION = """
import sys, json
sys.path.insert(0, "benchmarks")
import bench_maze
decision, intent = bench_maze.decision_and_intent(0)
print(json.dumps({"decision_us": decision * 1e6, "intent_us": intent * 1e6}))
"""
DEFAULT_N = """
import json
try:
    from infantsim.lab import registry
except ImportError:                     # an older layout
    from infantsim import registry
print(json.dumps({name: p.default_n for name, p in registry.paradigms().items()}))
"""
# this tree's battery with some paradigms at another default N per cell (the base's)
AT_SIZES = """
import dataclasses, sys
from infantsim.lab import cli, registry
ps = registry.paradigms()
for name, n in %r.items():
    ps[name] = dataclasses.replace(ps[name], default_n=n)
sys.exit(cli.main(sys.argv[1:]))
"""
GAZE = """
import time, pettingzoo
try:
    import infantsim.paradigms
except ImportError:
    import paradigms
from pettingzoo.test import parallel_api_test
env = pettingzoo.make("parallel", "infantsim/gaze_following-v0")
t = time.perf_counter()
parallel_api_test(env, num_cycles=1000)
print(time.perf_counter() - t)
"""


def base_tree(base: str, work: Path) -> tuple[Path, Path]:
    """The base commit's worktree and the python of a venv with it installed."""
    tree = work / "base"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), base],
                   check=True, capture_output=True)
    subprocess.run([sys.executable, "-m", "venv", str(work / "venv")], check=True)
    py = work / "venv" / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "-e", str(tree)], check=True)
    return tree, py


def timed(cmd, cwd) -> tuple[float, str]:
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{r.stderr[-2000:]}")
    return time.perf_counter() - t, r.stdout


def subjects_in(out: Path) -> int:
    return sum(len(pd.read_csv(f)) for f in out.glob("*/subjects.csv"))


def default_sizes(py: Path, tree: Path) -> dict[str, int]:
    """Each paradigm's default N per cell in the tree installed in `py`."""
    return json.loads(timed([str(py), "-c", DEFAULT_N], tree)[1].strip().splitlines()[-1])


def measure(py: Path, tree: Path, out: Path, battery: bool, sizes: dict | None = None) -> dict:
    res = {}
    if battery:
        cli = [str(py.parent / "infantsim"), "run", "--workers", "2", "--no-progress",
               "--out", str(out)]
        res["battery_seconds"], _ = timed(cli, tree)
        res["battery_subjects"] = subjects_in(out)
        if sizes:
            res["battery_at_base_sizes_seconds"], _ = timed(
                [str(py), "-c", AT_SIZES % sizes] + cli[1:-1] + [str(out) + "-sized"], tree)
            res["battery_at_base_sizes_subjects"] = subjects_in(Path(str(out) + "-sized"))
    _, text = timed([str(py), "-c", DECISION], tree)
    res.update(json.loads(text.strip().splitlines()[-1]))
    res["decision_plus_intent_us"] = res["decision_us"] + res["intent_us"]
    _, text = timed([str(py), "-c", GAZE], tree)
    res["gaze_api_1000_seconds"] = float(text.strip().splitlines()[-1])
    return res


TARGETS = {"battery_seconds": ("the default battery, 2 workers", "< 60 s", "s", lambda v: v < 60),
           "decision_plus_intent_us": ("decision + intent update per step, paper maze", "≤ 20 µs",
                                       "µs", lambda v: v <= 20),
           "gaze_api_1000_seconds": ("parallel_api_test, gaze following, 1,000 cycles", "≤ 10 s", "s",
                                     lambda v: v <= 10)}


def per_subject(sample: int = 24) -> list[tuple[str, int, float]]:
    """(paradigm, subjects in its default plan, mean seconds per subject) on one core."""
    from infantsim.lab import registry
    from infantsim.lab.runner import plan, run_one
    from infantsim.threads import single_threaded
    single_threaded()
    rows = []
    for name in registry.paradigms():
        p = registry.get(name)
        subjects = plan(p, p.default_n, 0, None, None, {})
        picked = subjects[::max(1, len(subjects) // sample)]
        run_one(picked[0])                              # imports and caches warm
        t = time.perf_counter()
        for s in picked:
            run_one(s)
        rows.append((name, len(subjects), (time.perf_counter() - t) / len(picked)))
    return rows


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="38249e8")
    ap.add_argument("--json", default=None)
    ap.add_argument("--skip-battery", action="store_true")
    ap.add_argument("--per-subject", action="store_true")
    args = ap.parse_args(argv)
    if args.per_subject:
        rows = per_subject()
        print("| paradigm | subjects | ms per subject | CPU-s |\n| --- | --- | --- | --- |")
        for name, n, sec in rows:
            print(f"| {name} | {n} | {sec * 1e3:.1f} | {sec * n:.1f} |")
        print(f"| all | {sum(n for _, n, _ in rows)} | | {sum(s * n for _, n, s in rows):.1f} |")
        return
    with tempfile.TemporaryDirectory() as d:
        work = Path(d)
        tree, base_py = base_tree(args.base, work)
        try:
            base = measure(base_py, tree, work / "out-base", not args.skip_battery)
            sizes = None
            if not args.skip_battery:       # the like-for-like battery needs the base's N
                ours, theirs = default_sizes(Path(sys.executable), ROOT), default_sizes(base_py, tree)
                sizes = {k: n for k, n in theirs.items() if k in ours and ours[k] != n}
            here = measure(Path(sys.executable), ROOT, work / "out-here", not args.skip_battery,
                           sizes)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           capture_output=True)
    res = {"base": args.base, "base_results": base, "results": here}
    print(readme_tables(res)[0], end="")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")


def readme_tables(res: dict) -> list[str]:
    """The table this benchmark prints, from its JSON (the README quotes it)."""
    base, here = res["base_results"], res["results"]
    out = f"| quantity | {res['base']} | this tree | ratio | target | met |\n| --- | --- | --- | --- | --- | --- |\n"
    for k, (what, target, unit, ok) in TARGETS.items():
        if k in here:
            out += (f"| {what} | {base[k]:.3g} {unit} | {here[k]:.3g} {unit} | "
                    f"{base[k] / here[k]:.2f}× | {target} | {'yes' if ok(here[k]) else 'no'} |\n")
        if k == "battery_seconds" and "battery_subjects" in here and "battery_subjects" in base:
            out += (f"| its subjects | {base['battery_subjects']:,} | {here['battery_subjects']:,} "
                    f"| | | |\n")           # the workloads beside the times
            if "battery_at_base_sizes_seconds" in here:
                v = here["battery_at_base_sizes_seconds"]
                out += (f"| this tree's battery at {res['base']}'s N per cell "
                        f"({here['battery_at_base_sizes_subjects']:,} subjects), 2 workers | "
                        f"{base[k]:.3g} s | {v:.3g} s | {base[k] / v:.2f}× | {target} | "
                        f"{'yes' if ok(v) else 'no'} |\n")
    return [out]


if __name__ == "__main__":
    main()
