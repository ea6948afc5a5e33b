"""The `infantsim` command: list, run, report, replicate, demo.

Bad input prints one line on stderr and exits with status 2; nothing is half-written.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import warnings as _warnings
from pathlib import Path

from . import registry
from ..errors import InfantsimError, InfantsimWarning, Interrupted, os_error_message
from ..stages import DEFAULT_TIMELINE, Timeline


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, exit 2, no usage dump
        raise InfantsimError(f"{message} (see `{self.prog} --help`)")


REPORT_FORMATS = ("md", "csv", "latex", "html", "apa")


def _build() -> argparse.ArgumentParser:
    p = _Parser(prog="infantsim", description="Simulated developmental imitation experiments "
                "(Shon, Storz, Meltzoff & Rao 2007).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, required=True)
    for add in (_add_list, _add_run, _add_init, _add_power, _add_compare, _add_fit, _add_report,
                _add_replicate, _add_stimuli, _add_demo):
        add(sub)
    return p


def _add_list(sub) -> None:
    ls = sub.add_parser("list", help="show every paradigm, or one in full",
                        description="Every paradigm with its conditions, ages and measures; "
                        "with a name, that paradigm's settings with their defaults, ranges "
                        "and meanings. Example: infantsim list gaze_following")
    ls.add_argument("paradigm", nargs="?", metavar="PARADIGM")


def _add_run(sub) -> None:
    r = sub.add_parser("run", help="run a batch of simulated subjects",
                       description="Run simulated subjects (every paradigm by default), print a "
                       "summary and write OUT/report.md. Example: infantsim run gaze_following "
                       "--age 9 12 --subjects 16 --out results")
    r.add_argument("paradigms", nargs="*", metavar="PARADIGM",
                   help="paradigms to run (default: every registered paradigm), or one study "
                   "file (study.toml, see `infantsim init`)")
    r.add_argument("--subjects", type=int, help="subjects per condition x age (default: the paradigm's)")
    r.add_argument("--seed", type=int, default=0, help="run seed (default 0)")
    r.add_argument("--out", default="results", help="output folder (default: results)")
    r.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all cores; with --backend dask, the "
                   "LocalCluster's workers)")
    r.add_argument("--backend", choices=("local", "dask"), default="local",
                   help="local process pool (default) or dask.distributed")
    r.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="with --backend dask: an existing cluster, e.g. tcp://host:8786 "
                   "(default: start a LocalCluster)")
    r.add_argument("--overwrite", action="store_true",
                   help="replace results in --out made with other parameters")
    r.add_argument("--age", type=float, nargs="+", metavar="MONTHS", help="ages in months")
    r.add_argument("--cap", action="append", default=[], metavar="AGE=N",
                   help="at most N subjects per cell at this age (the first N of the plan)")
    r.add_argument("--condition", nargs="+", metavar="C", help="conditions to run")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a paradigm setting; PARADIGM.KEY=VALUE targets one paradigm")
    r.add_argument("--timeline", default=None, metavar="ONSETS",
                   help="stage onsets and end in months, e.g. --timeline=-3,0,9,18,36")
    r.add_argument("--format", choices=REPORT_FORMATS, default="md",
                   help="format of the full report written to OUT/report.EXT (csv: OUT/tables/); "
                   "a short summary is printed")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_init(sub) -> None:
    ini = sub.add_parser("init", help="write a study file to edit and run",
                         description="Write a commented study file with every field and its "
                         "default, or (--from) the study file that repeats a run. Example: "
                         "infantsim init study.toml --paradigm gaze_following")
    ini.add_argument("file", metavar="FILE.toml")
    src = ini.add_mutually_exclusive_group(required=True)
    src.add_argument("--paradigm", metavar="PARADIGM", help="a template for this paradigm")
    src.add_argument("--from", dest="source", metavar="DIR", help="a paradigm's results folder")
    ini.add_argument("--force", action="store_true", help="replace FILE if it exists")


def _add_power(sub) -> None:
    pw = sub.add_parser("power", help="power against N by simulation, for a study's hypotheses",
                        description="Power of each [[hypothesis]] of a study file against the "
                        "infants per cell, with Wilson CIs and the N for 80/90/95%. Example: "
                        "infantsim power study.toml --n 8:64:8 --replications 1000")
    pw.add_argument("file", metavar="STUDY.toml")
    pw.add_argument("--n", default="8:64:8", metavar="LO:HI:STEP", help="N per cell (default 8:64:8)")
    pw.add_argument("--replications", type=int, default=1000, help="simulated studies per N")
    pw.add_argument("--out", default="power", metavar="DIR", help="output folder (default power)")
    pw.add_argument("--fresh", action="store_true",
                    help="new infants for every replication (slow), not draws from one population")
    pw.add_argument("--population", type=int, default=500,
                    help="infants per cell in the pooled population (at least 10 x the largest N)")
    pw.add_argument("--workers", type=int, default=None, help="worker processes")


def _add_compare(sub) -> None:
    cmp_ = sub.add_parser("compare", help="set the simulated infants beside your own infants' data",
                          description="The same descriptives and tests on the simulated and on "
                          "your infants' data, side by side, with their agreement. Example: "
                          "infantsim compare results/gaze_following --data infants.csv")
    cmp_.add_argument("dir", metavar="RESULTS/PARADIGM")
    cmp_.add_argument("--data", required=True, metavar="FILE.csv",
                      help="one row per infant: subject, condition, age_months (or age_days), measures")
    cmp_.add_argument("--map", action="append", default=[], metavar="COLUMN=MEASURE",
                      help="rename an infant column to a measure")
    cmp_.add_argument("--out", default=None, metavar="DIR",
                      help="where the tables and figure go (default RESULTS/PARADIGM/compare)")


def _add_fit(sub) -> None:
    ft = sub.add_parser("fit", help="fit one or two settings of a study to infants' data",
                        description="Fit free settings (e.g. an experience rate) so that the "
                        "simulated cell means match the infants'. Example: infantsim fit "
                        "study.toml --data infants.csv --free experience.watched_actions=0.25:4")
    ft.add_argument("file", metavar="STUDY.toml")
    ft.add_argument("--data", required=True, metavar="FILE.csv")
    ft.add_argument("--free", action="append", default=[], metavar="KEY=LOW:HIGH")
    ft.add_argument("--map", action="append", default=[], metavar="COLUMN=MEASURE")
    ft.add_argument("--grid", type=int, default=9, help="grid points per free setting (default 9)")
    ft.add_argument("--no-recovery", action="store_true", help="skip the parameter-recovery check")
    ft.add_argument("--workers", type=int, default=None)


def _add_report(sub) -> None:
    rep = sub.add_parser("report", help="psychology-style tables of a results folder",
                         description="Tables, tests and published comparisons of a results "
                         "folder. Example: infantsim report results --format apa")
    rep.add_argument("dir", metavar="DIR")
    rep.add_argument("--format", choices=REPORT_FORMATS, default="md",
                     help="md, latex (a document), html (a standalone page, figures embedded), "
                     "apa (APA 7 text), csv (tidy tables, one CSV per table kind, into --out)")
    rep.add_argument("--out", metavar="DIR", default=None,
                     help="with --format csv: the folder for the tables (default DIR/tables)")
    rep.add_argument("--test", choices=("welch", "student"), default="welch",
                     help="two-group t test: Welch's (default) or Student's")
    rep.add_argument("--power", metavar="DIR", default=None,
                     help="with --format apa: a power run's folder, for the power statement")
    rep.add_argument("--correction", choices=("holm", "bonferroni", "fdr_bh", "none"),
                     default="holm", help="correction within each table of tests (default holm)")


def _add_replicate(sub) -> None:
    rp = sub.add_parser("replicate", help="reproduce a paradigm's published figures",
                        description="Reproduce the paper's figures with its protocol. "
                        "Example: infantsim replicate maze_world --out figures")
    rp.add_argument("paradigm", metavar="PARADIGM")
    rp.add_argument("--out", required=True, metavar="DIR")
    rp.add_argument("--seed", type=int, default=0)
    rp.add_argument("--quick", action="store_true", help="fewer mazes and sizes (for tests)")


def _add_stimuli(sub) -> None:
    st = sub.add_parser("stimuli", help="export stimulus sets as PNGs with a CSV of parameters",
                        description="Export stimuli. Example: infantsim stimuli export faces "
                        "--set kind=faces --set n=20")
    st_sub = st.add_subparsers(dest="stimuli_command", parser_class=_Parser, required=True)
    ex = st_sub.add_parser("export", help="write a stimulus set to DIR")
    ex.add_argument("dir", metavar="DIR")
    ex.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="kind=faces|scenes, n, seed, pan, tilt, eyes_open, gesture, radius, n_objects")
    ex.add_argument("--overwrite", action="store_true",
                    help="replace an earlier stimulus set in DIR (a folder with other files is refused)")


def _add_demo(sub) -> None:
    d = sub.add_parser("demo", help="animate one subject for teaching",
                       description="An animated GIF of one simulated subject, captioned. "
                       "Example: infantsim demo maze_world --out maze.gif")
    d.add_argument("paradigm", metavar="PARADIGM")
    d.add_argument("--out", required=True, metavar="FILE.gif")
    d.add_argument("--seed", type=int, default=0)


def _split_sets(items: list[str], names: list[str]) -> dict[str, dict[str, str]]:
    """`--set` items -> {paradigm: {key: text}}; an unknown key is an error."""
    per = {n: {} for n in names}
    for item in items:
        if "=" not in item:
            raise InfantsimError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        targets = names
        # PARADIGM.KEY scopes a key to one paradigm; keys may hold dots themselves
        # (experience.KIND), so a prefix that is no paradigm's name belongs to the key
        pname = key.split(".", 1)[0] if "." in key else None
        if pname is not None and (pname in per or pname in registry.paradigms()):
            key = key.split(".", 1)[1]
            if pname not in per:
                raise InfantsimError(f"--set {pname}.{key}: {pname!r} is not among the paradigms run")
            targets = [pname]
        hit = [n for n in targets if key in registry.get(n).settings]
        if not hit:
            known = sorted({k for n in targets for k in registry.get(n).settings})
            raise InfantsimError(f"unknown --set key {key!r}; known keys: {', '.join(known)}")
        for n in hit:
            per[n][key] = value
    return per


def _show(value) -> str:
    if isinstance(value, (list, tuple)):
        return ",".join(_show(v) for v in value)
    return "(derived)" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


def list_paradigm(p) -> None:
    """One paradigm in full: its conditions and what each manipulates, its measures, and
    every setting with its default, what it accepts and what it means."""
    from ..protocol import accepts
    print(f"{p.name}: {p.title}")
    print(f"  reference:  {p.reference}")
    print(f"  env:        {p.env_id}")
    ages = ", ".join(f"{a:g}" for a in p.default_ages)
    print(f"  ages:       {ages} months (default); N = {p.default_n} per group")
    if p.age_range:
        print(f"              accepted: {p.age_range[0]:g} to {p.age_range[1]:g} months")
    print("  conditions (what each sets):")
    for c, sets in p.conditions.items():
        what = ", ".join(f"{k}={_show(v)}" for k, v in sets.items()) or "the defaults"
        star = " (default)" if c in p.default_conditions else ""
        print(f"    {c}{star}: {what}")
    print("  measures:")
    for m in p.design.measures:
        lo, hi = m.bounds({k: st.default for k, st in p.settings.items()})
        rng = "" if lo is None and hi is None else (
            f", {'' if lo is None else _show(lo)} to {'' if hi is None else _show(hi)}")
        unit = f" ({m.unit})" if m.unit else ""
        print(f"    {m.name} [{m.kind}{rng}]{unit}: {m.description}")
    print("  settings (--set KEY=VALUE; default; accepts; meaning):")
    for k, st in p.settings.items():
        print(f"    {k} = {_show(st.default)}; {accepts(st.parse)}; {st.help}")


def cmd_list(args) -> int:
    if args.paradigm:
        list_paradigm(registry.get(args.paradigm))
        return 0
    for p in registry.paradigms().values():
        print(f"{p.name}: {p.title}")
        print(f"  env:        {p.env_id}")
        print(f"  reference:  {p.reference}")
        print(f"  conditions: {', '.join(p.conditions)} (default: {', '.join(p.default_conditions)})")
        ages = ", ".join(f"{a:g}" for a in p.default_ages)
        if "development" in p.settings:
            stages = "stage measured from experience"
        else:
            word = "stage" if len(p.default_ages) == 1 else "stages"
            stages = word + " " + ", ".join(str(int(DEFAULT_TIMELINE.stage_at(a)))
                                            for a in p.default_ages)
        print(f"  ages:       {ages} months ({stages}); N = {p.default_n} per group")
        print(f"  measures:   {', '.join(p.measures)}")
        print(f"  settings:   {', '.join(p.settings)}")
    return 0


def _caps(items, ages) -> dict[float, int]:
    """--cap AGE=N items: at most N subjects per cell at that age."""
    out = {}
    for item in items or []:
        a, sep, n = item.partition("=")
        try:
            age, cap = float(a), int(n)
        except ValueError:
            raise InfantsimError(f"--cap {item!r}: expected AGE=N, e.g. --cap 9=12") from None
        if not sep or cap < 1:
            raise InfantsimError(f"--cap {item!r}: expected AGE=N with N >= 1")
        if age not in ages:
            raise InfantsimError(f"--cap {item!r}: age {age:g} is not one of the run's ages")
        out[age] = cap
    return out


def _capped(subjects, caps: dict[float, int]):
    """The plan with each capped cell cut to its first N subjects (numbers and seeds kept,
    so a capped run holds the same infants as the uncapped one)."""
    seen, out = {}, []
    for s in subjects:
        key = (s.condition, s.age_months)
        seen[key] = seen.get(key, 0) + 1
        if seen[key] <= caps.get(s.age_months, seen[key]):
            out.append(s)
    return out


def _study_args(args):
    """`infantsim run study.toml`: the arguments of the equivalent command line, with the
    options given beside the file (workers, backend, format, progress, overwrite) kept."""
    from . import study
    s = study.load(Path(args.paradigms[0]))
    new = _build().parse_args(study.to_argv(s))
    for k in ("backend", "scheduler", "format", "no_progress", "overwrite"):
        setattr(new, k, getattr(args, k))
    if args.workers is not None:
        new.workers = args.workers
    new.study_text = s["text"]
    return new


MAX_SUBJECTS = 100_000          # per cell: "hundreds per condition and age" with room to spare


def _check_run_args(args) -> None:
    """Refuse, before any work, what cannot be what was meant."""
    if not str(args.out).strip():
        raise InfantsimError("--out is empty; give a folder, e.g. --out results")
    for flag, values in (("--age", args.age), ("--condition", args.condition),
                         ("paradigm", args.paradigms)):
        seen = set()
        for v in values or []:
            if v in seen:
                shown = f"{v:g}" if isinstance(v, float) else v
                raise InfantsimError(f"{flag} {shown} is given twice; give each once")
            seen.add(v)
    from ..protocol import check_seed
    check_seed(args.seed)
    if args.timeline is not None and not args.timeline.strip():     # not the default, silently
        raise InfantsimError("--timeline is empty; give the stage onsets and end in months, "
                             "e.g. --timeline=-3,0,9,18,36, or leave it out for the default")
    if args.subjects is not None and not 1 <= args.subjects <= MAX_SUBJECTS:
        raise InfantsimError(f"--subjects must be between 1 and {MAX_SUBJECTS:,} per cell, "
                             f"got {args.subjects}")
    from .runner import default_workers
    # a Dask LocalCluster (no --scheduler) runs on this machine too: the same cap
    on_this_machine = args.backend == "local" or args.scheduler is None
    if on_this_machine and args.workers is not None and args.workers > default_workers():
        print(f"infantsim: note: --workers {args.workers} is more than this machine's "
              f"{default_workers()} cores; using {default_workers()}", file=sys.stderr)
        args.workers = default_workers()


def _input_files(subjects) -> dict[str, str]:
    """The SHA-256 of every input file the run's settings name (a path: a layout and its
    sidecar), so that a resume refuses a file that changed in between."""
    from ..records import sha256
    files = {}
    for params in {s.condition: s.params for s in subjects}.values():
        for v in params.values():
            if (isinstance(v, str) and ("/" in v or Path(v).suffix in (".txt", ".json", ".csv"))
                    and Path(v).is_file()):
                for f in (Path(v), Path(v).with_suffix(".json")):
                    if f.is_file():
                        files[str(f)] = sha256(f)
    return dict(sorted(files.items()))


def cmd_run(args) -> int:
    """Plan and check everything first; then run each paradigm's missing subjects into its
    part store, and merge the parts into the paradigm folder."""
    if len(args.paradigms) == 1 and args.paradigms[0].endswith(".toml"):
        args = _study_args(args)
    from ..records import package_versions
    from .parts import check_writable
    from .runner import check_backend, plan
    check_backend(args.workers, args.backend, args.scheduler)
    _check_run_args(args)

    names = args.paradigms or list(registry.paradigms())
    paradigms = [registry.get(n) for n in names]
    timeline = Timeline.parse(args.timeline) if args.timeline else DEFAULT_TIMELINE
    sets = _split_sets(args.set, names)
    check_backend(args.workers, args.backend, args.scheduler)
    out = Path(args.out)
    jobs = []
    for p in paradigms:
        if args.condition:
            bad = [c for c in args.condition if c not in p.conditions]
            if bad:
                raise InfantsimError(f"unknown condition {bad[0]!r} for {p.name}; choose from "
                                     + ", ".join(p.conditions))
        n = p.default_n if args.subjects is None else args.subjects
        subjects = plan(p, n, args.seed, args.age, args.condition, sets[p.name], timeline)
        caps = _caps(args.cap, {s.age_months for s in subjects})
        if caps:
            subjects = _capped(subjects, caps)
        manifest = {
            "paradigm": p.name, "command": ["infantsim"] + sys.argv[1:], "seed": args.seed,
            "subjects_per_group": n,
            **({"caps": {f"{a:g}": c for a, c in sorted(caps.items())}} if caps else {}),
            **({"inputs": inputs} if (inputs := _input_files(subjects)) else {}),
            "conditions": list(dict.fromkeys(s.condition for s in subjects)),
            "ages": list(dict.fromkeys(s.age_months for s in subjects)),
            "timeline": timeline.to_text(), "workers": args.workers, "backend": args.backend,
            "params": {s.condition: dict(s.params) for s in subjects},
            **p.record(), "versions": package_versions(),
            **({"study": args.study_text} if getattr(args, "study_text", None) else {}),
            "infantsim": package_versions()["infantsim"], "python": sys.version.split()[0],
        }
        jobs.append((p, subjects, manifest))
    check_writable(out)
    from .lock import FolderLock
    with FolderLock(out, "infantsim " + " ".join(sys.argv[1:])):
        return _run_jobs(args, out, jobs)


def _run_jobs(args, out: Path, jobs) -> int:
    from .parts import PartStore, key_difference, run_key
    for p, _, manifest in jobs:             # refuse a folder holding another run, up front
        if args.overwrite:
            continue
        store, key = PartStore(out, p.name), run_key(manifest)
        old = store.key()
        where = store.folder
        if old is None and (out / p.name / "manifest.json").exists():
            old, where = _stored_run(out / p.name), out / p.name
        diff = None if old is None else key_difference(old, key)
        if diff is not None:
            raise InfantsimError(f"{where} holds a run with {diff}; use another --out, or add "
                                 "--overwrite to replace it")
    runs = []
    try:
        for p, subjects, manifest in jobs:
            runs.append(_Run.start(args, out, p, subjects, manifest))
    except BaseException:
        for run in runs:            # a later paradigm failed before any work: leave no parts
            if run.fresh:
                run.store.remove()
        raise
    _write_report(out, args.format, _run_all(args, runs))
    return 0


def _stored_run(folder: Path) -> dict:
    import json
    from .parts import run_key
    try:
        return run_key(json.loads((folder / "manifest.json").read_text()))
    except (OSError, ValueError, AttributeError):
        return {}


@contextlib.contextmanager
def _stopped_by_signals():
    """Ctrl-C and SIGTERM raise KeyboardInterrupt here, so that the work stops cleanly
    (also when started in the background, where a shell leaves SIGINT ignored)."""
    def stop(signum, frame):
        raise KeyboardInterrupt
    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class _Run:
    """One paradigm of a run: its part store, the subjects still to run, and whether its
    folder is written."""

    def __init__(self, p, out: Path, subjects, manifest, todo, store, fresh: bool = False):
        self.p, self.out, self.subjects, self.manifest = p, out, subjects, manifest
        self.todo, self.store, self.missing = todo, store, len(todo)
        self.fresh = fresh                  # whether this run made its part store
        self.by_number = {s.subject: s for s in todo}
        self.final = out / p.name

    @classmethod
    def start(cls, args, out: Path, p, subjects, manifest) -> _Run:
        from .parts import PartStore, run_key
        store, final = PartStore(out, p.name), out / p.name
        if args.overwrite:
            store.remove()
        elif store.key() is None and (final / "manifest.json").exists():
            print(f"{p.name}: all {len(subjects)} subjects are already in {final}; nothing to run",
                  file=sys.stderr)
            return cls(p, out, subjects, manifest, [], None)
        fresh = not store.folder.exists()
        store.prepare(run_key(manifest))
        done, damaged = store.finished(subjects)
        if damaged:
            print(f"{p.name}: {damaged} part file(s) were truncated or corrupt; re-running those "
                  "subjects", file=sys.stderr)
        if done:
            print(f"{p.name}: resuming; {len(done)} of {len(subjects)} subjects are already done",
                  file=sys.stderr)
        return cls(p, out, subjects, manifest, [s for s in subjects if s.subject not in done],
                   store, fresh)

    def save(self, k: int, result) -> None:
        self.store.write(self.by_number[k], result.measures, result.trials)
        self.missing -= 1

    def finish(self) -> tuple:
        """Merge the parts into the paradigm's folder; print its summary, draw its figures."""
        from ..records import write_paradigm
        if self.store is not None:
            folder = write_paradigm(self.out, self.p.name,
                                    self.store.tables(self.subjects, self.p.measures), self.manifest)
            self.store.remove()
            self.store = None
            print(f"wrote {folder}/subjects.csv, trials.csv, manifest.json", file=sys.stderr)
        return _print_summary(self.final)

    def stopped(self) -> str:
        return (f"{self.store.count()} of {len(self.subjects)} {self.p.name} subjects are saved "
                f"in {self.store.folder}")


