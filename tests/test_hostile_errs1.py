"""A hostile user's analysis inputs (issue 25): infants' CSVs, study files, results folders
and power grids. Each is one line and exit 2 (or a "not computable" row), never a
traceback, a hang or a huge memory use."""

import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from infantsim.lab.cli import main
from helpers import BIN, one_line, refused

SMALL = ["--subjects", "2", "--age", "18", "--workers", "1", "--no-progress"]
DATA = Path(__file__).parent / "data"
HEADER = "subject,condition,age_months,intent_accuracy\n"


def refused_by_process(*argv, timeout=30):
    """The same, in a process of its own (a read that would hang ends in a timeout)."""
    r = subprocess.run([str(BIN), *map(str, argv)], capture_output=True, text=True,
                       timeout=timeout, stdin=subprocess.DEVNULL)
    assert one_line(r.returncode, r.stderr), (argv, r.returncode, r.stderr)
    return r.stderr


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp("done")
    assert main(["run", "maze_world", *SMALL, "--out", str(out)]) == 0
    return out / "maze_world"


def compare(cli, done, text, *extra, name="infants.csv"):
    f = done.parent / name
    f.write_text(text)
    return refused(cli, "compare", done, "--data", f, "--out", done.parent / "cmp", *extra)


def fit(cli, tmp_path, text, *extra):
    f = tmp_path / "infants.csv"
    f.write_text(text)
    return refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--free",
                   "experience.watched_actions=0.25:4", "--no-recovery", *extra)


# ---- infants' CSVs (compare --data, fit --data) -------------------------------------------
@pytest.mark.parametrize("rows,line", [
    ("1,standard,18,0.5,9\n2,standard,18,0.7\n", 2),        # the first row: pandas took it as an index
    ("1,standard,18,0.5\n2,standard,18,0.7,9\n", 3),
])
def test_a_ragged_row_is_refused_naming_its_line(cli, done, tmp_path, rows, line):
    for err in (compare(cli, done, HEADER + rows), fit(cli, tmp_path, HEADER + rows)):
        assert f"line {line}: 5 cells, but the header has 4" in err


@pytest.mark.parametrize("value", ["inf", "-inf", "nan", "NaN", "Infinity"])
def test_nan_and_inf_in_a_measure_are_refused_naming_line_and_column(cli, done, tmp_path, value):
    text = HEADER + "1,standard,18,0.5\n2,standard,18,0.25\n# a comment\n" + f"3,standard,18,{value}\n"
    for err in (compare(cli, done, text), fit(cli, tmp_path, text)):
        assert "line 5, column 4: intent_accuracy" in err and "not a finite number" in err
    # a missing value is an empty cell (or NA)
    f = done.parent / "missing.csv"
    f.write_text(text.replace(value, "") + "4,standard,18,NA\n5,standard,18,1\n")
    status, _, err = cli("compare", done, "--data", f, "--out", done.parent / "cmp")
    assert status == 0, err
    cells = pd.read_csv(done.parent / "cmp" / "cells.csv")
    assert cells.loc[cells.measure == "intent_accuracy", "obs_n"].tolist() == [3]


def test_a_csv_is_read_under_a_size_and_a_row_limit(cli, done):
    from infantsim.analysis.reading import MAX_DATA_BYTES, MAX_DATA_ROWS
    rows = "".join(f"{i},standard,18,0.5\n" for i in range(MAX_DATA_ROWS + 1))
    assert f"more than {MAX_DATA_ROWS:,} rows" in compare(cli, done, HEADER + rows)
    big = HEADER + "# " + "x" * MAX_DATA_BYTES + "\n1,standard,18,0.5\n"
    assert "bytes, more than the" in compare(cli, done, big, name="big.csv")


def test_a_column_named_twice_is_refused(cli, done):
    err = compare(cli, done, HEADER.strip() + ",intent_accuracy\n1,standard,18,0.5,0.5\n")
    assert "appears twice in the header" in err


def test_map_onto_an_existing_column_is_refused(cli, done):
    text = "subject,condition,age_months,intent_accuracy,score\n1,standard,18,0.5,0.25\n"
    err = compare(cli, done, text, "--map", "score=intent_accuracy")
    assert "already has a column 'intent_accuracy'" in err
    err = compare(cli, done, text, "--map", "score=x", "--map", "intent_accuracy=x")
    assert "two columns are mapped to 'x'" in err


