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
- each paradigm's seconds per subject on one core over every (n // 24)-th subject of its
  default plan
  (the base's plan in the base, this tree's here: the work per subject is each tree's);
- with --scaling [N ...], failed intent and gaze following at N per cell (10, 40, 160):
  the log-log slope of time on N and the fixed cost.
It prints the tables and, with --json, writes the numbers.

    python benchmarks/bench_speed.py --profile

prints this tree's profile per paradigm: the functions with most own time.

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
import inspect, json, sys
sys.path.insert(0, "benchmarks")
import bench_maze
decision, intent = bench_maze.decision_and_intent(0)
out = {"decision_us": decision * 1e6, "intent_us": intent * 1e6}
if "first_pass" in inspect.signature(bench_maze.decision_and_intent).parameters:
    # this tree keeps numbers between passes: also each pass with them forgotten
    decision, intent = bench_maze.decision_and_intent(0, first_pass=True)
    out.update(decision_first_pass_us=decision * 1e6, intent_first_pass_us=intent * 1e6)
print(json.dumps(out))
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
# each paradigm's mean seconds per subject on one core, over every (len // SAMPLE)-th
# subject of its default plan (SAMPLE to 2 SAMPLE - 1 of them; the first is run once
# beforehand, so that imports and caches are warm, and again in the timing), in either
# tree's layout
PER_SUBJECT = """
import json, sys, time
try:
    from infantsim.lab import registry
    from infantsim.lab.runner import plan, run_one
except ImportError:                     # an older layout
    from infantsim import registry
    from infantsim.runner import plan, run_one
try:
    from infantsim.threads import single_threaded
    single_threaded()
except ImportError:
    pass                                # the environment's thread limits hold
out, settings = {}, %r
for name in registry.paradigms():
    p = registry.get(name)
    if settings and name not in settings:
        continue
    subjects = plan(p, p.default_n, 0, None, None, settings.get(name, {}))
    picked = subjects[::max(1, len(subjects) // %d)]
    run_one(picked[0])
    t = time.perf_counter()
    for s in picked:
        run_one(s)
    out[name] = [len(subjects), (time.perf_counter() - t) / len(picked)]
print(json.dumps(out))
"""
SAMPLE = 24
# this tree's paradigms whose default protocol does more than the base's, under the settings
# each keeps as a named alternative for the base's kind of subject: the maturation account
# with the maze's fixed amounts of the paper, and with failed intent's familiarisation
# before the test (no months of own play)
EARLIER = {"maze_world": {"protocol": "paper", "development": "maturation"},
           "failed_intent": {"protocol": "familiarisation", "development": "maturation"}}
ONE_CORE = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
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


def timed(cmd, cwd, env: dict | None = None) -> tuple[float, str]:
    import os
    t = time.perf_counter()
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True,
                       env=None if env is None else {**os.environ, **env})
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed:\n{r.stderr[-2000:]}")
    return time.perf_counter() - t, r.stdout


def subjects_in(out: Path, accounts: bool = False) -> int:
    """The subjects of a run's paradigms; with `accounts`, also those of the other
    accounts of development it ran beside them (OUT/PARADIGM.accounts/...)."""
    return sum(len(pd.read_csv(f)) for f in out.glob("**/subjects.csv" if accounts else "*/subjects.csv"))


def no_accounts(py: Path, tree: Path) -> list[str]:
    """`--no-accounts` where the tree's `infantsim run` has it (a base without accounts
    runs none)."""
    _, text = timed([str(py.parent / "infantsim"), "run", "--help"], tree)
    return ["--no-accounts"] if "--no-accounts" in text else []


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
        res["battery_simulated"] = subjects_in(out, accounts=True)
        if sizes:
            sized = [str(py), "-c", AT_SIZES % sizes] + cli[1:-1]
            res["battery_at_base_sizes_seconds"], _ = timed(sized + [str(out) + "-sized"], tree)
            res["battery_at_base_sizes_subjects"] = subjects_in(Path(str(out) + "-sized"))
            res["battery_at_base_sizes_simulated"] = subjects_in(Path(str(out) + "-sized"), True)
            if skip := no_accounts(py, tree):        # the base's work: its paradigms' runs only
                res["battery_at_base_sizes_main_seconds"], _ = timed(
                    sized[:3] + ["run", *skip] + sized[4:] + [str(out) + "-main"], tree)
    _, text = timed([str(py), "-c", DECISION], tree)
    res.update(json.loads(text.strip().splitlines()[-1]))
    res["decision_plus_intent_us"] = res["decision_us"] + res["intent_us"]
    if "decision_first_pass_us" in res:
        res["decision_plus_intent_first_pass_us"] = (res["decision_first_pass_us"]
                                                     + res["intent_first_pass_us"])
    _, text = timed([str(py), "-c", GAZE], tree)
    res["gaze_api_1000_seconds"] = float(text.strip().splitlines()[-1])
    _, text = timed([str(py), "-c", PER_SUBJECT % ({}, SAMPLE)], tree, ONE_CORE)
    res["per_subject"] = json.loads(text.strip().splitlines()[-1])
    if tree == ROOT:
        _, text = timed([str(py), "-c", PER_SUBJECT % (EARLIER, SAMPLE)], tree, ONE_CORE)
        res["per_subject_earlier_protocol"] = json.loads(text.strip().splitlines()[-1])
    return res