def _run_all(args, runs: list[_Run]) -> list:
    """Run every paradigm's missing subjects, then merge and summarise each in turn. On a
    shared pool a finished paradigm is merged and summarised in a thread while the pool
    runs the next ones (the output is the same, in the same order)."""
    from concurrent.futures import ThreadPoolExecutor

    from .runner import execute_many, progress_bar, shares_pool
    batches = [r.todo for r in runs]
    overlap = shares_pool(batches, args.workers, args.backend)
    finisher = ThreadPoolExecutor(max_workers=1) if overlap else None
    finished: list = []                 # futures (overlap) or results, in paradigm order

    def finish_ready() -> None:
        while len(finished) < len(runs) and runs[len(finished)].missing == 0:
            run = runs[len(finished)]
            finished.append(finisher.submit(run.finish) if finisher else run.finish())
        for f in finished if finisher else ():
            if f.done() and f.exception() is not None:
                raise f.exception()     # an OS error while merging: reported now

    total = sum(len(r.subjects) for r in runs)
    bar = progress_bar(total, runs[0].p.name if len(runs) == 1 else f"{len(runs)} paradigms",
                       not args.no_progress, initial=total - sum(r.missing for r in runs))
    try:
        with _stopped_by_signals():
            try:
                finish_ready()
                with contextlib.closing(execute_many(batches, args.workers, args.backend,
                                                     args.scheduler)) as results:
                    for i, k, r in results:
                        runs[i].save(k, r)
                        bar.update(1)
                        finish_ready()
                if finisher is not None:
                    items = [f.result() for f in finished]
                    finisher.shutdown()
                    return items
                return finished
            except KeyboardInterrupt:
                if finisher is not None:        # let a merge under way end; start no other
                    for sig in (signal.SIGINT, signal.SIGTERM):
                        signal.signal(sig, signal.SIG_IGN)
                    finisher.shutdown(wait=True, cancel_futures=True)
                left = [r.stopped() for r in runs if r.store is not None]
                raise Interrupted(f"stopped; {'; '.join(left) or 'every subject is saved'}; run "
                                  "the same command again to finish") from None
    finally:
        bar.close()
        if finisher is not None:
            finisher.shutdown(wait=False, cancel_futures=True)