def test_a_repeated_free_key_is_refused(cli, tmp_path):
    err = refused(cli, "fit", DATA / "maze_fit.toml", "--data", tmp_path / "none.csv",
                  "--free", "experience.watched_actions=0.25:4",
                  "--free", "experience.watched_actions=1:2")
    assert "given twice" in err


# ---- study files ------------------------------------------------------------------------
STUDY = '[study]\nparadigm = "gaze_following"\n\n[design]\nn_per_cell = 2\n'
HYPOTHESIS = ('\n[[hypothesis]]\nmeasure = "looking_score"\nfactor = "condition"\n'
              'levels = ["eyes_open", "eyes_closed"]\ndirection = "greater"\n')


@pytest.mark.parametrize("text,words", [
    (STUDY + "conditions = [[]]\n", "[design] conditions: expected conditions of gaze_following"),
    ("hypothesis = [5]\n" + STUDY, "[hypothesis]: expected [[hypothesis]] tables"),
    (STUDY + HYPOTHESIS.replace('"looking_score"', "[]"), "[hypothesis] measure: expected a quoted text"),
    (STUDY + HYPOTHESIS.replace('"condition"', '"shoe"'), "factor: expected condition or age_months"),
    (STUDY + HYPOTHESIS.replace('["eyes_open", "eyes_closed"]', "[[1], 2]"), "[hypothesis] levels"),
    (STUDY + HYPOTHESIS + "at = { shoe = 3 }\n", "[hypothesis] at: expected a table of"),
    (STUDY + "ages_months = [" + ", ".join(["9"] * 100_000) + "]\n" + HYPOTHESIS,
     "expected at most 64 ages; got 100,000"),
    (STUDY + "[settings]\nx = " + "[" * 100_000 + "]" * 100_000 + "\n", "nests 100000 levels deep"),
    (STUDY + "[settings]\nx = " + "{a=" * 3000 + "1" + "}" * 3000 + "\n", "more than the 64"),
])
def test_a_malformed_study_file_is_one_line(cli, tmp_path, text, words):
    f = tmp_path / "study.toml"
    f.write_text(text)
    for argv in (["power", f, "--n", "2:4:2", "--replications", "2", "--out", tmp_path / "pw"],
                 ["run", f, "--out", tmp_path / "r"]):
        assert words in refused(cli, *argv)
    assert not (tmp_path / "pw").exists() and not (tmp_path / "r").exists()


def test_a_deeply_nested_sidecar_is_one_line(cli, tmp_path):
    maze = tmp_path / "m.txt"
    maze.write_text((Path(__file__).resolve().parent.parent / "docs" / "tour" / "my_maze.txt").read_text())
    maze.with_suffix(".json").write_text("[" * 100_000 + "]" * 100_000)
    err = refused(cli, "run", "maze_world", *SMALL, "--out", tmp_path / "o", "--set", f"layout={maze}")
    assert "layout sidecar" in err and "levels deep" in err


def test_a_deeply_nested_run_json_is_another_run(cli, tmp_path):
    parts = tmp_path / "o" / "maze_world.parts"
    parts.mkdir(parents=True)
    (parts / "run.json").write_text("[" * 100_000 + "]" * 100_000)
    assert "holds a run with" in refused(cli, "run", "maze_world", *SMALL, "--out", tmp_path / "o")


# ---- results folders (report, init --from) --------------------------------------------
def _copy(done, tmp_path, name, manifest=None, subjects=None):
    """A copy of the run's folder, its manifest or subjects table changed, with the
    tables' hashes recomputed (so only the content is wrong)."""
    d = tmp_path / name
    shutil.copytree(done, d)
    if subjects is not None:
        s = pd.read_csv(d / "subjects.csv", dtype=object)
        changed = subjects(s)
        s = s if changed is None else changed
        s.to_csv(d / "subjects.csv", index=False)
    m = json.loads((d / "manifest.json").read_text())
    m["files"] = {f: hashlib.sha256((d / f).read_bytes()).hexdigest() for f in m["files"]}
    if manifest is not None:
        m = manifest(m)
    (d / "manifest.json").write_text(m if isinstance(m, str) else json.dumps(m))
    return d


