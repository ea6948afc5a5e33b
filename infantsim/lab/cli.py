"""The `infantsim` command: list, run, report, replicate, demo.

Bad input prints one line on stderr and exits with status 2; nothing is half-written.
"""

from __future__ import annotations

import contextlib
import csv
import os
import signal
import sys

# What a stop (Ctrl-C, SIGTERM) keeps: the text after "infantsim: stopped; ", or a function
# that gives it. Until a command writes, the console script exits at once ("quick").
_STOP = {"note": "nothing was written", "quick": False}


def _writing(note) -> None:
    """From here on the command writes: a stop raises KeyboardInterrupt, so that the
    command ends cleanly, and says `note`."""
    _STOP.update(note=note, quick=False)


def _stop_note() -> str:
    note = _STOP["note"]
    return note() if callable(note) else note


def _on_signal(signum, frame):
    if _STOP["quick"]:          # nothing to clean up: no exception through half-done imports
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os.write(2, f"infantsim: stopped; {_stop_note()}\n".encode())
        os._exit(130)
    raise KeyboardInterrupt


def _script(module: str) -> bool:
    return os.path.basename(getattr(sys.modules.get(module), "__file__", None) or "") == "infantsim"


if _script("__main__"):
    # the console script: from the first moment a stop is one line (main() installs the
    # same handlers when the CLI is run in-process)
    _STOP["quick"] = True
    for _sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_sig, _on_signal)
elif _script("__mp_main__"):
    # a worker process spawned by the console script (Dask's) re-imports it first: Ctrl-C
    # and SIGTERM to the process group are the main process's to handle
    for _sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_sig, signal.SIG_IGN)

import argparse  # noqa: E402 (after the handlers)
import re  # noqa: E402
import warnings as _warnings  # noqa: E402
from pathlib import Path  # noqa: E402

from ..errors import InfantsimError, InfantsimWarning, Interrupted, os_error_message  # noqa: E402
from ..stages import DEFAULT_TIMELINE, Timeline  # noqa: E402
from .parser import MAX_DRAWS, MAX_GRID, MAX_POPULATION, build  # noqa: E402


class _Registry:
    """`registry`, imported on first use: it imports every paradigm (and numpy), which the
    console script does only after main() has installed its signal handlers."""

    def __getattr__(self, name):
        from . import registry
        return getattr(registry, name)


registry = _Registry()


def _read_data(args, manifest, run_ages=None, bins=None):
    from infantsim.analysis import compare as cmp
    from infantsim.analysis.intake import parse_bins, parse_map_file
    items = list(args.map) + (parse_map_file(Path(args.map_file)) if args.map_file else [])
    return cmp.read_infants(Path(args.data), manifest, cmp.parse_map(items), run_ages,
                            parse_bins(args.age_bins), args.no_response, bins)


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
    """One paradigm in full: its conditions and what each manipulates, its measures,
    every setting with its default, what it accepts and what it means, and the constants
    that shape its results with their provenance (`infantsim.constants`)."""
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
    from .. import constants
    print("\n".join(constants.text(registry.constants(p.name))))


def list_constants(names: list[str], fmt: str) -> None:
    """The constants of the named paradigms as a Markdown table (one, rows shared by
    several paradigms once) or CSV (a row per paradigm and constant)."""
    from .. import constants
    tables = {n: registry.constants(n) for n in names}
    if fmt == "md":
        print("\n".join(constants.markdown(constants.grouped(tables))))
        return
    w = csv.DictWriter(sys.stdout, fieldnames=constants.COLUMNS, lineterminator="\n")
    w.writeheader()
    from ..records import safe_cell
    w.writerows({k: safe_cell(v) for k, v in r.items()}
                for r in constants.records((n, c) for n, rows in tables.items() for c in rows))


def cmd_list(args) -> int:
    if args.paradigm == "codebook":          # docs/codebook.md
        from .. import codebook
        print(codebook.markdown(list(registry.paradigms().values())), end="")
        return 0
    if args.paradigm == "learners":
        from .. import agents
        for line in agents.listing():
            print(line)
        takes = [n for n, p in registry.paradigms().items() if "learner" in p.settings]
        print(f"paradigms that take --learner: {', '.join(takes)}")
        return 0
    if args.format != "text":
        list_constants([registry.get(args.paradigm).name] if args.paradigm
                       else list(registry.paradigms()), args.format)
        return 0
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
    s["out"] = args.out if args.out is not None else _study_out(Path(args.paradigms[0]), s["out"])
    new = build().parse_args(study.to_argv(s))
    for k in ("backend", "scheduler", "format", "no_progress", "overwrite", "no_accounts"):
        setattr(new, k, getattr(args, k))
    if args.workers is not None:
        new.workers = args.workers
    new.study_text = s["text"]
    return new


