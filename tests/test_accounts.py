"""The accounts table (issue 26): experience (graded), experience (threshold) and
maturation, run on the same subjects and compared against the published cell means."""

import json
import re
import math

import numpy as np
import pandas as pd
import pytest

from infantsim.analysis import account_tables, accounts
from infantsim.analysis.accounts import Account, compare_accounts
from infantsim.protocol import Design, Measure, Published


def _subjects(means_by_cell, n=20, seed=0):
    """Synthetic subjects: per (condition, age) a normal sample around the given mean."""
    rng = np.random.default_rng(seed)
    rows, k = [], 0
    for (cond, age), mean in means_by_cell.items():
        for _ in range(n):
            k += 1
            rows.append({"subject": k, "seed": 1000 + k, "condition": cond, "age_months": age,
                         "score": mean + rng.normal(0, 0.5)})
    return pd.DataFrame(rows)


DESIGN = Design(measures=(Measure("score", "a score"),), published=(
    Published("score", 3.0, "E", condition="a", age_months=18.0, source="X", n=10),
    Published("score", 1.0, "E", condition="b", age_months=18.0, source="X", n=10),
    Published("score", 2.0, "E", condition="c", age_months=18.0, source="X", n=10),  # no group
    Published("score", "a description", "E", source="X"),
))


def test_rmse_and_likelihood_come_from_the_records_in_the_right_order():
    near = _subjects({("a", 18.0): 3.1, ("b", 18.0): 1.1})
    far = near.assign(score=near["score"] + np.where(near["condition"] == "a", -1.5, 1.0))
    res = compare_accounts(DESIGN, {"near": near, "far": far}, "near", seed=3, paradigm="p")
    rows = {r["account"]: r for r in res["rows"]}
    # the RMSE is the records' own: sqrt of the mean squared gap of the cell means
    for name, df in (("near", near), ("far", far)):
        m = df.groupby("condition")["score"].mean()
        want = math.sqrt(((m["a"] - 3.0) ** 2 + (m["b"] - 1.0) ** 2) / 2)
        assert rows[name]["rmse"] == pytest.approx(want)
        lo, hi = rows[name]["rmse_ci"]
        assert lo <= rows[name]["rmse"] <= hi
    assert rows["near"]["rmse"] < rows["far"]["rmse"]
    assert rows["far"]["d_rmse"] > 0 and rows["far"]["d_rmse_ci"][0] > 0     # paired CI
    assert res["likelihood"]
    assert rows["near"]["loglik"] > rows["far"]["loglik"]
    dl = rows["far"]["loglik"] - rows["near"]["loglik"]
    assert rows["far"]["d_aic"] == pytest.approx(-2 * dl)
    assert rows["far"]["log10_bf"] == pytest.approx(dl / math.log(10))
    assert rows["near"]["d_aic"] == 0
    # the cell with no simulated group and the description are listed, not dropped
    unused = dict(res["unused"])
    assert unused["score: c, age 18"] == "no simulated group of this run"
    assert "a description" in unused["score: all groups"]
    assert [c["cell"] for c in res["cells"]] == ["score: a, age 18", "score: b, age 18"]
    # seeded: the same records give the same intervals
    again = compare_accounts(DESIGN, {"near": near, "far": far}, "near", seed=3, paradigm="p")
    assert again["rows"][1]["rmse_ci"] == res["rows"][1]["rmse_ci"]
    head, body = account_tables.table_rows(res)
    assert len(body) == 2 and body[0][0] == "near (default)" and body[0][2] == "40"
    assert "score: a, age 18" in body[1][3]
    assert "Against the 2 published cell means" in account_tables.apa_sentence(res, "p")


