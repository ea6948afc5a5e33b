"""The README from the truth: the tour runs as it stands, every quoted output is what its
command prints or writes, and every table says where it comes from.

A quoted output is preceded by one marker line:
- `<!-- from: CMD -->` (or `from (slow): CMD`): CMD, run in a scratch folder holding the
  repository's `docs/` and `tests/data/`, prints or writes (into a `.md` or `.csv` file)
  every line of the block;
- `<!-- file: PATH -->`: the block is that file;
- `<!-- json: PATH -->`: the table is rendered from a benchmark's JSON;
- `<!-- static -->`: documentation, not a measurement (choices, formats, folders).
"""

import importlib.util
import json
import re
import shlex
import shutil
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
MARK = re.compile(r"^<!-- (from|from \(slow\)|file|json|static)(?:: ([^\n]*?))? -->\n"
                  r"((?:```\n.*?\n```)|(?:\|[^\n]*\n)+)", re.M | re.S)
BIN = Path(sys.executable).parent


def blocks():
    return [(m.group(1), m.group(2), m.group(3)) for m in MARK.finditer(README)]


def _lines(block: str) -> list[str]:
    out = []
    for line in block.splitlines():
        if line.startswith("```") or line.strip() in ("", "..."):
            continue
        out.append(_norm(line))
    return out


def _norm(line: str) -> str:
    return re.sub(r"\s+", " ", line.strip())


@lru_cache(maxsize=None)
def _scratch() -> Path:
    import tempfile
    d = Path(tempfile.mkdtemp(prefix="readme-"))
    shutil.copytree(ROOT / "docs", d / "docs")
    shutil.copytree(ROOT / "tests" / "data", d / "tests" / "data")
    return d


@lru_cache(maxsize=None)
def output_of(command: str) -> str:
    """What the command prints, and every report it writes, in the scratch folder."""
    d = _scratch()
    argv = shlex.split(command)
    exe = str(BIN / argv[0]) if (BIN / argv[0]).exists() else argv[0]
    before = {p: p.stat().st_mtime for p in d.rglob("*") if p.is_file()}
    r = subprocess.run([exe] + argv[1:], cwd=d, capture_output=True, text=True, timeout=3000)
    assert r.returncode == 0, f"{command}: exit {r.returncode}\n{r.stderr[-2000:]}"
    written = [p for p in d.rglob("*") if p.is_file() and p.suffix in (".md", ".csv")
               and before.get(p) != p.stat().st_mtime]
    return "\n".join([r.stdout, r.stderr] + [p.read_text() for p in written])


def _check(kind, arg, block):
    if kind == "file":
        assert block.strip("`\n") == (ROOT / arg).read_text().strip("\n"), arg
        return
    if kind == "json":      # benchmarks/results-NAME.json is rendered by bench_NAME.py
        sys.path.insert(0, str(ROOT / "benchmarks"))
        name = "bench_" + Path(arg).stem.removeprefix("results-")
        spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        rendered = [_lines(t) for t in mod.readme_tables(json.loads((ROOT / arg).read_text()))]
        assert _lines(block) in rendered, f"a table from {arg} differs from what it renders"
        return
    have = {_norm(x) for x in output_of(arg).splitlines()}
    missing = [line for line in _lines(block) if line not in have]
    assert not missing, f"{arg} does not print or write:\n" + "\n".join(missing[:5])


FAST = [(k, a, b) for k, a, b in blocks() if k in ("from", "file", "json")]
SLOW = [(k, a, b) for k, a, b in blocks() if k == "from (slow)"]


def test_every_table_says_where_it_comes_from():
    marked = {m.start(3) for m in MARK.finditer(README)}
    lines, pos, unmarked = README.splitlines(keepends=True), 0, []
    prev = ""
    for line in lines:
        if line.startswith("|") and not prev.startswith("|") and pos not in marked:
            unmarked.append(line.strip()[:80])
        prev, pos = line, pos + len(line)
    assert not unmarked, "tables without a marker:\n" + "\n".join(unmarked)


def test_the_tour_runs_as_it_stands():
    tour = README[README.index("## A short tour"):]
    tour = tour[:tour.index("\n## ", 10)]
    commands = [b.strip() for b in re.findall(r"```\n(infantsim .*?)\n```", tour, re.S)]
    assert len(commands) >= 3
    for c in commands:
        output_of(c)


@pytest.mark.parametrize("kind,arg,block", FAST, ids=[f"{k}: {a}"[:60] for k, a, _ in FAST])
def test_quoted_output_is_what_its_command_gives(kind, arg, block):
    _check(kind, arg, block)


@pytest.mark.slow
@pytest.mark.parametrize("kind,arg,block", SLOW, ids=[f"{a}"[:60] for _, a, _ in SLOW])
def test_quoted_output_of_a_long_run_is_what_it_gives(kind, arg, block):
    _check("from", arg, block)


def test_every_test_the_readme_names_exists():
    names = re.findall(r"`tests/(test_\w+\.py)::(\w+)`((?:, `test_\w+`)*)", README)
    assert names
    for module, first, more in names:
        source = (ROOT / "tests" / module).read_text()
        for name in [first] + re.findall(r"`(test_\w+)`", more):
            assert f"def {name}(" in source, f"{module}::{name}"