def _study_out(file: Path, out: str) -> str:
    """A study file's `out`, relative to the study file's folder, which it may not leave
    (a study file from elsewhere must not choose where to write: --out may)."""
    import os
    if not out.strip():
        raise InfantsimError(f'{file}: out is empty; give a folder, e.g. out = "results"')
    home = Path(os.path.realpath(file.parent if str(file.parent) else "."))
    path = file.parent / out
    if not Path(os.path.realpath(path)).is_relative_to(home):
        raise InfantsimError(f"{file}: out = {out!r} is outside the study file's folder {home}; "
                             "give a folder inside it, or choose the folder with --out")
    return str(path)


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
    if getattr(args, "sample", None):
        given = [f for f, v in (("--subjects", args.subjects), ("--age", args.age),
                                ("--condition", args.condition), ("--cap", args.cap)) if v]
        if given:
            raise InfantsimError(f"--sample gives the infants, their conditions and ages; leave out "
                                 f"{', '.join(given)}")
        if len(args.paradigms) != 1:
            raise InfantsimError("--sample simulates one paradigm's infants; name one paradigm")
    from .study import MAX_AGES
    if args.age is not None and len(args.age) > MAX_AGES:
        raise InfantsimError(f"--age gives {len(args.age):,} ages; at most {MAX_AGES} ages per "
                             "run (run the others into another --out)")
    if args.subjects is not None and not 1 <= args.subjects <= MAX_SUBJECTS:
        raise InfantsimError(f"--subjects must be between 1 and {MAX_SUBJECTS:,} per cell, "
                             f"got {args.subjects}")
    # a Dask LocalCluster (no --scheduler) runs on this machine too: the same cap
    if args.backend == "local" or args.scheduler is None:
        _cap_workers(args)


def _cap_workers(args) -> None:
    """More workers than this machine's cores: the cores, with a note."""
    from .runner import default_workers
    if args.workers is not None and args.workers > default_workers():
        print(f"infantsim: note: --workers {args.workers} is more than this machine's "
              f"{default_workers()} cores; using {default_workers()}", file=sys.stderr)
        args.workers = default_workers()


def _input_files(p, subjects) -> dict[str, str]:
    """The SHA-256 of every input file the run's settings read (those whose parser takes a
    file, whatever its name: a layout and its sidecar), so that a resume refuses a file
    that changed in between."""
    from ..protocol import input_files
    from ..records import sha256
    files = {}
    for params in {s.condition: s.params for s in subjects}.values():
        for key, v in params.items():
            setting = p.settings.get(key)
            for f in input_files(setting.parse, v) if setting is not None else ():
                files[str(f)] = sha256(f)
    return dict(sorted(files.items()))


def cmd_run(args) -> int:
    """Plan and check everything first; then run each paradigm's missing subjects into its
    part store, and merge the parts into the paradigm folder."""
    if len(args.paradigms) == 1 and args.paradigms[0].endswith(".toml"):
        args = _study_args(args)
    if args.out is None:
        args.out = "results"
    from ..records import package_versions
    from .parts import check_writable
    from .runner import check_backend
    check_backend(args.workers, args.backend, args.scheduler)
    _check_run_args(args)

    names = args.paradigms or list(registry.paradigms())
    paradigms = [registry.get(n) for n in names]
    timeline = Timeline.parse(args.timeline) if args.timeline else DEFAULT_TIMELINE
    sets = _split_sets(args.set, names)
    if getattr(args, "learner", None):
        _set_learner(args.learner, sets)
    check_backend(args.workers, args.backend, args.scheduler)
    out = Path(args.out)
    jobs = []
    for p in paradigms:
        if args.condition:
            bad = [c for c in args.condition if c not in p.conditions]
            if bad:
                raise InfantsimError(f"unknown condition {bad[0]!r} for {p.name}; choose from "
                                     + ", ".join(p.conditions))
        subjects, n, sample = _plan(args, p, sets[p.name], timeline)
        caps = _caps(args.cap, {s.age_months for s in subjects})
        if caps:
            subjects = _capped(subjects, caps)
        manifest = {
            "paradigm": p.name, "command": ["infantsim"] + sys.argv[1:], "seed": args.seed,
            "subjects_per_group": n,
            **({"sample": sample} if sample else {}),
            **({"caps": {f"{a:g}": c for a, c in sorted(caps.items())}} if caps else {}),
            **({"inputs": inputs} if (inputs := _input_files(p, subjects)) else {}),
            "conditions": list(dict.fromkeys(s.condition for s in subjects)),
            "ages": list(dict.fromkeys(s.age_months for s in subjects)),
            "timeline": timeline.to_text(), "workers": args.workers, "backend": args.backend,
            "params": {s.condition: dict(s.params) for s in subjects},
            **_learner_record(subjects),
            **p.record(), "versions": package_versions(),
            **({"study": args.study_text} if getattr(args, "study_text", None) else {}),
            "infantsim": package_versions()["infantsim"], "python": sys.version.split()[0],
        }
        # the other accounts' runs go first, so that their records are written when the
        # main run's summary and report read them
        if not args.no_accounts and not args.sample:      # accounts are run beside a design
            jobs += _account_jobs(args, out, p, n, sets[p.name], timeline, caps, subjects, manifest)
        jobs.append((p, subjects, manifest, out))
    if (out / "manifest.json").is_file():       # checked before its lock file is made there
        raise InfantsimError(f"--out {out} is one paradigm's results folder; give the folder "
                             f"that holds it, e.g. --out {out.parent}")
    _writing("no subject was run; run the same command again")
    check_writable(out)
    from .lock import FolderLock
    with FolderLock(out, "infantsim " + " ".join(sys.argv[1:])):
        return _run_jobs(args, out, jobs)


def _set_learner(spec: str, sets: dict) -> None:
    """`--learner`: the `learner` setting of every paradigm run, each of which must take one."""
    from .. import agents
    agents.load(spec)
    for name, own in sets.items():
        if "learner" not in registry.get(name).settings:
            takes = [n for n, p in registry.paradigms().items() if "learner" in p.settings]
            raise InfantsimError(f"--learner: {name} runs only the toolkit's own learner so far "
                                 f"(paradigms that take one: {', '.join(takes)}); drop --learner "
                                 "or run those paradigms")
        own["learner"] = spec


