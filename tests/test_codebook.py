"""The codebook (issue 29): every column a run writes is declared, with its type and
meaning; docs/codebook.md is what `infantsim list codebook` prints; a run writes its own."""

import json
from pathlib import Path

import pandas as pd
import pytest

from infantsim import codebook
from infantsim.lab import registry
from infantsim.lab.runner import batch

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("name", list(registry.paradigms()))
def test_every_column_of_a_default_run_is_declared(name):
    p = registry.get(name)
    age = [p.default_ages[-1]] if p.default_ages else None
    s, t = batch(name, 1, 0, age, list(p.default_conditions), workers=2)
    rows = codebook.rows(p, {}, s.columns, t.columns)
    assert [r[1] for r in rows] == [*s.columns, *t.columns]
    undeclared = [f"{r[0]}:{r[1]}" for r in rows if r[5] == "undeclared"]
    assert not undeclared, undeclared
    assert all(r[2] for r in rows), [r for r in rows if not r[2]]       # every column has a type


def test_the_docs_codebook_is_what_the_command_prints(cli):
    status, out, err = cli("list", "codebook")
    assert status == 0, err
    assert out == (ROOT / "docs" / "codebook.md").read_text(), \
        "regenerate it: infantsim list codebook > docs/codebook.md"
    assert "| subjects.csv | looking_score | number |  | -4 to 4 |" in out      # bounds by a setting


def test_a_run_writes_the_codebook_of_its_own_columns(cli, tmp_path):
    status, _, err = cli("run", "gaze_following", "--subjects", "1", "--age", "12", "--no-accounts",
                         "--no-progress", "--workers", "1", "--out", tmp_path)
    assert status == 0, err
    folder = tmp_path / "gaze_following"
    cb = pd.read_csv(folder / "codebook.csv")
    s, t = pd.read_csv(folder / "subjects.csv"), pd.read_csv(folder / "trials.csv")
    assert list(cb[cb.file == "subjects.csv"].column) == list(s.columns)
    assert list(cb[cb.file == "trials.csv"].column) == list(t.columns)
    assert "codebook.csv" in json.loads((folder / "manifest.json").read_text())["files"]