def _set(key, value):
    return lambda m: {**m, key: value}


def _drop(key):
    return lambda m: {k: v for k, v in m.items() if k != key}


MANIFESTS = {
    "a list": (lambda m: [1, 2], "holds a list, not a JSON object"),
    "a number": (lambda m: 5, "holds a number, not a JSON object"),
    "no paradigm": (_drop("paradigm"), "has no 'paradigm'"),
    "params a list": (_set("params", [1]), "'params' is not an object"),
    "conditions a text": (_set("conditions", "standard"), "'conditions' is not a non-empty list"),
    "seed a text": (_set("seed", "abc"), "'seed' is not a whole number"),
    "ages of text": (_set("ages", ["a", "b"]), "'ages' is not a non-empty list of ages"),
    "study a number": (_set("study", 5), "'study' is not a study file's text"),
    "command a number": (_set("command", 5), "'command' is not a list of words"),
    "deep": (lambda m: "[" * 100_000 + "]" * 100_000, "nests 100000 levels deep"),
}


@pytest.mark.parametrize("case", list(MANIFESTS))
def test_a_malformed_manifest_is_one_line_for_init_and_report(cli, done, tmp_path, case):
    change, words = MANIFESTS[case]
    d = _copy(done, tmp_path, "r", manifest=change)
    assert words in refused(cli, "init", tmp_path / "again.toml", "--from", d)
    assert words in refused(cli, "report", d)
    assert not (tmp_path / "again.toml").exists()


def test_init_from_a_manifest_of_an_unknown_paradigm_or_condition(cli, done, tmp_path):
    d = _copy(done, tmp_path, "p", manifest=_set("paradigm", "nope"))
    assert "unknown paradigm 'nope'" in refused(cli, "init", tmp_path / "a.toml", "--from", d)
    d = _copy(done, tmp_path, "c", manifest=_set("conditions", ["zzz"]))
    assert "condition 'zzz' is not one of maze_world's" in refused(
        cli, "init", tmp_path / "a.toml", "--from", d)


def _cell(col, row, value):
    def change(s):
        s.loc[row, col] = value
    return change


@pytest.mark.parametrize("change,words", [
    (_cell("age_months", 0, "old"), "row 2: age_months = 'old' is not a number"),
    (_cell("age_months", 1, "99"), "row 3: age_months 99 is not one of the run's ages"),
    (_cell("condition", 1, "zzz"), "row 3: condition 'zzz' is not one of the run's conditions"),
    (_cell("subject", 1, "x"), "row 3: subject is not a whole number"),
    (_cell("subject", 1, "1"), "row 3: subject 1 appears twice"),
    (lambda s: s.drop(columns=["intent_accuracy"]), "subjects.csv lacks intent_accuracy"),
    (lambda s: s.iloc[:0], "subjects.csv has no rows"),
])
def test_report_on_a_subjects_table_edited_with_its_hash_recomputed(cli, done, tmp_path, change,
                                                                  words):
    d = _copy(done, tmp_path, "r", subjects=change)
    assert words in refused(cli, "report", d)


@pytest.mark.parametrize("command,file,kind", [
    ("init", "manifest.json", "fifo"), ("init", "manifest.json", "/dev/zero"),
    ("report", "subjects.csv", "fifo"), ("report", "subjects.csv", "/dev/zero"),
])
def test_report_and_init_read_no_fifo_and_no_device(done, tmp_path, command, file, kind):
    d = _copy(done, tmp_path, "r")
    (d / file).unlink()
    os.mkfifo(d / file) if kind == "fifo" else os.symlink(kind, d / file)
    argv = ["report", d] if command == "report" else ["init", tmp_path / "a.toml", "--from", d]
    assert "is not a regular file" in refused_by_process(*argv)


def test_a_manifest_is_read_under_a_size_limit(cli, done, tmp_path):
    from infantsim.records import MAX_MANIFEST_BYTES
    d = _copy(done, tmp_path, "big", manifest=lambda m: json.dumps(m) + " " * MAX_MANIFEST_BYTES)
    assert "bytes, more than the" in refused(cli, "report", d)
    assert "bytes, more than the" in refused(cli, "init", tmp_path / "a.toml", "--from", d)


