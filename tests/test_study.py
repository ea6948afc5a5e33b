"""docs/study.md, the walkthrough of your own study, run verbatim."""

import contextlib
import io
import re
import shlex
from pathlib import Path

import pandas as pd
import pytest

PAGE = Path(__file__).resolve().parents[1] / "docs" / "study.md"


def _section() -> str:
    return PAGE.read_text()


@pytest.mark.slow
def test_the_docs_walkthrough_runs_verbatim(tmp_path, monkeypatch):
    from infantsim.lab.cli import main
    sec = _section()
    shells = re.findall(r"```sh\n(.*?)```", sec, re.S)
    [toml] = re.findall(r"```toml\n(.*?)```", sec, re.S)
    monkeypatch.chdir(tmp_path)
    lines = [ln for block in shells for ln in block.strip().splitlines()]
    assert lines[0].startswith("infantsim list") and lines[1].startswith("infantsim init")
    printed = {}
    for k, line in enumerate(lines):
        if k == 2:
            Path("study.toml").write_text(toml)          # the edit the README shows
        argv = shlex.split(line)
        assert argv[0] == "infantsim"
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            assert main(argv[1:]) == 0, line
        printed[line] = buf.getvalue()
    apa = printed["infantsim report my_study --format apa"]
    assert "Method. Participants were 64 simulated infants (16 per cell)" in apa
    assert "eyes open > eyes closed at 10 months (" in apa
    assert Path("my_study/gaze_following/subjects.csv").exists()
    summary = pd.read_csv("power/power_summary.csv")
    assert summary.iloc[0]["N for 80%"] > 0
    assert "gaze_following" in Path("again.toml").read_text()


STUDY = """[study]
paradigm = "gaze_following"
seed = 3
out = "small"

[design]
conditions = ["eyes_open", "eyes_closed"]
ages_months = [12.0]
n_per_cell = 4

[settings]
trials = 2

[[hypothesis]]
name = "open beats closed"
measure = "looking_score"
factor = "condition"
levels = ["eyes_open", "eyes_closed"]
direction = "greater"
"""


def test_the_hypotheses_are_reported_in_every_format(tmp_path, monkeypatch):
    from infantsim.analysis.report import report
    from infantsim.lab.cli import main
    monkeypatch.chdir(tmp_path)
    Path("study.toml").write_text(STUDY)
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["run", "study.toml", "--no-progress", "--workers", "1"]) == 0
    for fmt in ("md", "html", "latex", "apa"):
        text = report(Path("small"), fmt)
        assert re.search(r"open beats closed \((not )?supported\)", text), fmt
    report(Path("small"), "csv", Path("tables"))
    hyp = pd.read_csv("tables/hypotheses.csv")
    assert list(hyp["hypothesis"]) == ["open beats closed"] and hyp["n_a"].iloc[0] == 4
