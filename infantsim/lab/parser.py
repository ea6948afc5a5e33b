"""The command line's parser, built in one place: the CLI parses with it, and a study file
made from a manifest re-reads the command that made the run with it."""

from __future__ import annotations

import argparse

from ..errors import InfantsimError


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line, exit 2, no usage dump
        raise InfantsimError(f"{message} (see `{self.prog} --help`)")


REPORT_FORMATS = ("md", "csv", "latex", "html", "apa")
# input limits (ours): larger requests are refused in one line before any work; they shape
# no result, only what a command accepts
MAX_GRID = 100                   # N values of one power curve
MAX_POPULATION = 100_000         # simulated infants per cell of a power run
MAX_DRAWS = 20_000_000           # replications x population: the draws held at once (~320 MB)


def build() -> argparse.ArgumentParser:
    p = _Parser(prog="infantsim", description="Simulated developmental imitation experiments "
                "(Shon, Storz, Meltzoff & Rao 2007).")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, required=True)
    for add in (_add_list, _add_run, _add_init, _add_power, _add_compare, _add_fit, _add_bench, _add_report,
                _add_replicate, _add_stimuli, _add_demo, _add_teach):
        add(sub)
    return p


def _add_list(sub) -> None:
    ls = sub.add_parser("list", help="show every paradigm, or one in full",
                        description="Every paradigm with its conditions, ages and measures; "
                        "with a name, that paradigm's settings with their defaults, ranges "
                        "and meanings, and the constants that shape its results with their "
                        "provenance. Example: infantsim list gaze_following")
    ls.add_argument("paradigm", nargs="?", metavar="PARADIGM",
                    help="a paradigm; `learners`: the learners that can be the infant; `codebook`: "
                    "every column of the records (docs/codebook.md)")
    ls.add_argument("--format", choices=("text", "md", "csv"), default="text",
                    help="text (default); md or csv: only the table of the constants that "
                    "shape the age curves, with their provenance (every paradigm's without "
                    "PARADIGM: the table of docs/model.md)")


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
    r.add_argument("--out", default=None,      # None: not given (a study file's out applies)
                   help="output folder (default: results)")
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
    r.add_argument("--learner", default=None, metavar="NAME",
                   help="who is the infant: bayesian (default), random, cloning, an installed "
                   "learner (`infantsim list learners`), package.module:Class or FILE.py:Class")
    r.add_argument("--sample", default=None, metavar="INFANTS.csv",
                   help="simulate one twin per real infant: its condition, at its own age "
                   "(age_months or age_days; per-infant or trial-level rows), instead of "
                   "--subjects x --age x --condition")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a paradigm setting; PARADIGM.KEY=VALUE targets one paradigm")
    r.add_argument("--timeline", default=None, metavar="ONSETS",
                   help="stage onsets and end in months, e.g. --timeline=-3,0,9,18,36")
    r.add_argument("--format", choices=REPORT_FORMATS, default="md",
                   help="format of the full report written to OUT/report.EXT (csv: OUT/tables/); "
                   "a short summary is printed")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--no-accounts", action="store_true",
                   help="do not also run the other accounts of development (experience graded, "
                   "threshold, maturation) for the report's accounts table")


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
    pw.add_argument("--n", default="8:64:8", metavar="LO:HI:STEP",
                    help=f"N per cell (default 8:64:8; at most {MAX_GRID} points, HI at most "
                    f"{MAX_POPULATION // 10:,})")
    pw.add_argument("--replications", type=int, default=1000,
                    help="simulated studies per N (default 1000; replications x population at "
                    f"most {MAX_DRAWS:,}, with --fresh replications x HI at most {MAX_POPULATION:,})")
    pw.add_argument("--out", default="power", metavar="DIR", help="output folder (default power)")
    pw.add_argument("--fresh", action="store_true",
                    help="new infants for every replication (slow), not draws from one population")
    pw.add_argument("--population", type=int, default=500,
                    help="infants per cell in the pooled population (default 500, raised to 10 x "
                    f"the largest N; at most {MAX_POPULATION:,})")
    pw.add_argument("--workers", type=int, default=None, help="worker processes")