def _print_summary(folder: Path) -> tuple:
    """Print a paradigm's summary and draw its figures; returns its tables for the report."""
    from infantsim.analysis.tables import paradigm_tables, summary, write_figures
    from ..records import load_paradigm
    manifest, subj, trials = load_paradigm(folder)
    t = paradigm_tables(manifest, subj, trials)
    write_figures(t, subj, folder)
    print(summary(t) + "\n")
    return t, subj, folder


def _write_report(out: Path, fmt: str, items: list) -> None:
    """The full report of the run's paradigms: OUT/report.EXT, or OUT/tables/*.csv."""
    from infantsim.analysis.tables import render_report
    from ..records import atomic_write
    text = render_report(items, fmt, out / "tables")
    if fmt == "csv":
        print(f"full tables: {out / 'tables'}", file=sys.stderr)
        return
    path = out / f"report.{ {'latex': 'tex', 'apa': 'txt'}.get(fmt, fmt) }"
    atomic_write(path, text.encode())
    print(f"full report: {path}", file=sys.stderr)


def cmd_report(args) -> int:
    from infantsim.analysis.tables import report
    print(report(Path(args.dir), args.format, Path(args.out) if args.out else None,
                 equal_var=args.test == "student", correction=args.correction,
                 power_dir=Path(args.power) if args.power else None), end="")
    return 0