def test_report_power_must_name_a_power_folder(cli, done, tmp_path):
    err = refused(cli, "report", done, "--format", "apa", "--power", tmp_path / "nope")
    assert "no power results in" in err
    assert "--format apa" in refused(cli, "report", done, "--power", tmp_path / "nope")


# ---- power: bounded work ----------------------------------------------------------------
@pytest.mark.parametrize("extra,words", [
    (["--population", "1000000"], "--population must be between 1 and 100,000"),
    (["--n", "2:100000:1"], "HI <= 10,000"),
    (["--n", "2:10000:1"], "gives 9,999 values of N, more than 100"),
    (["--population", "100000"], "draws, more than 20,000,000"),
    (["--fresh", "--n", "2:200:2"], "infants per cell, more than 100,000"),
])
def test_power_work_is_bounded(cli, tmp_path, extra, words):
    assert words in refused(cli, "power", DATA / "gaze_power.toml", "--out", tmp_path / "pw", *extra)
    assert not (tmp_path / "pw").exists()


def test_power_help_states_the_bounds(capsys):
    with pytest.raises(SystemExit):
        main(["power", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "at most 100 points, HI at most 10,000" in text and "at most 100,000" in text
    assert "replications x population at most 20,000,000" in text


# ---- degenerate statistical cells -------------------------------------------------------
def _cells(values):
    """Three conditions x four ages x three infants; values(condition, age, i)."""
    rows = [{"condition": c, "age_months": a, "y": values(c, a, i)}
            for c in ("demonstration_target", "baseline", "device") for a in (12.0, 15.0, 18.0, 24.0)
            for i in range(3)]
    return pd.DataFrame(rows)


@pytest.mark.parametrize("values,reason", [
    # latencies only at 18 months (no one acted earlier): one age level left with data
    (lambda c, a, i: float(i) if a == 18 else np.nan, "age_months has one level with data"),
    # every cell constant (the baseline at 0 and the others at their own values)
    (lambda c, a, i: 0.0 if c == "baseline" else a, "no variance within any cell"),
])
def test_a_degenerate_factorial_cell_gives_a_not_computable_row(values, reason):
    from infantsim.analysis.stats import design_tests, factorial_anova
    from infantsim.protocol import Measure
    df = _cells(values)
    [row] = factorial_anova(df, "y", ["condition", "age_months"])
    assert row.test == "none" and row.note == f"not computable: {reason}"
    tests = design_tests(df, [Measure("y", "a latency", "latency")], ["condition", "age_months"])
    assert any(t.note == f"not computable: {reason}" for t in tests)


def test_a_deep_manifest_in_the_out_folder_is_another_run(cli, tmp_path):
    (tmp_path / "o" / "maze_world").mkdir(parents=True)
    (tmp_path / "o" / "maze_world" / "manifest.json").write_text("[" * 100000 + "]" * 100000)
    err = refused(cli, "run", "maze_world", "--subjects", "1", "--age", "18", "--workers", "1",
                  "--no-progress", "--out", tmp_path / "o")
    assert "holds a run" in err


# ---- issue 27's new inputs: age bins, no-response values, mapping files, samples, fit --out
@pytest.mark.parametrize("bins,words", [
    ("", "two or more increasing edges"), ("17", "two or more increasing edges"),
    ("19,17", "two or more increasing edges"), ("17,x", "two or more increasing edges"),
    ("17,inf", "two or more increasing edges"), ("10,12", "holds 0 of the run's ages"),
])
def test_bad_age_bins_are_one_line(cli, done, bins, words):
    assert words in compare(cli, done, HEADER + "1,standard,18,0.5\n", "--age-bins", bins)


def test_a_mapping_file_that_is_not_one(cli, done, tmp_path):
    for text, words in (("\x00\x01", "line 1, column 1"), ("=x\n", "line 1, column 1"),
                        ("a=b\na=c\n", "given twice")):
        m = tmp_path / "m.txt"
        m.write_bytes(text.encode("latin-1"))
        assert words in compare(cli, done, HEADER + "1,standard,18,0.5\n", "--map-file", m), text
    compare(cli, done, HEADER + "1,standard,18,0.5\n", "--map-file", tmp_path / "none.txt")


@pytest.mark.parametrize("text,words", [
    ("", "no rows"),
    ("subject,age_months\na,18\n", "no 'condition' column"),
    ("subject,condition\na,standard\n", "no age column"),
    ("subject,condition,age_months\na,standard,x\n", "line 2, column 3"),
    ("subject,condition,age_months\na,standard,18\na,standard,12\n", "two conditions or ages"),
    ("subject,condition,age_months\na,nonsense,18\n", "no infant can have a twin"),
])
def test_bad_sample_files_are_one_line(cli, tmp_path, text, words):
    f = tmp_path / "sample.csv"
    f.write_text(text)
    err = refused(cli, "run", "maze_world", "--sample", f, "--out", tmp_path / "o")
    assert words in err
    assert not (tmp_path / "o").exists()
    err = refused(cli, "run", "maze_world", "gaze_following", "--sample", f, "--out", tmp_path / "o")
    assert "name one paradigm" in err


def test_fit_out_onto_a_file_is_one_line(cli, tmp_path):
    f = tmp_path / "infants.csv"
    f.write_text(HEADER + "1,standard,3,0.5\n")
    (tmp_path / "taken").write_text("mine")
    refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--free",
            "experience.watched_actions=0.25:4", "--no-recovery", "--out", tmp_path / "taken")
    assert (tmp_path / "taken").read_text() == "mine"


def test_fit_holdout_that_is_the_data_or_missing_is_one_line_before_any_fit(cli, tmp_path):
    f = tmp_path / "infants.csv"
    f.write_text(HEADER + "1,standard,3,0.5\n")
    err = refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--free",
                  "experience.watched_actions=0.25:4", "--no-recovery", "--holdout", f)
    assert "hold out" in err
    refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--free",
            "experience.watched_actions=0.25:4", "--no-recovery", "--holdout", tmp_path / "none.csv")