def _learner_record(subjects) -> dict:
    """The manifest's learner entry (name, version, source) when it is not the default."""
    from .. import agents
    specs = {s.params.get("learner") for s in subjects} - {None, agents.DEFAULT}
    return {"learner": agents.describe(next(iter(specs)))} if specs else {}


def _plan(args, p, overrides, timeline):
    """(subjects, N per cell, the manifest's sample entry): the design's cells, or one twin
    per real infant of `--sample` (N None)."""
    from .runner import plan, plan_sample
    if not args.sample:
        n = p.default_n if args.subjects is None else args.subjects
        return plan(p, n, args.seed, args.age, args.condition, overrides, timeline), n, None
    from infantsim.analysis.intake import read_sample
    from ..records import sha256
    twins, notes = read_sample(Path(args.sample), p)
    for line in notes:
        print(f"sample: {line}", file=sys.stderr)
    sample = {"file": Path(args.sample).name, "sha256": sha256(Path(args.sample)),
              "twin_of": [t.infant for t in twins], "notes": notes}
    return plan_sample(p, twins, args.seed, overrides, timeline), None, sample


def _account_jobs(args, out: Path, p, n, overrides, timeline, caps, subjects, manifest) -> list:
    """The runs of the other accounts of development (`infantsim.analysis.accounts`) beside
    one paradigm's run: the same plan (so the same subjects and seeds) with the account's
    settings, in the groups a published cell mean applies to. Each is listed in the main
    manifest's "accounts"; an account whose parameters are the main run's is its records."""
    from infantsim.analysis import accounts
    from .runner import plan
    if not accounts.defined(p.settings):
        return []
    if "learner" in manifest:        # the accounts are settings of the toolkit's own learner
        return []                    # (the report says so: `accounts.account_table`)
    groups = list(dict.fromkeys((s.condition, s.age_months) for s in subjects))
    need = set(accounts.groups_to_run(p.design, groups, manifest["params"]))
    entries, jobs = [], []
    for a in accounts.ACCOUNTS:
        entry = {"name": a.name, "settings": dict(a.settings)}
        entries.append(entry)
        try:
            mine = plan(p, n, args.seed, args.age, args.condition, {**overrides, **a.settings},
                        timeline)
        except InfantsimError as e:          # a setting of this run that the account refuses
            entry.update(records=None, note=f"not run: {e}")
            continue
        mine = _capped(mine, caps) if caps else mine
        if {s.condition: dict(s.params) for s in mine} == manifest["params"]:
            entry["records"] = "."
            continue
        todo = [s for s in mine if (s.condition, s.age_months) in need]
        if not todo:
            entry.update(records=None, note="not run: no published group mean applies to this run")
            continue
        base = out / f"{p.name}.accounts" / a.slug
        entry["records"] = f"../{p.name}.accounts/{a.slug}/{p.name}"
        job = {k: v for k, v in manifest.items() if k != "accounts"}
        job.update(account=a.name, conditions=list(dict.fromkeys(s.condition for s in todo)),
                   ages=list(dict.fromkeys(s.age_months for s in todo)),
                   params={s.condition: dict(s.params) for s in todo})
        job.pop("inputs", None)
        if inputs := _input_files(p, todo):
            job["inputs"] = inputs
        jobs.append((p, todo, job, base))
    manifest["accounts"] = entries
    return jobs


def _run_jobs(args, out: Path, jobs) -> int:
    from .parts import PartStore, key_difference, run_key
    _check_owned(args, out, jobs)
    for p, _, manifest, base in jobs:       # refuse a folder holding another run, up front
        if args.overwrite:
            continue
        store, key = PartStore(base, p.name), run_key(manifest)
        old = store.key()
        where = store.folder
        if old is None and store.count():
            raise InfantsimError(f"{where} holds part files but no run.json, so the design "
                                 "they were run with is unknown; use another --out, or add "
                                 "--overwrite to replace them")
        if old is None and (base / p.name / "manifest.json").exists():
            old, where = _stored_run(base / p.name), base / p.name
        diff = None if old is None else key_difference(old, key)
        if diff is not None:
            raise InfantsimError(f"{where} holds a run with {diff}; use another --out, or add "
                                 "--overwrite to replace it")
    runs = []
    try:
        for p, subjects, manifest, base in jobs:
            runs.append(_Run.start(args, base, p, subjects, manifest))
    except BaseException:
        for run in runs:            # a later paradigm failed before any work: leave no parts
            if run.fresh:
                run.store.remove()
                if run.out != out:  # and no empty account folders
                    for d in (run.out, run.out.parent):
                        with contextlib.suppress(OSError):
                            d.rmdir()
        raise
    items = [x for x in _run_all(args, runs) if x is not None]
    _writing("every subject is saved; run the same command again to write the report")
    _write_report(out, args.format, items)
    return 0