def cmd_replicate(args) -> int:
    p = registry.get(args.paradigm)
    if p.replicate is None:
        raise InfantsimError(f"{p.name} has no replication of published figures")
    from ..protocol import check_seed
    check_seed(args.seed)
    if not str(args.out).strip():
        raise InfantsimError("--out is empty; give a folder, e.g. --out figures")
    from .parts import check_writable
    check_writable(Path(args.out))
    p.hook("replicate")(Path(args.out), seed=args.seed, quick=args.quick)
    return 0


def cmd_demo(args) -> int:
    p = registry.get(args.paradigm)
    if p.demo is None:
        raise InfantsimError(f"{p.name} has no demo")
    from ..protocol import check_seed
    check_seed(args.seed)
    out = Path(args.out)
    if out.suffix.lower() != ".gif":
        raise InfantsimError(f"--out must name a .gif file, got {out}")
    from .parts import check_writable
    check_writable(out.parent if str(out.parent) else Path("."))
    p.hook("demo")(out, seed=args.seed)
    print(f"wrote {out}", file=sys.stderr)
    return 0


def cmd_stimuli(args) -> int:
    from infantsim.stimuli.export import export, parse_sets
    parse_sets(args.set)                         # bad input fails before anything is written
    from .parts import check_writable
    check_writable(Path(args.dir).parent if str(Path(args.dir).parent) else Path("."))
    with _stopped_by_signals():                # its temporary folder goes on any stop
        folder = export(Path(args.dir), args.set, overwrite=args.overwrite)
    print(f"wrote {folder}/stimuli.csv and its images", file=sys.stderr)
    return 0


