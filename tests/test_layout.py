"""The house: imports point one way, no import circle, one installed namespace, the docs' API snippet."""

import ast
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {"infantsim": "infantsim", "paradigms": "infantsim.paradigms",
           "analysis": "infantsim.analysis", "stimuli": "infantsim.stimuli"}
# what each part may import: the model (core) nothing of ours, the lab everything
ALLOWED = {"core": {"core"}, "stimuli": {"core", "stimuli"}, "analysis": {"core", "analysis"},
           "paradigms": {"core", "stimuli", "analysis", "paradigms"},
           "lab": {"core", "stimuli", "analysis", "paradigms", "lab"}}


def part(module: str) -> str | None:
    bits = module.split(".")
    if bits[0] != "infantsim":
        return None
    return bits[1] if len(bits) > 1 and bits[1] in ALLOWED else "core"


def modules():
    for folder, package in FOLDERS.items():
        for f in sorted((ROOT / folder).rglob("*.py")):
            rel = list(f.relative_to(ROOT / folder).with_suffix("").parts)
            is_pkg = rel[-1] == "__init__"
            name = ".".join([package] + (rel[:-1] if is_pkg else rel))
            yield f, name, is_pkg


def imported(tree, name: str, is_pkg: bool):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            yield target
            yield from (f"{target}.{a.name}" for a in node.names)


def test_imports_point_one_way_and_nothing_imports_the_lab():
    wrong = []
    for f, name, is_pkg in modules():
        mine = part(name)
        for target in imported(ast.parse(f.read_text()), name, is_pkg):
            theirs = part(target or "")
            if theirs is not None and theirs not in ALLOWED[mine]:
                wrong.append(f"{f.relative_to(ROOT)} ({mine}) imports {target} ({theirs})")
    assert not wrong, "\n".join(wrong)


def test_every_package_folder_is_installed_under_infantsim():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {name for _, name, is_pkg in modules() if is_pkg}
    assert found == listed
    assert {k: v for k, v in config["package-dir"].items()} == {
        v: k for k, v in FOLDERS.items() if k != "infantsim"}


def _python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True,
                          timeout=300)


def test_a_folder_with_its_own_analysis_py_still_runs_infantsim(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    r = _python("import analysis", empty)
    assert r.returncode != 0 and "No module named 'analysis'" in r.stderr   # ours is not top-level
    (tmp_path / "analysis.py").write_text("MINE = True\n")                  # a psychologist's own
    readme = (ROOT / "docs" / "api.md").read_text()
    snippet = re.search(r"```python\n(.*?)```", readme, re.S).group(1)
    r = _python("import analysis\nassert analysis.MINE\n" + snippet
                + "import infantsim.analysis.stats\nassert analysis.MINE\nprint('ok')", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "imitation_success" in r.stdout and r.stdout.strip().endswith("ok")


@pytest.mark.slow
def test_pip_install_puts_only_infantsim_into_site_packages(tmp_path):
    import shutil
    source, target = tmp_path / "source", tmp_path / "site"     # setuptools builds in-tree
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "*.egg-info", "results", "__pycache__", ".pytest_cache"))
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(target), str(source)], check=True, timeout=600)
    top = {p.name for p in target.iterdir() if not p.name.endswith(".dist-info")} - {"bin"}
    assert top == {"infantsim"}
    for sub in ("paradigms", "analysis", "stimuli", "lab"):
        assert (target / "infantsim" / sub / "__init__.py").exists()
    assert (target / "infantsim" / "stimuli" / "layouts" / "paper.txt").exists()


def test_no_function_is_over_60_lines():
    long = []
    for f, name, _ in modules():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 60:
                    long.append(f"{f.relative_to(ROOT)}:{node.lineno} {node.name} ({n} lines)")
    assert not long, "\n".join(long)


def test_no_import_circle():
    """No module reaches itself through our imports (those inside functions included):
    each job has one home that the others import."""
    graph = {}
    for f, name, is_pkg in modules():
        if not is_pkg:
            graph[name] = {t for t in imported(ast.parse(f.read_text()), name, is_pkg)}
    graph = {m: {t for t in ts if t in graph and t != m} for m, ts in graph.items()}
    circles = []
    for start in graph:                  # a path back to the start, by depth-first search
        stack, seen = [(start, [start])], set()
        while stack:
            node, path = stack.pop()
            for nxt in graph[node]:
                if nxt == start:
                    circles.append(" -> ".join(path + [start]))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, path + [nxt]))
    assert not circles, "\n".join(sorted(set(circles))[:5])


def test_each_analysis_module_does_one_job_in_under_400_lines():
    long = [f"{f.name}: {n}" for f in sorted((ROOT / "analysis").glob("*.py"))
            if (n := len(f.read_text().splitlines())) > 400]
    assert not long, long