def test_without_n_the_table_gives_rmse_only_and_says_so():
    design = Design(measures=DESIGN.measures, published=(
        Published("score", 3.0, "S", condition="a", age_months=18.0, source="X"),))
    df = _subjects({("a", 18.0): 2.0})
    res = compare_accounts(design, {"x": df, "y": df.assign(score=df.score + 1)}, "x")
    assert not res["likelihood"] and "RMSE only" in res["note"]
    assert "loglik" not in res["rows"][0]
    assert res["rows"][1]["rmse"] < res["rows"][0]["rmse"]
    assert "RMSE only" in account_tables.apa_sentence(res, "p")


def test_a_paradigm_with_no_published_data_says_so():
    design = Design(measures=DESIGN.measures, published=(
        Published("score", "reaches the goal (Fig. 4a)", "E", source="X"),))
    res = compare_accounts(design, {"x": _subjects({("a", 0.0): 1.0})}, "x")
    assert res["rows"] == [] and "no published group mean" in res["note"]
    from infantsim.analysis.formats import account_sections as _account_sections
    (kind, _, head, body), = _account_sections(res)
    assert kind == "accounts" and head == ["note"] and "no published group mean" in body[0][0]
    bare = compare_accounts(Design(measures=DESIGN.measures), {"x": _subjects({("a", 0.0): 1.0})}, "x")
    assert "cites none" in bare["note"]


# ---- through the CLI: the accounts run beside the main run --------------------------
TODAY = accounts.ACCOUNTS      # graded (the default, gate=bayes), threshold, maturation


SMALL = ["--workers", "1", "--no-progress", "--seed", "2"]


@pytest.fixture(scope="module")
def battery(tmp_path_factory):
    """The maze, failed intent and gaze, one infant per group, under the three accounts."""
    from infantsim.lab.cli import main
    out = tmp_path_factory.mktemp("accounts") / "r"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(accounts, "ACCOUNTS", TODAY)
        for argv in (["maze_world", "--age", "12"],
                     ["failed_intent", "--age", "18", "--condition", "demonstration_target", "baseline"],
                     ["gaze_following", "--age", "12", "--condition", "eyes_open", "eyes_closed"]):
            assert main(["run", *argv, "--subjects", "1", "--out", str(out), *SMALL]) == 0
        yield out


def _section(md, p):
    return md.split(f"## {p}:")[1].split("\n## ")[0]


def test_report_shows_the_accounts_table_for_maze_failed_intent_and_gaze(cli, battery, monkeypatch):
    monkeypatch.setattr(accounts, "ACCOUNTS", TODAY)
    st, md, err = cli("report", battery)
    assert st == 0, err
    for p in ("maze_world", "failed_intent", "gaze_following"):
        assert "Accounts against the infant data" in _section(md, p), p
    fi = _section(md, "failed_intent")
    for name in ("experience (graded) (default)", "experience (threshold)", "maturation"):
        assert f"| {name} |" in fi
    assert "log-likelihood of the published cell means" in fi
    # Brooks & Meltzoff (2002) carry an N (48 per condition, read from 32 per age): a likelihood
    assert "log-likelihood of the published cell means" in _section(md, "gaze_following")
    assert "no published group mean applies" in _section(md, "maze_world")
    # what `run` wrote is what `report` gives
    assert "Accounts against the infant data" in _section((battery / "report.md").read_text(),
                                                          "gaze_following")


def test_every_report_format_has_the_accounts_table(cli, battery, monkeypatch):
    monkeypatch.setattr(accounts, "ACCOUNTS", TODAY)
    for fmt, word in (("html", re.compile(r"<caption>Table \d+\. Accounts against the infant data")),
                      ("latex", "Accounts against the infant data"),
                      ("apa", "published cell means of failed_intent, the accounts ranked")):
        st, text, err = cli("report", battery, "--format", fmt)
        assert st == 0 and (word.search(text) if hasattr(word, "search") else word in text), (fmt, err)
    st, _, err = cli("report", battery, "--format", "csv")
    acc = pd.read_csv(battery / "tables" / "accounts.csv")
    assert set(acc.paradigm) == {"failed_intent", "gaze_following"} and len(acc) == 6