def _add_compare(sub) -> None:
    cmp_ = sub.add_parser("compare", help="set the simulated infants beside your own infants' data",
                          description="The same descriptives and tests on the simulated and on "
                          "your infants' data, side by side, with their agreement. Example: "
                          "infantsim compare results/gaze_following --data infants.csv")
    cmp_.add_argument("dir", metavar="RESULTS/PARADIGM")
    cmp_.add_argument("--data", required=True, metavar="FILE.csv",
                      help="one row per infant, or per trial (a trial column): subject, condition, "
                      "age_months (fractional) or age_days, measures")
    _add_data_options(cmp_)
    cmp_.add_argument("--out", default=None, metavar="DIR",
                      help="where the tables and figure go (default RESULTS/PARADIGM/compare)")


def _add_data_options(p) -> None:
    """How an infants' file is read: shared by compare and fit."""
    p.add_argument("--map", action="append", default=[], metavar="COLUMN=NAME",
                   help="rename a column of the file (to subject, condition, age_months, age_days, "
                   "trial or a measure)")
    p.add_argument("--map-file", default=None, metavar="FILE",
                   help="a file of COLUMN=NAME lines, as --map")
    p.add_argument("--age-bins", default=None, metavar="E0,E1,...",
                   help="age bin edges in months, each bin holding one of the run's ages "
                   "(default: each infant at the run's nearest age)")
    p.add_argument("--no-response", action="append", default=[], metavar="VALUE",
                   help="a cell value that means no response (besides an empty cell and NA)")


def _add_bench(sub) -> None:
    b = sub.add_parser("bench", help="learners through each paradigm's battery, side by side",
                       description="Run each learner as the infant through each paradigm's "
                       "battery and write a leaderboard (markdown, CSV, figure). Example: "
                       "infantsim bench --learner bayesian random --quick")
    b.add_argument("--learner", nargs="+", metavar="NAME",
                   help="learners (default: every built-in and installed one)")
    b.add_argument("--paradigm", nargs="+", metavar="P", help="paradigms (default: all)")
    b.add_argument("--quick", action="store_true", help="4 per cell, first and last age")
    b.add_argument("--subjects", type=int, default=None, help="N per cell (default: the paradigm's)")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--workers", type=int, default=None)
    b.add_argument("--out", default="bench", help="output folder (default: bench)")


def _add_fit(sub) -> None:
    ft = sub.add_parser("fit", help="fit one to four settings of a study to infants' data",
                        description="Fit free settings (e.g. an experience rate) so that the "
                        "simulated cell means match the infants'. Example: infantsim fit "
                        "study.toml --data infants.csv --free experience.watched_actions=0.25:4")
    ft.add_argument("file", metavar="STUDY.toml")
    ft.add_argument("--data", required=True, metavar="FILE.csv")
    ft.add_argument("--free", action="append", default=[], metavar="KEY=LOW:HIGH")
    _add_data_options(ft)
    ft.add_argument("--grid", type=int, default=9, help="grid points per free setting (default 9)")
    ft.add_argument("--no-recovery", action="store_true", help="skip the parameter-recovery check")
    ft.add_argument("--holdout", default=None, metavar="FILE.csv",
                    help="score the fitted model on these infants, which the fit never sees "
                    "(read as --data is, with the same --map)")
    ft.add_argument("--workers", type=int, default=None)
    ft.add_argument("--out", default=None, metavar="DIR",
                    help="write estimates.csv, profile.csv, recovery.csv, ledger.csv and profile.png here")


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


def _add_teach(sub) -> None:
    t = sub.add_parser("teach", help="a static site for a class: one explorable page per paradigm",
                       description="Predict, run, compare: one page per paradigm and an index, "
                       "from a grid of simulated infants computed now; works offline from the "
                       "folder. Example: infantsim teach --out site")
    t.add_argument("paradigms", nargs="*", metavar="PARADIGM",
                   help="paradigms (default: all six)")
    t.add_argument("--out", required=True, metavar="DIR")
    t.add_argument("--quick", action="store_true", help="a small grid (for tests)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--workers", type=int, default=None)
    t.add_argument("--no-progress", action="store_true")