def test_fit_with_more_free_settings_than_it_searches_is_one_line(cli, tmp_path):
    f = tmp_path / "infants.csv"
    f.write_text(HEADER + "1,standard,3,0.5\n")
    free = [x for k in ("babbling", "watched_actions", "object_play", "watched_goals")
            for x in ("--free", f"experience.{k}=0.5:2")] + ["--free", "intent_trials=1:5"]
    err = refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--no-recovery", *free)
    assert "one to 4" in err


# ---- issue 28's new inputs: learners and the bench; issue 27's variant settings
def test_a_learner_that_cannot_be_found_or_a_bad_bench_is_one_line(cli, tmp_path):
    for spec, says in (("nobody", "unknown learner"), (tmp_path / "none.py:X", "no file"),
                       ("no_such_pkg.mod:X", "no module")):
        err = refused(cli, "run", "maze_world", "--learner", spec, "--out", tmp_path / "o")
        assert says in err, err
    assert not (tmp_path / "o").exists()
    refused(cli, "bench", "--subjects", "1", "--out", tmp_path / "b")
    refused(cli, "bench", "--paradigm", "nowhere", "--out", tmp_path / "b")
    assert not (tmp_path / "b").exists()
    for key in ("geometry=sideways", "response=later", "shift_rate=-1"):
        refused(cli, "run", "gaze_following", "--set", key, "--out", tmp_path / "g")
    refused(cli, "run", "failed_intent", "--set", "free_play=dream", "--out", tmp_path / "f")
    # settings of the Bayesian infant's own looks or rules, with another learner
    err = refused(cli, "run", "gaze_following", "--learner", "random", "--set", "response=hazard",
                  "--out", tmp_path / "g")
    assert "another learner" in err
    err = refused(cli, "run", "failed_intent", "--learner", "cloning", "--set", "protocol=familiarisation",
                  "--set", "development=maturation", "--out", tmp_path / "f")
    assert "another learner" in err
    assert not (tmp_path / "g").exists() and not (tmp_path / "f").exists()


def test_a_holdout_without_the_fits_measures_is_one_line_before_any_fit(cli, tmp_path):
    f, h = tmp_path / "infants.csv", tmp_path / "held.csv"
    f.write_text(HEADER + "1,standard,3,0.5\n")
    h.write_text("subject,condition,age_months,imitation_success\n1,standard,3,0.5\n")
    err = refused(cli, "fit", DATA / "maze_fit.toml", "--data", f, "--free",
                  "experience.watched_actions=0.25:4", "--no-recovery", "--holdout", h)
    assert "no measure of the fit" in err
