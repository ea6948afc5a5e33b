"""The README and the docs from the truth: the tour runs as it stands after the quickstart,
every quoted output is what its command prints or writes, every table says where it comes
from, the docs speak of no issue or commit, and the site builds.

A quoted output is preceded by one marker line:
- `<!-- from: CMD -->` (or `from (slow): CMD`): CMD, run in a scratch folder holding the
  repository's `docs/` and `tests/data/`, prints or writes (into a `.md` or `.csv` file)
  every line of the block;
- `<!-- file: PATH -->`: the block is that file;
- `<!-- json: PATH -->`: the table is rendered from a benchmark's JSON;
- `<!-- static -->`: documentation, not a measurement (choices, formats, folders).
`python tests/refresh_quotes.py` rewrites the quoted lines from the commands' output after
a change (and says which it changed).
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
# every page a reader reads; the codebook is generated whole (tests/test_codebook.py)
PAGES = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").rglob("*.md")
                                      if p.name != "codebook.md")
MARK = re.compile(r"^<!-- (from|from \(slow\)|file|json|static)(?:: ([^\n]*?))? -->\n"
                  r"((?:```\n.*?\n```)|(?:\|[^\n]*\n)+)", re.M | re.S)
BIN = Path(sys.executable).parent
QUICKSTART = "infantsim run"            # the quickstart's main job, as the tour follows it


def page_name(p: Path) -> str:
    return str(p.relative_to(ROOT))


def blocks():
    return [(page_name(p), m.group(1), m.group(2), m.group(3))
            for p in PAGES for m in MARK.finditer(p.read_text())]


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


def missing_lines(kind, arg, block) -> list[str]:
    """The block's lines its source does not give (empty: the block is true)."""
    if kind == "file":
        return [] if block.strip("`\n") == (ROOT / arg).read_text().strip("\n") else [arg]
    if kind == "json":      # benchmarks/results-NAME.json is rendered by bench_NAME.py
        sys.path.insert(0, str(ROOT / "benchmarks"))
        name = "bench_" + Path(arg).stem.removeprefix("results-")
        spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        rendered = [_lines(t) for t in mod.readme_tables(json.loads((ROOT / arg).read_text()))]
        return [] if _lines(block) in rendered else [f"a table from {arg}"]
    have = {_norm(x) for x in output_of(arg).splitlines()}
    return [line for line in _lines(block) if line not in have]


def _check(kind, arg, block):
    missing = missing_lines(kind, arg, block)
    assert not missing, f"{arg} does not print or write:\n" + "\n".join(missing[:5])


def tour_commands() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    tour = readme[readme.index("## A five-minute tour"):]
    tour = tour[:tour.index("\n## ", 10)]
    return [b.strip() for b in re.findall(r"```\n(infantsim .*?)\n```", tour, re.S)]


FAST = [b for b in blocks() if b[1] in ("from", "file", "json")]
SLOW = [b for b in blocks() if b[1] == "from (slow)"]


@pytest.mark.parametrize("page", PAGES, ids=page_name)
def test_every_table_says_where_it_comes_from(page):
    text = page.read_text()
    marked = {m.start(3) for m in MARK.finditer(text)}
    pos, unmarked, prev, fence = 0, [], "", False
    for line in text.splitlines(keepends=True):
        fence ^= line.startswith("```")
        if not fence and line.startswith("|") and not prev.startswith("|") and pos not in marked:
            unmarked.append(line.strip()[:80])
        prev, pos = line, pos + len(line)
    assert not unmarked, "tables without a marker:\n" + "\n".join(unmarked)


@pytest.mark.parametrize("page", PAGES, ids=page_name)
def test_no_page_tells_history(page):
    """History (issue numbers, commits) belongs in CHANGELOG.md, not in the docs."""
    text = MARK.sub("", page.read_text())          # a benchmark's table names its base commit
    said = re.findall(r"[^.\n]*\b(?:issues? \d+|commit [0-9a-f]{7,}|[0-9a-f]{7,40}\b(?= is| was))"
                      r"[^.\n]*", text, re.I)
    assert not said, "\n".join(said[:5])


def test_the_tour_runs_as_it_stands():
    commands = tour_commands()
    assert len(commands) >= 5
    outs = {shlex.split(c)[shlex.split(c).index("--out") + 1] for c in commands
            if "--out" in shlex.split(c) and shlex.split(c)[1] == "run"}
    assert "results" not in outs               # the quickstart's folder is left as it is
    for c in commands:
        output_of(c)


@pytest.mark.slow
def test_the_tour_runs_after_the_quickstart():
    """In one folder, in the reader's order: the quickstart's main job, then the tour."""
    output_of(QUICKSTART)
    for c in tour_commands():
        output_of(c)


@pytest.mark.parametrize("page,kind,arg,block", FAST, ids=[f"{p}: {a}"[:70] for p, k, a, _ in FAST])
def test_quoted_output_is_what_its_command_gives(page, kind, arg, block):
    if page == "README.md":
        for c in tour_commands():          # the tour's outputs are its own, in its order
            output_of(c)
    _check(kind, arg, block)


@pytest.mark.slow
@pytest.mark.parametrize("page,kind,arg,block", SLOW, ids=[f"{p}: {a}"[:70] for p, _, a, _ in SLOW])
def test_quoted_output_of_a_long_run_is_what_it_gives(page, kind, arg, block):
    _check("from", arg, block)


def test_every_test_the_docs_name_exists():
    text = "\n".join(p.read_text() for p in PAGES)
    names = re.findall(r"`tests/(test_\w+\.py)::(\w+)`((?:, `test_\w+`)*)", text)
    assert names
    for module, first, more in names:
        source = (ROOT / "tests" / module).read_text()
        for name in [first] + re.findall(r"`(test_\w+)`", more):
            assert f"def {name}(" in source, f"{module}::{name}"


def test_the_docs_site_builds_strictly(tmp_path):
    """`mkdocs build --strict`: every page in the navigation, every link and anchor found."""
    mkdocs = shutil.which("mkdocs", path=str(BIN)) or shutil.which("mkdocs")
    if mkdocs is None:
        pytest.skip("mkdocs is not installed (pip install '.[test]' installs it)")
    r = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert (tmp_path / "site" / "index.html").exists()