def scaling(py: Path, tree: Path, out: Path, sizes=(10, 40, 160),
            paradigms=("failed_intent", "gaze_following")) -> dict:
    """Each paradigm's `infantsim run` (2 workers, without the other accounts: the base
    had none) at each N per cell: seconds and subjects, the log-log slope of time on N, and the fixed cost (the intercept of a
    least-squares line of time on subjects)."""
    import numpy as np
    res, skip = {}, no_accounts(py, tree)           # the paradigm's own run in both trees
    for name in paradigms:
        rows = []
        for n in sizes:
            o = out / f"{name}-{n}"
            sec, _ = timed([str(py.parent / "infantsim"), "run", name, "--subjects", str(n),
                            "--workers", "2", "--no-progress", *skip, "--out", str(o)], tree)
            rows.append((n, subjects_in(o), sec))
        n, k, t = (np.array(x, dtype=float) for x in zip(*rows))
        slope = float(np.polyfit(np.log(n), np.log(t), 1)[0])
        per, fixed = (float(v) for v in np.polyfit(k, t, 1))
        res[name] = {"runs": [list(r) for r in rows], "slope": slope, "fixed_seconds": fixed,
                     "seconds_per_subject": per}
    return res


TARGETS = {"battery_seconds": ("the default battery, 2 workers", "< 60 s", "s", lambda v: v < 60),
           "decision_plus_intent_us": ("decision + intent update per step, paper maze", "≤ 10 µs",
                                       "µs", lambda v: v <= 10),
           "gaze_api_1000_seconds": ("parallel_api_test, gaze following, 1,000 cycles", "≤ 10 s", "s",
                                     lambda v: v <= 10)}


def per_subject() -> list[tuple[str, int, float]]:
    """(paradigm, subjects in its default plan, mean seconds per subject) on one core, in
    this tree: the PER_SUBJECT measurement both trees run."""
    _, text = timed([sys.executable, "-c", PER_SUBJECT % ({}, SAMPLE)], ROOT, ONE_CORE)
    return [(name, n, sec) for name, (n, sec) in json.loads(text.strip().splitlines()[-1]).items()]


def profile(top: int = 8, sample: int = 6) -> str:
    """This tree's profile per paradigm: its `top` functions by own time over `sample`
    subjects spread over its default plan (one core), as a markdown table per paradigm."""
    import cProfile
    import io
    import pstats
    from infantsim.lab import registry
    from infantsim.lab.runner import plan, run_one
    from infantsim.threads import single_threaded
    single_threaded()
    out = []
    for name in registry.paradigms():
        p = registry.get(name)
        subjects = plan(p, p.default_n, 0, None, None, {})
        picked = subjects[::max(1, len(subjects) // sample)][:sample]
        run_one(picked[0])
        prof = cProfile.Profile()
        prof.enable()
        for s in picked:
            run_one(s)
        prof.disable()
        st = pstats.Stats(prof, stream=io.StringIO())
        total = sum(v[2] for v in st.stats.values())
        rows = sorted(st.stats.items(), key=lambda kv: -kv[1][2])[:top]
        out.append(f"{name} ({len(picked)} subjects, {total / len(picked) * 1e3:.0f} ms each "
                   "under the profiler)\n\n| function | own time | calls per subject |\n| --- | --- | --- |")
        for (file, line, fn), (_, calls, own, _, _) in rows:
            where = Path(file).name if file != "~" else ""
            out.append(f"| `{where}:{line}({fn})` | {own / total:.0%} | {calls / len(picked):,.0f} |"
                       if where else f"| `{fn}` | {own / total:.0%} | {calls / len(picked):,.0f} |")
        out.append("")
    return "\n".join(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base", default="38249e8")
    ap.add_argument("--json", default=None)
    ap.add_argument("--skip-battery", action="store_true")
    ap.add_argument("--per-subject", action="store_true")
    ap.add_argument("--profile", action="store_true", help="this tree's profile per paradigm")
    ap.add_argument("--scaling", type=int, nargs="*", default=None, metavar="N",
                    help="also time failed intent and gaze following at these N per cell "
                         "(default 10 40 160) in both trees")
    args = ap.parse_args(argv)
    if args.profile:
        print(profile())
        return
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
            if args.scaling is not None:
                n = tuple(args.scaling) or (10, 40, 160)
                base["scaling"] = scaling(base_py, tree, work / "scale-base", n)
                here["scaling"] = scaling(Path(sys.executable), ROOT, work / "scale-here", n)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)],
                           capture_output=True)
    res = {"base": args.base, "base_results": base, "results": here}
    print("\n".join(readme_tables(res)), end="")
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
        if k == "decision_plus_intent_us" and "decision_plus_intent_first_pass_us" in here:
            v = here["decision_plus_intent_first_pass_us"]   # what it keeps between passes unread
            out += (f"| the same, the learner's kept numbers forgotten before each pass | {base[k]:.3g} {unit} | "
                    f"{v:.3g} {unit} | {base[k] / v:.2f}× | (reported) | |\n")
        if k == "battery_seconds" and "battery_subjects" in here and "battery_subjects" in base:
            out += (f"| its subjects | {base['battery_subjects']:,} | {here['battery_subjects']:,}"
                    f"{_with_accounts(here, 'battery')} | | | |\n")   # the workloads beside the times
            if "battery_at_base_sizes_seconds" in here:
                v = here["battery_at_base_sizes_seconds"]
                out += (f"| this tree's battery at {res['base']}'s N per cell "
                        f"({here['battery_at_base_sizes_subjects']:,} subjects"
                        f"{_with_accounts(here, 'battery_at_base_sizes')}), 2 workers | "
                        f"{base[k]:.3g} s | {v:.3g} s | {base[k] / v:.2f}× | {target} | "
                        f"{'yes' if ok(v) else 'no'} |\n")
            if "battery_at_base_sizes_main_seconds" in here:
                v = here["battery_at_base_sizes_main_seconds"]
                out += (f"| the same, its paradigms' runs only (`--no-accounts`: the base's "
                        f"work), 2 workers | {base[k]:.3g} s | {v:.3g} s | {base[k] / v:.2f}× | "
                        f"≥ 3× | {'yes' if base[k] / v >= 3 else 'no'} |\n")
    return [out] + [t for t in (_per_subject_table(res), _scaling_table(res)) if t]