def _grid(text: str) -> list[int]:
    try:
        lo, hi, step = (int(x) for x in text.split(":"))
    except ValueError:
        raise InfantsimError(f"--n: expected LO:HI:STEP whole numbers, e.g. 8:64:8; got {text!r}") from None
    if not 2 <= lo <= hi <= 100000 or step < 1:
        raise InfantsimError(f"--n: need 2 <= LO <= HI <= 100000 and STEP >= 1; got {text!r}")
    return list(range(lo, hi + 1, step))


def cmd_power(args) -> int:
    from infantsim.analysis import power
    from . import study
    from ..records import atomic_write, table_bytes
    from .parts import check_writable
    from .runner import check_backend, study_simulator
    ns = _grid(args.n)
    if not 1 <= args.replications <= 1_000_000:
        raise InfantsimError("--replications must be between 1 and 1000000")
    if args.population < 1:
        raise InfantsimError("--population must be a whole number >= 1")
    check_backend(args.workers, "local", None)
    s = study.load(Path(args.file))
    out = Path(args.out)
    check_writable(out)
    df = power.run_power(s, study_simulator(s, args.workers), ns, args.replications,
                         fresh=args.fresh, population=args.population)
    out.mkdir(parents=True, exist_ok=True)
    summary = power.summary_rows(df)
    import pandas as pd
    for name, table in (("power.csv", df), ("power_summary.csv", pd.DataFrame(summary))):
        atomic_write(out / name, table_bytes(table))
    power.plot(df, out / "power.png")
    for h, g in df.groupby("hypothesis", sort=False):
        print(f"{h} ({g.method.iloc[0]}, {int(g.replications.iloc[0])} replications per N)")
        for r in g.itertuples():
            print(f"  N = {r.n_per_cell:4d}: power {r.power:.3f} [{r.ci_low:.3f}, {r.ci_high:.3f}]")
    for r in summary:
        print(f"{r['hypothesis']}: " + ", ".join(f"{k} {v if v is not None else '> grid'}"
                                                 for k, v in r.items() if k.startswith("N for")))
    print(f"wrote {out}/power.csv, power_summary.csv, power.png", file=sys.stderr)
    return 0