def _check_owned(args, out: Path, jobs) -> None:
    """Refuse, before any work, to write where files are not infantsim's: a paradigm's
    folder without a manifest (unless --overwrite, which then writes beside them), a file
    of the user's under a name the run writes, a part store holding other files, and
    OUT/report.* or OUT/tables/ in a folder that holds no infantsim run."""
    import os
    import re

    from ..records import RECORD_FILES, figure_names, foreign_entries, holds_run, owned_names
    for p, _, _, base in jobs:
        if base != out:
            _check_account_folder(base, p.name)
        final, parts = base / p.name, base / f"{p.name}.parts"
        if final.is_symlink() or (final.exists() and not final.is_dir()):
            raise InfantsimError(f"{final} is not a results folder of infantsim (a file or a "
                                 "link); move it, or choose another --out")
        if final.is_dir():
            owned = owned_names(final, p.design.to_dict())
            foreign = foreign_entries(final, owned)
            ours = {*RECORD_FILES, *figure_names(p.design.to_dict())}
            clash = [f for f in foreign if f in ours]
            if clash:
                raise InfantsimError(f"{final / clash[0]} was not written by infantsim; move "
                                     "it, or choose another --out")
            if owned is None and foreign and not args.overwrite:
                shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
                raise InfantsimError(
                    f"{final} holds files that infantsim did not write (it has no manifest.json: "
                    f"{shown}); move them, choose another --out, or add --overwrite to write "
                    "the results beside them (only infantsim's own files are ever replaced)")
        if parts.is_dir() and not parts.is_symlink():
            other = sorted(e for e in os.listdir(parts)
                           if not re.fullmatch(r"subject-\d+\.part|run\.json|\..+\.tmp", e))
            if other:
                raise InfantsimError(f"{parts} holds files that are not infantsim's parts "
                                     f"({other[0]}); move them, or choose another --out")
    ext = _REPORT_EXT.get(args.format, args.format)
    report = out / ("tables" if args.format == "csv" else f"report.{ext}")
    if os.path.lexists(report) and not holds_run(out):
        raise InfantsimError(f"{report} exists, but {out} holds no infantsim results, so it is "
                             "not infantsim's; move it, or choose another --out")


def _check_account_folder(base: Path, name: str) -> None:
    """OUT/<paradigm>.accounts/<account>/ holds the account's run of the paradigm (its
    folder, its part store and their temporary siblings) and nothing else."""
    import os
    import re
    for d in (base.parent, base):
        if d.is_symlink() or (d.exists() and not d.is_dir()):
            raise InfantsimError(f"{d} is not an accounts folder of infantsim (a file or a "
                                 "link); move it, or choose another --out")
    if base.is_dir():
        mine = re.compile(rf"{re.escape(name)}(\.parts)?|\.{re.escape(name)}\.(tmp|old)-.+")
        other = sorted(e for e in os.listdir(base) if not mine.fullmatch(e))
        if other:
            raise InfantsimError(f"{base} holds files that are not infantsim's ({other[0]}); "
                                 "move them, or choose another --out")


def _stored_run(folder: Path) -> dict:
    from ..records import read_manifest
    from .parts import run_key
    try:                    # unreadable, too large or too deep: another run's
        return run_key(read_manifest(folder / "manifest.json"))
    except (OSError, InfantsimError, AttributeError):
        return {}