def _with_accounts(res: dict, key: str) -> str:
    """", N simulated with the other accounts", where the run ran any."""
    n, main = res.get(f"{key}_simulated"), res.get(f"{key}_subjects")
    return f"; {n:,} with the other accounts' runs" if n and n != main else ""


def _per_subject_table(res: dict) -> str:
    """Each paradigm's seconds per subject on one core, the base's plan beside this tree's."""
    base, here = res["base_results"].get("per_subject"), res["results"].get("per_subject")
    if not base or not here:
        return ""
    out = (f"| paradigm | {res['base']}: ms per subject (subjects) | this tree: ms per subject "
           "(subjects) | ratio | target | met |\n| --- | --- | --- | --- | --- | --- |\n")
    earlier = res["results"].get("per_subject_earlier_protocol", {})
    for name, (n, sec) in here.items():
        if name in base:
            bn, bsec = base[name]
            out += (f"| {name} | {bsec * 1e3:.0f} ({bn:,}) | {sec * 1e3:.0f} ({n:,}) | "
                    f"{bsec / sec:.2f}× | ≥ 2× | {'yes' if bsec / sec >= 2 else 'no'} |\n")
            if name in earlier:             # the base's kind of subject, beside
                en, esec = earlier[name]
                sets = ", ".join(f"{k}={v}" for k, v in EARLIER[name].items())
                out += (f"| {name}, `{sets}` | {bsec * 1e3:.0f} "
                        f"({bn:,}) | {esec * 1e3:.0f} ({en:,}) | {bsec / esec:.2f}× | (reported) | |\n")
        else:
            out += f"| {name} | (none) | {sec * 1e3:.0f} ({n:,}) | | | |\n"
    return out


def _scaling_table(res: dict) -> str:
    """The battery's time against N per cell, as a log-log slope, with the fixed cost."""
    base, here = res["base_results"].get("scaling"), res["results"].get("scaling")
    if not base or not here:
        return ""
    sizes = [r[0] for r in next(iter(here.values()))["runs"]]
    out = (f"| paradigm | tree | {' | '.join(f'N = {n}' for n in sizes)} | log-log slope | "
           "fixed cost | target |\n| --- | --- |" + " --- |" * len(sizes) + " --- | --- | --- |\n")
    for name in here:
        for label, r in ((res["base"], base.get(name)), ("this tree", here[name])):
            if r is None:
                continue
            cells = " | ".join(f"{t:.1f} s ({k:,.0f})" for _, k, t in r["runs"])
            out += (f"| {name} | {label} | {cells} | {r['slope']:.2f} | {r['fixed_seconds']:.1f} s | "
                    "slope ≤ 1.05, fixed ≤ 5 s |\n")
    return out


if __name__ == "__main__":
    main()
