"""The README's "Plan your own study" section, run verbatim."""

import contextlib
import io
import re
import shlex
from pathlib import Path

import pandas as pd
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def _section() -> str:
    text = README.read_text()
    return text.split("## Plan your own study", 1)[1].split("\n## ", 1)[0]


@pytest.mark.slow
def test_the_readme_walkthrough_runs_verbatim(tmp_path, monkeypatch):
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
    apa = printed["infantsim report results --format apa"]
    assert "Method. Participants were 64 simulated infants (16 per cell)" in apa
    assert "eyes open > eyes closed at 10 months (" in apa
    assert Path("results/gaze_following/subjects.csv").exists()
    summary = pd.read_csv("power/power_summary.csv")
    assert summary.iloc[0]["N for 80%"] > 0
    assert "gaze_following" in Path("again.toml").read_text()