@contextlib.contextmanager
def _stopped_by_signals(hangup: bool = False):
    """Ctrl-C and SIGTERM raise KeyboardInterrupt here, so that the work stops cleanly
    (also when started in the background, where a shell leaves SIGINT ignored); with
    `hangup`, SIGHUP too, unless it is ignored (nohup: the work goes on)."""
    def stop(signum, frame):
        raise KeyboardInterrupt
    sigs = [signal.SIGINT, signal.SIGTERM]
    if hangup and signal.getsignal(signal.SIGHUP) is not signal.SIG_IGN:
        sigs.append(signal.SIGHUP)
    previous = {sig: signal.signal(sig, stop) for sig in sigs}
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
        # another account's run of the paradigm (`_account_jobs`): no summary of its own
        self.account = manifest.get("account")
        self.label = f"{p.name} ({self.account})" if self.account else p.name
        self.todo, self.store, self.missing = todo, store, len(todo)
        self.fresh = fresh                  # whether this run made its part store
        self.by_number = {s.subject: s for s in todo}
        self.final = out / p.name

    @classmethod
    def start(cls, args, out: Path, p, subjects, manifest) -> _Run:
        from .parts import PartStore, run_key
        store, final = PartStore(out, p.name), out / p.name
        label = f"{p.name} ({manifest['account']})" if manifest.get("account") else p.name
        if args.overwrite:
            store.remove()
        elif store.key() is None and (final / "manifest.json").exists():
            print(f"{label}: all {len(subjects)} subjects are already in {final}; nothing to run",
                  file=sys.stderr)
            return cls(p, out, subjects, manifest, [], None)
        fresh = not store.folder.exists()
        store.prepare(run_key(manifest))
        done, damaged, foreign = store.finished(subjects)
        if damaged:
            print(f"{label}: {damaged} part file(s) were truncated or corrupt; re-running those "
                  "subjects", file=sys.stderr)
        if foreign:
            print(f"{label}: ignored {foreign} part file(s) of another design (their run-key "
                  "hash is not this run's: other conditions, ages, settings, input files or "
                  "version); re-running those subjects", file=sys.stderr)
        if done:
            print(f"{label}: resuming; {len(done)} of {len(subjects)} subjects are already done",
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
            tables = self.store.tables(self.subjects, self.p.measures)
            tables["codebook.csv"] = _codebook(self.p, self.subjects, tables)
            folder = write_paradigm(self.out, self.p.name, tables, self.manifest)
            self.store.remove()
            self.store = None
            print(f"wrote {folder}/subjects.csv, trials.csv, codebook.csv, manifest.json",
                  file=sys.stderr)
        return None if self.account else _print_summary(self.final)

    def stopped(self) -> str:
        return (f"{self.store.count()} of {len(self.subjects)} {self.label} subjects are saved "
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

    def kept() -> str:
        left = [r.stopped() for r in runs if r.store is not None]
        return f"{'; '.join(left) or 'every subject is saved'}; run the same command again to finish"
    _writing(kept)          # also for a stop outside the loop below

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
                raise Interrupted(f"stopped; {kept()}") from None
    finally:
        bar.close()
        if finisher is not None:
            finisher.shutdown(wait=False, cancel_futures=True)


def _codebook(p, subjects, tables: dict) -> tuple[list, list]:
    """codebook.csv: the codebook of the columns this run wrote (`infantsim.codebook`)."""
    from .. import codebook
    params = dict(subjects[0].params) if subjects else {}
    return codebook.HEADER, codebook.rows(p, params, tables["subjects.csv"][0],
                                          tables["trials.csv"][0])


def _print_summary(folder: Path) -> tuple:
    """Print a paradigm's summary and draw its figures; returns its tables for the report."""
    from infantsim.analysis.figures import write_figures
    from infantsim.analysis.report import summary
    from infantsim.analysis.tables import paradigm_tables
    from ..records import load_paradigm
    from infantsim.analysis.accounts import account_table
    manifest, subj, trials = load_paradigm(folder)
    t = paradigm_tables(manifest, subj, trials)
    t["accounts"] = account_table(folder, manifest, subj)
    write_figures(t, subj, folder)
    print(summary(t) + "\n")
    return t, subj, folder


_REPORT_EXT = {"latex": "tex", "apa": "txt"}


def _write_report(out: Path, fmt: str, items: list) -> None:
    """The full report of the run's paradigms: OUT/report.EXT, or OUT/tables/*.csv."""
    from infantsim.analysis.report import render_report
    from ..records import atomic_write
    text = render_report(items, fmt, out / "tables", root=out)
    if fmt == "csv":
        print(f"full tables: {out / 'tables'}", file=sys.stderr)
        return
    path = out / f"report.{_REPORT_EXT.get(fmt, fmt)}"
    atomic_write(path, text.encode())
    print(f"full report: {path}", file=sys.stderr)


_held: list = []                    # the folder locks the running command holds


def _writer(cmd):
    """A command that writes folders: the locks its body takes (`_hold`) go when it ends."""
    import functools

    @functools.wraps(cmd)
    def run(args):
        try:
            return cmd(args)
        finally:
            while _held:
                _held.pop().__exit__(None, None, None)
    return run


def _hold(folder: Path, required: bool = True) -> None:
    """Take `folder`'s lock (as a run does) until the command ends; a folder this cannot
    write (a read-only results folder to report on) is read without it unless `required`."""
    import errno

    from .lock import FolderLock
    try:
        _held.append(FolderLock(folder, "infantsim " + " ".join(sys.argv[1:])).__enter__())
    except OSError as e:
        if required or e.errno not in (errno.EACCES, errno.EPERM, errno.EROFS):
            raise


@_writer
def cmd_report(args) -> int:
    from infantsim.analysis.report import report
    _writing("no file is half-written; run the same command again")
    if Path(args.dir).is_dir():          # its figures (and tables/) are written there
        _hold(Path(args.dir), required=False)
    print(report(Path(args.dir), args.format, Path(args.out) if args.out else None,
                 equal_var=args.test == "student", correction=args.correction,
                 power_dir=Path(args.power) if args.power else None), end="")
    return 0


@_writer
def cmd_replicate(args) -> int:
    p = registry.get(args.paradigm)
    if p.replicate is None:
        raise InfantsimError(f"{p.name} has no replication of published figures")
    from ..protocol import check_seed
    check_seed(args.seed)
    if not str(args.out).strip():
        raise InfantsimError("--out is empty; give a folder, e.g. --out figures")
    from .parts import check_writable
    _writing("no file is half-written; run the same command again")
    check_writable(Path(args.out))
    _hold(Path(args.out))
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
    _writing("no file is half-written; run the same command again")
    check_writable(out.parent if str(out.parent) else Path("."))
    p.hook("demo")(out, seed=args.seed)
    print(f"wrote {out}", file=sys.stderr)
    return 0


def cmd_teach(args) -> int:
    from ..protocol import check_seed
    from . import teach
    from .parts import check_writable
    from .runner import default_workers
    check_seed(args.seed)
    names = args.paradigms or list(teach.SPECS)
    for n in names:
        registry.get(n)                       # an unknown paradigm: one line, exit 2
    out = Path(args.out)
    check_writable(out.parent if str(out.parent) else Path("."))
    _writing("no page is half-written; run the same command again")
    written = teach.build(names, out, quick=args.quick, seed=args.seed,
                          workers=args.workers or default_workers(), progress=not args.no_progress)
    print(f"wrote {len(written)} files to {out}; open {out / 'index.html'}", file=sys.stderr)
    return 0


def cmd_stimuli(args) -> int:
    from infantsim.stimuli.export import check_target, export, parse_sets, remove_stale
    parse_sets(args.set)                         # bad input fails before anything is written
    from .lock import NAME, FolderLock
    from .parts import check_writable
    _writing("nothing was written")             # the export removes its temporary folder
    folder = Path(args.dir)
    check_writable(folder.parent if str(folder.parent) else Path("."))
    check_target(folder, args.overwrite)
    made = not folder.exists()
    # the set's folder holds a lock, as a run's does: no run writes into it while it is replaced
    folder.mkdir(exist_ok=True)
    try:
        # its temporary folder goes on any stop, a hangup too
        with _stopped_by_signals(hangup=True), \
                FolderLock(folder, "infantsim " + " ".join(sys.argv[1:])):
            stale = remove_stale(folder)
            if stale:
                print(f"infantsim: note: removed {stale} unfinished stimulus folder(s) left "
                      f"beside {folder} by a stopped export", file=sys.stderr)
            folder = export(folder, args.set, overwrite=args.overwrite)
    except BaseException:
        if made and {p.name for p in folder.iterdir()} <= {NAME}:   # the folder this made
            (folder / NAME).unlink(missing_ok=True)
            folder.rmdir()
        raise
    print(f"wrote {folder}/stimuli.csv and its images", file=sys.stderr)
    return 0


# Work bounds of `power` (ours, set in issue 25 before any result, from the machine's size:
# 2 cores, 24 GiB; a draw is ~16 B); they refuse a command, they shape no power estimate


def _grid(text: str) -> list[int]:
    try:
        lo, hi, step = (int(x) for x in text.split(":"))
    except ValueError:
        raise InfantsimError(f"--n: expected LO:HI:STEP whole numbers, e.g. 8:64:8; got {text!r}") from None
    top = MAX_POPULATION // 10           # the pooled population is 10 x the largest N
    if not 2 <= lo <= hi <= top or step < 1:
        raise InfantsimError(f"--n: need 2 <= LO <= HI <= {top:,} and STEP >= 1; got {text!r}")
    ns = range(lo, hi + 1, step)
    if len(ns) > MAX_GRID:
        raise InfantsimError(f"--n {text} gives {len(ns):,} values of N, more than {MAX_GRID}; "
                             "take a larger STEP")
    return list(ns)


@_writer
def cmd_power(args) -> int:
    from infantsim.analysis import power
    from . import study
    from ..records import atomic_write, table_bytes
    from .parts import check_writable
    from .runner import check_backend, study_simulator
    ns = _grid(args.n)
    if not 1 <= args.replications <= 1_000_000:
        raise InfantsimError("--replications must be between 1 and 1000000")
    if not 1 <= args.population <= MAX_POPULATION:
        raise InfantsimError(f"--population must be between 1 and {MAX_POPULATION:,} infants per "
                             f"cell, got {args.population}")
    from infantsim.analysis.power import population_size
    if args.fresh and args.replications * max(ns) > MAX_POPULATION:
        raise InfantsimError(f"--fresh simulates replications x HI = {args.replications * max(ns):,} "
                             f"infants per cell, more than {MAX_POPULATION:,}; give fewer "
                             "--replications or a smaller --n")
    draws = args.replications * population_size(ns, args.population)
    if not args.fresh and draws > MAX_DRAWS:
        raise InfantsimError(f"--replications x population = {draws:,} draws, more than "
                             f"{MAX_DRAWS:,}; give fewer --replications, a smaller --population "
                             "or a smaller --n")
    check_backend(args.workers, "local", None)
    _cap_workers(args)
    s = study.load(Path(args.file))
    out = Path(args.out)
    check_writable(out)
    _hold(out)
    df = power.run_power(s, study_simulator(s, args.workers), ns, args.replications,
                         fresh=args.fresh, population=args.population)
    _writing("no file is half-written; run the same command again")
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


@_writer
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
    bins = None
    if "sample" in manifest:      # twins at the infants' own ages: both sides binned alike
        from infantsim.analysis.intake import assign, parse_bins, sample_bins
        bins = sample_bins(manifest["ages"], parse_bins(args.age_bins))
        subj = subj.assign(age_months=assign(subj.age_months, bins)).dropna(subset=["age_months"])
    got = _read_data(args, manifest, bins=bins)
    sim = paradigm_tables(manifest, subj, trials)
    obs = paradigm_tables(manifest, got.infants.drop(columns=["age_observed", "trials"],
                                                     errors="ignore"))
    result = cmp.compare(sim, obs)
    if result["cells"].empty:
        raise InfantsimError(f"{args.data}: no condition x age cell of the infants is in the run; "
                             "run the simulation at the infants' ages and conditions")
    out = Path(args.out) if args.out else folder / "compare"
    _writing("no file is half-written; run the same command again")
    check_writable(out)
    _hold(out)
    out.mkdir(parents=True, exist_ok=True)
    from infantsim.analysis import agreement
    present = list(result["cells"].measure.unique())
    sim_subj = subj[subj.condition.isin(got.infants.condition.unique())]
    by_cell = agreement.cells(sim_subj, got.infants, present)
    each, scores = agreement.per_infant(sim_subj, got.infants, present)
    tables = {"ledger": got.ledger, "rows": got.rows, "infants": got.infants, **result,
              "agreement": by_cell, "per_infant": each, "scores": scores}
    if "lab" in got.infants.columns:
        twin_lab = None
        if "sample" in manifest:      # each twin in its infant's lab
            lab_of = dict(zip(got.infants.subject.astype(str), got.infants.lab))
            twin_lab = {k: lab_of.get(str(i)) for k, i in enumerate(manifest["sample"]["twin_of"], 1)}
        tables["labs"] = agreement.labs(sim_subj, got.infants, present, twin_lab)
    for name, df in tables.items():
        atomic_write(out / f"{name}.csv", table_bytes(df))
    cmp.plot(result["cells"], out / "simulated_against_observed.png",
             f"{manifest['paradigm']}: simulated against observed cell means ({Path(args.data).name})")
    agreement.plot(by_cell, out / "by_age.png",
                   f"{manifest['paradigm']}: infants and simulated infants by age ({Path(args.data).name})")
    print(got.text())
    print(cmp.tables_text(result))
    if "labs" in tables:
        print("\nlabs (mixed model, random intercept per lab)\n"
              + tables["labs"].to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    print("\nper infant (mean log-probability of each infant's value)\n"
          + (scores.to_string(index=False, float_format=lambda x: f"{x:.3f}") if len(scores) else "(none)"))
    print(f"wrote {out}/" + ", ".join(f"{n}.csv" for n in tables)
          + ", simulated_against_observed.png, by_age.png", file=sys.stderr)
    return 0


def _read_holdout(args, manifest, ages, measures):
    """`fit --holdout`: the held-out infants, read as --data is read (before the fit, so a
    bad file is refused before any work or output), holding at least one fitted measure."""
    held = _read_data(argparse.Namespace(**{**vars(args), "data": args.holdout}), manifest, ages)
    if not set(measures) & set(held.infants.columns):
        raise InfantsimError(f"--holdout {args.holdout}: no measure of the fit ({', '.join(measures)}) "
                             "is in it; map its columns with --map, as for --data")
    return held


def _holdout(args, held, s, sim, measures, res) -> dict:
    """`fit --holdout`: the fit scored on the held-out infants."""
    from infantsim.analysis import fit as fitting
    infants = held.infants.drop(columns=["age_observed", "trials"], errors="ignore")
    got = fitting.holdout(sim, infants, [m for m in measures if m in infants.columns],
                          res["estimate"], res["n_per_cell"], s["seed"])
    print(f"holdout ({Path(args.holdout).name}, {len(infants)} infants the fit never saw): "
          f"distance {got['distance']:.3f} over {len(got['cells'])} cell means at the estimate, "
          f"{got['distance_unfitted']:.3f} with the study's own settings")
    for r in got["scores"].itertuples():
        print(f"holdout {r.measure}: score {r.score:.2f} (log-probability per infant: model "
              f"{r.model:.3f}, age only {r.age_only:.3f}, chance {r.chance:.3f}, ceiling "
              f"{r.ceiling:.3f})" + (f"; {r.note}" if r.note else ""))
    return {**got, "ledger": held.ledger}


def _write_fit(out: Path, res: dict, rec, got, title: str, held: dict | None = None) -> None:
    """`fit --out`: the estimates, profile, recovery and ledger tables and the profile plot
    (and with --holdout, the held-out cells, scores and ledger)."""
    from infantsim.analysis import fit as fitting
    from ..records import atomic_write, table_bytes
    _writing("no file is half-written; run the same command again")
    _hold(out)
    out.mkdir(parents=True, exist_ok=True)
    written = {**fitting.tables(res, rec), "ledger": got.ledger}
    if held is not None:
        written.update({"holdout": held["cells"], "holdout_scores": held["scores"],
                        "holdout_ledger": held["ledger"]})
    for name, df in written.items():
        atomic_write(out / f"{name}.csv", table_bytes(df))
    fitting.plot_profile(res, out / "profile.png", title)
    print(f"wrote {out}/" + ", ".join(f"{n}.csv" for n in written) + ", profile.png", file=sys.stderr)


@_writer
def cmd_fit(args) -> int:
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
    if args.holdout and Path(args.holdout).resolve() == Path(args.data).resolve():
        raise InfantsimError("--holdout is the --data file; hold out infants the fit does not see")
    check_backend(args.workers, "local", None)
    _cap_workers(args)
    conds = s["conditions"] or list(p.default_conditions)
    manifest = {"paradigm": p.name, **p.record(), "conditions": conds,
                "params": {c: p.parameters({}, c) for c in conds}}
    out = Path(args.out) if args.out else None
    if out is not None:
        from .parts import check_writable
        check_writable(out)
    got = _read_data(args, manifest, s["ages"] or list(p.default_ages))
    data = got.infants.drop(columns=["age_observed", "trials"], errors="ignore")
    measures = [m for m in p.measures if m in data.columns]
    held_in = (_read_holdout(args, manifest, s["ages"] or list(p.default_ages), measures)
               if args.holdout else None)     # read before any line is printed or fit
    print(got.text(), file=sys.stderr)
    if held_in is not None:
        print("holdout " + held_in.text(), file=sys.stderr)
    sim = study_simulator(s, args.workers)
    res = fitting.fit(s, sim, data, measures, free, grid=args.grid)
    for k, v in res["estimate"].items():
        ci = res["interval"][k]
        flag = "; ".join(res["flags"][k])
        print(f"{k}: {v:.4g}, 95% profile interval [{ci[0]:.4g}, {ci[1]:.4g}]"
              + (f" ({flag})" if flag else ""))
    print(f"distance (chi-square over {res['cells']} cell means): {res['distance']:.3f}; "
          f"{res['evaluations']} candidates, {res['n_per_cell']} simulated infants per cell")
    rec = None
    if not args.no_recovery:
        rec = fitting.recovery(s, sim, measures, free, res["estimate"], res["n_per_cell"],
                               s["seed"], args.grid)
        for k, v in rec["estimate"].items():
            ci = rec["interval"][k]
            flag = "; ".join(rec["flags"][k])
            print(f"recovery: data simulated at {k} = {rec['truth'][k]:.4g} fit to {v:.4g} "
                  f"[{ci[0]:.4g}, {ci[1]:.4g}]" + (f" ({flag})" if flag else "") + ": "
                  + ("recovered" if rec["recovered_each"][k] else "not recovered"))
    held = _holdout(args, held_in, s, sim, measures, res) if held_in is not None else None
    if out is not None:
        _write_fit(out, res, rec, got, f"{p.name}: fit to {Path(args.data).name}", held)
    if rec is not None and not rec["recovered"]:
        print("not recovered: the fit cannot be trusted at this design; see the recovery lines",
              file=sys.stderr)
        return 1
    return 0


def cmd_init(args) -> int:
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
        from ..records import manifest_fault, read_manifest
        man = Path(args.source) / "manifest.json"
        if not (man.exists() or man.is_symlink()):
            raise InfantsimError(f"no manifest.json in {args.source}; give a paradigm's "
                                 "results folder, e.g. results/gaze_following")
        manifest = read_manifest(man)
        fault = manifest_fault(manifest)
        if fault is not None:
            raise InfantsimError(f"{man}: {fault}; give the manifest.json a run wrote")
        text = study.from_manifest(manifest)
    _writing("no file is half-written; run the same command again")
    check_writable(path.parent if str(path.parent) else Path("."))
    atomic_write(path, text.encode())
    print(f"wrote {path}; edit it, then: infantsim run {path}", file=sys.stderr)
    return 0


@_writer
def cmd_bench(args) -> int:
    """`infantsim bench`: learners through each paradigm's battery (`infantsim.lab.bench`)."""
    from .. import agents
    from ..records import atomic_write, table_bytes
    from . import bench
    from .parts import check_writable
    specs = args.learner or list(agents.LEARNERS) + sorted(agents._installed())
    for spec in specs:
        agents.load(spec)
    names = args.paradigm or list(registry.paradigms())
    for name in names:
        registry.get(name)
    if args.subjects is not None and args.subjects < 2:
        raise InfantsimError("--subjects must be at least 2")
    out = Path(args.out)
    check_writable(out)
    _cap_workers(args)
    t = bench.bench(specs, names, args.seed, args.workers or 2, args.quick, args.subjects,
                    progress=lambda line: print(line, file=sys.stderr))
    _writing("no file is half-written; run the same command again")
    _hold(out)
    out.mkdir(parents=True, exist_ok=True)
    size = "--quick (4 per cell, first and last age)" if args.quick else (
        f"{args.subjects} per cell" if args.subjects else
        f"each paradigm's default N per cell, at most {bench.BENCH_N}")
    header = f"Seed {args.seed}, {size}; learners: {', '.join(specs)}."
    atomic_write(out / "leaderboard.md", bench.markdown(t, header).encode())
    for name, df in t.items():
        atomic_write(out / f"{name}.csv", table_bytes(df))
    bench.plot(t, out / "leaderboard.png")
    print(f"wrote {out}/leaderboard.md, leaderboard.csv, gaps.csv, effects.csv, agreement.csv, "
          "agreement_summary.csv, leaderboard.png",
          file=sys.stderr)
    return 0


COMMANDS = {"list": cmd_list, "run": cmd_run, "report": cmd_report, "init": cmd_init,
            "power": cmd_power, "compare": cmd_compare, "fit": cmd_fit, "bench": cmd_bench,
            "replicate": cmd_replicate, "demo": cmd_demo, "stimuli": cmd_stimuli,
            "teach": cmd_teach}


def _printable(text: str) -> str:
    """Escape control characters (a user's argument may hold any), so a message stays on
    one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


# Control and format characters (ESC sequences, bidi overrides, lone surrogates of a
# file name's undecodable bytes), escaped on every line the CLI prints; not newline or tab.
_UNPRINTABLE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200b-\u200f"
                          "\u2028-\u202e\u2060-\u206f\ufeff\ufff9-\ufffb\ud800-\udfff]")


class _Terminal:
    """sys.stdout or sys.stderr with control characters escaped (a study file's `out`, a
    condition or a hypothesis name may hold ESC sequences); the stream is `terminal`."""

    def __init__(self, stream):
        self.terminal = stream

    def write(self, text):
        return self.terminal.write(_UNPRINTABLE.sub(lambda m: repr(m.group())[1:-1], text))

    def __getattr__(self, name):
        return getattr(self.terminal, name)


_show_warning = _warnings.showwarning


def _warn(message, category, filename, lineno, file=None, line=None):
    if issubclass(category, InfantsimWarning):
        print(f"infantsim: warning: {_printable(str(message))}", file=sys.stderr)
    else:
        _show_warning(message, category, filename, lineno, file, line)


def _stopped(text: str) -> int:
    for sig in (signal.SIGINT, signal.SIGTERM):     # the line is printed once, whole
        signal.signal(sig, signal.SIG_IGN)
    print(f"infantsim: stopped; {text}", file=sys.stderr)
    return 130


def main(argv: list[str] | None = None) -> int:
    # Ctrl-C and SIGTERM stop any command cleanly, from the first moment (the console
    # script imports nothing heavy before this) and also in the background, where a shell
    # leaves SIGINT ignored. Run in-process (argv given), the caller's handlers come back.
    console = argv is None
    handlers = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    _STOP.update(note="nothing was written", quick=console)
    previous = _warnings.showwarning
    _warnings.showwarning = _warn
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = _Terminal(sys.stdout), _Terminal(sys.stderr)
    try:
        args = build().parse_args(argv)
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
        return _stopped(str(e).removeprefix("stopped; "))
    except KeyboardInterrupt:
        return _stopped(_stop_note())
    finally:
        _warnings.showwarning = previous
        sys.stdout, sys.stderr = streams
        if console:         # a signal while Python exits: still one line, not a traceback
            _STOP.update(note="the command had ended", quick=True)
        else:
            for sig, handler in handlers.items():
                signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