def test_the_table_reads_the_account_records_which_are_paired(battery):
    from infantsim.analysis.accounts import account_table
    from infantsim.records import load_paradigm
    man = json.loads((battery / "failed_intent" / "manifest.json").read_text())
    entries = {e["name"]: e for e in man["accounts"]}
    assert entries["experience (graded)"]["records"] == "."        # the default: the main run
    assert [e["name"] for e in man["accounts"]] == [a.name for a in TODAY]
    main = pd.read_csv(battery / "failed_intent" / "subjects.csv")
    for name in ("experience (threshold)", "maturation"):
        folder = battery / "failed_intent" / entries[name]["records"]
        other = pd.read_csv(folder / "subjects.csv")
        assert list(other.subject) == list(main.subject) and list(other.seed) == list(main.seed)
    mat = pd.read_csv(battery / "failed_intent" / entries["maturation"]["records"] / "subjects.csv")
    m = mat.groupby("condition")["target_acts"].mean()
    want = math.sqrt(((m["demonstration_target"] - 3.8) ** 2 + (m["baseline"] - 0.9) ** 2) / 2)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(accounts, "ACCOUNTS", TODAY)
        res = account_table(battery / "failed_intent", *load_paradigm(battery / "failed_intent")[:2])
    row = next(r for r in res["rows"] if r["account"] == "maturation")
    assert row["rmse"] == pytest.approx(want) and row["n"] == 2
    unused = dict(res["unused"])      # the published cells the run has no group for: listed
    assert unused["target_acts: demonstration_intention, age 18"] == "no simulated group of this run"


def test_main_records_are_the_same_bytes_with_or_without_the_accounts(cli, tmp_path, monkeypatch):
    args = ["run", "gaze_following", "--age", "12", "--subjects", "1", "--condition", "eyes_open",
            "eyes_closed", *SMALL]
    assert cli(*args, "--out", tmp_path / "with")[0] == 0
    assert (tmp_path / "with" / "gaze_following.accounts" / "maturation").is_dir()
    assert cli(*args, "--out", tmp_path / "without", "--no-accounts")[0] == 0
    assert not (tmp_path / "without" / "gaze_following.accounts").exists()
    assert "not run with this run" in (tmp_path / "without" / "report.md").read_text()
    for f in ("subjects.csv", "trials.csv"):
        assert ((tmp_path / "with" / "gaze_following" / f).read_bytes()
                == (tmp_path / "without" / "gaze_following" / f).read_bytes())


def test_account_runs_resume_and_refuse_like_the_main_run(cli, tmp_path, monkeypatch):
    monkeypatch.setattr(accounts, "ACCOUNTS", TODAY)
    out = tmp_path / "r"
    args = ["run", "gaze_following", "--age", "12", "--subjects", "1", "--condition", "eyes_open",
            "eyes_closed", "--out", out, *SMALL]
    assert cli(*args)[0] == 0
    threshold = out / "gaze_following.accounts" / "threshold" / "gaze_following"
    man = json.loads((threshold / "manifest.json").read_text())
    assert man["account"] == "experience (threshold)"
    assert set(man["files"]) == {"subjects.csv", "trials.csv", "codebook.csv"}
    assert all(p["gate"] == "evidence" for p in man["params"].values())
    st, _, err = cli(*args)
    assert st == 0 and "gaze_following (experience (threshold)): all 2 subjects are already" in err
    # another definition of an account is another run: refused without --overwrite
    changed = Account("experience (threshold)", "threshold", {"development": "experience",
                                                               "gate": "evidence", "usable_evidence": "2"})
    monkeypatch.setattr(accounts, "ACCOUNTS", (TODAY[0], changed, TODAY[2]))
    st, _, err = cli(*args)
    assert st == 2 and "usable_evidence=2" in err and "--overwrite" in err
    monkeypatch.setattr(accounts, "ACCOUNTS", TODAY)
    (out / "gaze_following.accounts" / "threshold" / "notes.txt").write_text("mine")
    st, _, err = cli(*args)
    assert st == 2 and "notes.txt" in err and "not infantsim's" in err