def cmd_compare(args) -> int:
    from infantsim.analysis import compare as cmp
    from infantsim.analysis.tables import paradigm_tables
    from ..records import atomic_write, load_paradigm, table_bytes
    from .parts import check_writable
    folder = Path(args.dir)
    if not (folder / "manifest.json").exists():
        raise InfantsimError(f"no paradigm results in {folder}; give a folder such as "
                             "results/gaze_following")
    manifest, subj, trials = load_paradigm(folder)
    infants = cmp.read_infants(Path(args.data), manifest, cmp.parse_map(args.map))
    sim = paradigm_tables(manifest, subj, trials)
    obs = paradigm_tables(manifest, infants)
    result = cmp.compare(sim, obs)
    if result["cells"].empty:
        raise InfantsimError(f"{args.data}: no condition x age cell of the infants is in the run; "
                             "run the simulation at the infants' ages and conditions")
    out = Path(args.out) if args.out else folder / "compare"
    check_writable(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, df in result.items():
        atomic_write(out / f"{name}.csv", table_bytes(df))
    cmp.plot(result["cells"], out / "simulated_against_observed.png",
             f"{manifest['paradigm']}: simulated against observed cell means ({Path(args.data).name})")
    print(cmp.tables_text(result))
    print(f"wrote {out}/cells.csv, effects.csv, fit.csv, simulated_against_observed.png",
          file=sys.stderr)
    return 0


def cmd_fit(args) -> int:
    from infantsim.analysis import compare as cmp
    from infantsim.analysis import fit as fitting
    from . import study
    from .runner import check_backend, study_simulator
    s = study.load(Path(args.file))
    free = fitting.parse_free(args.free)
    p = s["paradigm"]
    for k, (lo, hi) in free.items():
        if k not in p.settings:
            raise InfantsimError(f"--free {k}: not a setting of {p.name} (see `infantsim list {p.name}`)")
        for v in (lo, hi):
            p.settings[k].parse(k, repr(v))
    if not 3 <= args.grid <= 101:
        raise InfantsimError("--grid must be between 3 and 101")
    check_backend(args.workers, "local", None)
    conds = s["conditions"] or list(p.default_conditions)
    manifest = {"paradigm": p.name, **p.record(), "conditions": conds,
                "params": {c: p.parameters({}, c) for c in conds}}
    data = cmp.read_infants(Path(args.data), manifest, cmp.parse_map(args.map))
    measures = [m for m in p.measures if m in data.columns]
    sim = study_simulator(s, args.workers)
    res = fitting.fit(s, sim, data, measures, free, grid=args.grid)
    for k, v in res["estimate"].items():
        ci = res["interval"].get(k)
        print(f"{k}: {v:.4g}" + (f", 95% profile interval [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else ""))
    print(f"distance (chi-square over {res['cells']} cell means): {res['distance']:.3f}; "
          f"{res['evaluations']} candidates, {res['n_per_cell']} simulated infants per cell")
    if not args.no_recovery:
        rec = fitting.recovery(s, sim, measures, free, res["estimate"], res["n_per_cell"],
                               s["seed"], args.grid)
        for k, v in rec["estimate"].items():
            ci = rec["interval"].get(k)
            print(f"recovery: data simulated at {k} = {rec['truth'][k]:.4g} fit to {v:.4g}"
                  + (f" [{ci[0]:.4g}, {ci[1]:.4g}]: {'recovered' if rec['recovered'] else 'NOT recovered'}"
                     if ci else ""))
    return 0


def cmd_init(args) -> int:
    import json
    from . import study
    from ..records import atomic_write
    from .parts import check_writable
    path = Path(args.file)
    if path.suffix != ".toml":
        raise InfantsimError(f"{path}: a study file's name ends in .toml")
    if path.exists() and not args.force:
        raise InfantsimError(f"{path} exists; choose another name, or add --force to replace it")
    if args.paradigm:
        text = study.template(registry.get(args.paradigm))
    else:
        man = Path(args.source) / "manifest.json"
        try:
            manifest = json.loads(man.read_text())
        except (OSError, ValueError):
            raise InfantsimError(f"no readable manifest.json in {args.source}; give a paradigm's "
                                 "results folder, e.g. results/gaze_following") from None
        text = study.from_manifest(manifest)
    check_writable(path.parent if str(path.parent) else Path("."))
    atomic_write(path, text.encode())
    print(f"wrote {path}; edit it, then: infantsim run {path}", file=sys.stderr)
    return 0


COMMANDS = {"list": cmd_list, "run": cmd_run, "report": cmd_report, "init": cmd_init,
            "power": cmd_power, "compare": cmd_compare, "fit": cmd_fit,
            "replicate": cmd_replicate, "demo": cmd_demo, "stimuli": cmd_stimuli}


def _printable(text: str) -> str:
    """Escape control characters (a user's argument may hold any), so a message stays on
    one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


_show_warning = _warnings.showwarning


def _warn(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, InfantsimWarning):
        print(f"infantsim: warning: {_printable(str(message))}", file=sys.stderr)
    else:
        _show_warning(message, category, filename, lineno, file, line)


def main(argv: list[str] | None = None) -> int:
    previous = _warnings.showwarning
    _warnings.showwarning = _warn
    try:
        args = _build().parse_args(argv)
        return COMMANDS[args.command](args)
    except InfantsimError as e:
        print(f"infantsim: error: {_printable(str(e))}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"infantsim: error: {_printable(os_error_message(e))}", file=sys.stderr)
        return 2
    except MemoryError:
        print("infantsim: error: not enough memory for this run; use fewer --subjects or "
              "smaller settings", file=sys.stderr)
        return 2
    except Interrupted as e:
        print(f"infantsim: {e}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("infantsim: interrupted", file=sys.stderr)
        return 130
    finally:
        _warnings.showwarning = previous


if __name__ == "__main__":
    sys.exit(main())
