"""Real infants' data in, every row accounted for (issue 27): `compare --data` and `fit
--data` read per-infant and trial-level files, fractional ages and age_days, no-response
cells and labs, and write a ledger in which every row read appears."""


import numpy as np
import pandas as pd
import pytest

from infantsim.analysis import intake
from infantsim.errors import InfantsimError
from infantsim.lab import registry
from infantsim.lab.cli import main
from helpers import refused

SMALL = ["--subjects", "2", "--workers", "1", "--no-progress", "--no-accounts"]


def manifest(name="gaze_following", conditions=("eyes_open", "eyes_closed")):
    p = registry.get(name)
    return {"paradigm": p.name, **p.record(), "conditions": list(conditions),
            "params": {c: p.parameters({}, c) for c in conditions}}


def write(tmp_path, text, name="infants.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


@pytest.fixture(scope="module")
def gaze_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("gz")
    assert main(["run", "gaze_following", *SMALL, "--age", "8", "10", "12", "--condition",
                 "eyes_open", "eyes_closed", "--out", str(out)]) == 0
    return out / "gaze_following"


def messy_trials(rng) -> str:
    """A two-lab, trial-level file: ages in days (so fractional months), NA responses, one
    infant in a condition the run does not have, one out of the model's ages, one trial
    given twice."""
    lines = ["subject,lab,age_days,condition,trial,correct"]
    for lab in ("A", "B"):
        for i in range(10):
            age = int(rng.choice([244, 304, 365])) + int(rng.integers(-8, 8))
            cond = ("eyes_open", "eyes_closed")[i % 2]
            if (lab, i) == ("A", 3):
                cond = "eyes_shut"
            if (lab, i) == ("B", 4):
                age = 1300
            for t in range(1, 5):
                v = "NA" if rng.random() < 0.15 else str(int(rng.random() < 0.7))
                lines.append(f"{lab}{i},{lab},{age},{cond},{t},{v}")
    lines.append(lines[1].rsplit(",", 1)[0] + ",1")      # A0's trial 1 again
    return "\n".join(lines) + "\n"


def test_a_messy_trial_level_file_loses_no_row_without_a_line(cli, gaze_run, tmp_path):
    f = write(tmp_path, messy_trials(np.random.default_rng(0)))
    status, out, err = cli("compare", gaze_run, "--data", f, "--map", "correct=prop_correct",
                           "--out", tmp_path / "cmp")
    assert status == 0, err
    read = len(pd.read_csv(f))
    rows = pd.read_csv(tmp_path / "cmp" / "rows.csv")
    assert len(rows) == read and rows.line.is_unique          # every row read, by its line
    led = pd.read_csv(tmp_path / "cmp" / "ledger.csv", dtype={"age bin": str}).set_index("age bin")
    excluded = led.filter(like="excluded:").sum(axis=1)
    assert (led["kept rows"] + excluded == led["rows"]).all()
    assert led.loc["all", "rows"] == read
    assert led.loc["all", "excluded: unknown condition"] == 4
    assert led.loc["all", "excluded: outside the model's ages"] == 4
    assert led.loc["all", "excluded: duplicate"] == 1
    assert led.loc["all", "no response"] == int((pd.read_csv(f).correct.isna()).sum())
    assert "'eyes_shut'" in out and "ledger" in out
    infants = pd.read_csv(tmp_path / "cmp" / "infants.csv")
    assert len(infants) == 18 and set(infants.trials) == {4}
    # the ages in days, to the day, and each at its nearest run age
    assert set(infants.age_months) <= {8.0, 10.0, 12.0}
    assert (abs(infants.age_observed - infants.age_months) < 1.0).all()


def test_no_response_counts_as_the_measure_kind_says():
    assert intake.NO_RESPONSE["proportion"] == 0.0 and intake.NO_RESPONSE["latency"] is None


def test_a_trial_with_no_response_counts_as_no_correct_look(tmp_path):
    text = ("subject,age_months,condition,trial,prop_correct\n"
            "a,10.1,eyes_open,1,1\na,10.1,eyes_open,2,NA\na,10.1,eyes_open,3,none\n"
            "a,10.1,eyes_open,4,1\n")
    got = intake.read(write(tmp_path, text), manifest(), {}, [10.0], no_response=("none",))
    assert got.infants.prop_correct.tolist() == [0.5]
    assert got.ledger.set_index("age bin").loc["all", "no response"] == 2
    # without declaring "none" the cell is not a number: one line, naming line and column
    with pytest.raises(InfantsimError, match=r"line 4, column 5: prop_correct = 'none'"):
        intake.read(write(tmp_path, text), manifest(), {}, [10.0])


def test_fractional_ages_go_to_the_nearest_run_age_and_others_are_named(tmp_path):
    """The new user's file of issue 27: ages such as 10.1 and 9.8 months were dropped
    unless exactly 10.0. Now each is set at the run's age within a month, and an infant
    far from every run age is excluded with its reason."""
    ages = [10.1, 9.8, 12.4, 11.9, 15.0, 9.2]
    text = "subject,age_months,condition,prop_correct\n" + "".join(
        f"s{i},{a},eyes_open,0.5\n" for i, a in enumerate(ages))
    got = intake.read(write(tmp_path, text), manifest(), {}, [10.0, 12.0, 18.0])
    assert got.infants.age_months.tolist() == [10.0, 10.0, 12.0, 12.0, 10.0]
    assert got.rows.set_index("subject").loc["s4", "reason"] == "in no age bin"
    assert "[9, 11) -> 10" in " ".join(got.notes)
    # explicit bins, each holding one run age
    got = intake.read(write(tmp_path, text), manifest(), {}, [10.0, 12.0, 18.0],
                      age_bins=intake.parse_bins("9,11,14,20"))
    assert got.infants.age_months.tolist() == [10.0, 10.0, 12.0, 12.0, 18.0, 10.0]
    with pytest.raises(InfantsimError, match="holds 2 of the run's ages"):
        intake.bins_for([10.0, 12.0], intake.parse_bins("9,13"))


def test_age_days_to_the_day_and_a_duplicate_infant_is_named(tmp_path):
    text = ("subject,age_days,condition,prop_correct\n"
            "a,304,eyes_open,0.75\nb,305,eyes_closed,0.25\na,304,eyes_closed,0.5\n")
    got = intake.read(write(tmp_path, text), manifest(), {}, [10.0])
    assert got.infants.age_observed.tolist() == pytest.approx([304 / 30.44, 305 / 30.44])
    assert got.rows.reason.iloc[2] == "duplicate of line 2"


def test_one_infant_with_two_conditions_is_refused_naming_its_lines(tmp_path):
    text = "subject,age_months,condition,trial,prop_correct\na,10,eyes_open,1,1\na,10,eyes_closed,2,0\n"
    with pytest.raises(InfantsimError, match="lines 2 and 3: subject 'a' has two different condition"):
        intake.read(write(tmp_path, text), manifest(), {}, [10.0])


def test_a_mapping_file(cli, gaze_run, tmp_path):
    data = write(tmp_path, "id,months,cond,correct\na,10.2,eyes_open,0.75\nb,9.9,eyes_closed,0.5\n")
    m = write(tmp_path, "# my lab's names\nid = subject\nmonths=age_months\ncond=condition\n"
              "correct=prop_correct\n", "map.txt")
    status, out, err = cli("compare", gaze_run, "--data", data, "--map-file", m,
                           "--out", tmp_path / "cmp")
    assert status == 0, err
    bad = write(tmp_path, "id = subject\nmonths\n", "bad.txt")
    err = refused(cli, "compare", gaze_run, "--data", data, "--map-file", bad)
    assert "bad.txt, line 2, column 1: expected COLUMN=NAME" in err


def test_a_file_whose_every_row_is_excluded_says_why(cli, gaze_run, tmp_path):
    data = write(tmp_path, "subject,age_months,condition,prop_correct\na,10,eyes_shut,1\nb,20,eyes_open,1\n")
    err = refused(cli, "compare", gaze_run, "--data", data)
    assert "no row is left" in err and "unknown condition 'eyes_shut' (1)" in err
    assert "in no age bin (1)" in err


@pytest.mark.slow
def test_failed_intent_at_six_ages_with_a_baseline_at_zero_writes_every_table(tmp_path):
    """Issue 27: a run at 12-24 months whose baseline cells have no variance ended in a
    statsmodels traceback after subjects.csv was written. Now the cell is "not computable"."""
    argv = ["run", "failed_intent", "--age", "12", "14", "16", "18", "20", "24", "--condition",
            "demonstration_intention", "baseline", "--subjects", "4", "--workers", "2",
            "--no-progress", "--no-accounts", "--out", str(tmp_path)]
    assert main(argv) == 0
    folder = tmp_path / "failed_intent"
    for name in ("subjects.csv", "trials.csv", "manifest.json"):
        assert (folder / name).stat().st_size > 0
    assert (tmp_path / "report.md").read_text().count("|") > 10


def test_twins_live_at_their_infants_ages_to_the_day_whatever_the_workers(cli, tmp_path):
    f = write(tmp_path, messy_trials(np.random.default_rng(1)))
    real = pd.read_csv(f).drop_duplicates("subject")
    tables = []
    for w in ("1", "2"):
        status, _, err = cli("run", "gaze_following", "--sample", f, "--seed", "5", "--workers", w,
                             "--no-progress", "--out", tmp_path / f"w{w}")
        assert status == 0, err
        folder = tmp_path / f"w{w}" / "gaze_following"
        tables.append([(folder / n).read_bytes() for n in ("subjects.csv", "trials.csv")])
    assert tables[0] == tables[1]
    import json
    man = json.loads((tmp_path / "w1" / "gaze_following" / "manifest.json").read_text())
    twins = pd.read_csv(tmp_path / "w1" / "gaze_following" / "subjects.csv")
    kept = real[real.condition.isin(["eyes_open", "eyes_closed"]) & (real.age_days < 24 * 30.44)]
    assert man["sample"]["twin_of"] == kept.subject.tolist()
    assert (np.round(twins.age_months * 30.44).astype(int) == kept.age_days.to_numpy()).all()
    assert (twins.condition.to_numpy() == kept.condition.to_numpy()).all()
    assert any("unknown condition 'eyes_shut'" in n for n in man["sample"]["notes"])
    # compare bins twins and infants alike: each cell holds as many twins as infants
    status, out, err = cli("compare", tmp_path / "w1" / "gaze_following", "--data", f,
                           "--map", "correct=prop_correct", "--out", tmp_path / "cmp")
    assert status == 0, err
    cells = pd.read_csv(tmp_path / "cmp" / "cells.csv")
    assert (cells.sim_n == cells.obs_n).all() and "whole months" in out
    # two labs: the same mixed model for the infants and for their twins, in their labs
    labs = pd.read_csv(tmp_path / "cmp" / "labs.csv")
    assert set(labs.data) == {"infants", "simulated"} and (labs.labs == 2).all()


def test_one_lab_is_not_computable_not_an_error():
    from infantsim.analysis import agreement
    d = pd.DataFrame({"subject": list("abcd"), "lab": "A", "condition": ["x", "y"] * 2,
                      "age_months": 12.0, "m": [1.0, 2.0, 1.5, 2.5]})
    got = agreement.labs(d, d, ["m"], None)
    assert got.note.tolist() == ["not computable: one lab"]


def test_a_sample_run_refuses_a_design_of_its_own(cli, tmp_path):
    f = write(tmp_path, "subject,age_months,condition\na,10,eyes_open\n")
    err = refused(cli, "run", "gaze_following", "--sample", f, "--age", "12", "--out", tmp_path)
    assert "leave out --age" in err
    err = refused(cli, "run", "gaze_following", "--sample", write(tmp_path, "subject,age_months,condition\n"
                  "a,40,eyes_open\n", "old.csv"), "--out", tmp_path)
    assert "no infant can have a twin" in err and "line(s) 2" in err


def test_agreement_scores_a_model_against_chance_age_and_the_infants_own_ceiling():
    """Infants whose counts depend on condition: simulated infants drawn from the same
    distributions score near the ceiling (a score near 1), a model that ignores the
    condition scores lower, and the difference interval covers 0 only for the first."""
    from infantsim.analysis import agreement
    rng = np.random.default_rng(0)

    def draw(n, p_by_cond):
        return pd.DataFrame([{"subject": f"{c}{i}", "condition": c, "age_months": 18.0,
                              "acts": float(rng.binomial(5, p))}
                             for c, p in p_by_cond.items() for i in range(n)])
    infants = draw(60, {"a": 0.8, "b": 0.1})
    same = draw(400, {"a": 0.8, "b": 0.1})
    blind = draw(400, {"a": 0.45, "b": 0.45})
    _, good = agreement.per_infant(same, infants, ["acts"])
    _, bad = agreement.per_infant(blind, infants, ["acts"])
    g, b = good.iloc[0], bad.iloc[0]
    assert g.ceiling > g.chance and g.model > g.age_only + 0.3    # age alone: the pooled conditions
    assert 0.8 <= g.score <= 1.3 and b.score < g.score - 0.3
    near = agreement.cells(same, infants, ["acts"])
    far = agreement.cells(blind, infants, ["acts"])
    assert (near.difference.abs() < far.difference.abs() - 0.5).all()
    assert not ((far.difference_ci_low <= 0) & (far.difference_ci_high >= 0)).any()
    for c in (near, far):
        assert ((c.difference_ci_low <= c.difference) & (c.difference <= c.difference_ci_high)).all()


def test_a_study_file_names_its_sample(cli, tmp_path):
    write(tmp_path, "subject,age_days,condition\na,305,eyes_open\nb,366,eyes_closed\n", "babies.csv")
    study = write(tmp_path, '[study]\nparadigm = "gaze_following"\nout = "res"\n[design]\n'
                  'sample = "babies.csv"\n', "s.toml")
    status, _, err = cli("run", study, "--workers", "1", "--no-progress")
    assert status == 0, err
    twins = pd.read_csv(tmp_path / "res" / "gaze_following" / "subjects.csv")
    assert (np.round(twins.age_months * 30.44).astype(int) == [305, 366]).all()
    bad = write(tmp_path, '[study]\nparadigm = "gaze_following"\n[design]\nsample = "babies.csv"\n'
                'n_per_cell = 4\n', "bad.toml")
    assert "a sample file alone; leave out n_per_cell" in refused(cli, "run", bad)
