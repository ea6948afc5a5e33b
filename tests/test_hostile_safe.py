"""A hostile user, part "safe": a signal at any moment is one line and a clean stop, on the
local pool and on Dask, and a resume completes byte-identical; no CSV cell the toolkit
writes is a spreadsheet formula; no terminal line carries control characters; Markdown
carries no raw HTML."""

import csv
import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from infantsim.lab.cli import main
from helpers import BIN, one_line

TINY = ["--subjects", "1", "--age", "18", "--workers", "1", "--no-progress"]
# long enough (a few seconds) that a signal at 0.1 to 1 s lands before the end
SIGNALLED = ["run", "maze_world", "--subjects", "8", "--age", "18", "--workers", "2", "--no-progress"]
TABLES = ("maze_world/subjects.csv", "maze_world/trials.csv", "report.md")


# ---- signals at any moment -----------------------------------------------------------
@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "o"
    assert main([*SIGNALLED, "--out", str(out)]) == 0
    return {t: (out / t).read_bytes() for t in TABLES}


def _has_dask():
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        return False
    return True


def _start(out: Path, backend: str, *extra: str):
    return subprocess.Popen([str(BIN), *SIGNALLED, "--backend", backend, "--out", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _stopped_cleanly(proc, sig) -> str:
    """Send `sig` to the run's whole process group (as a terminal's Ctrl-C does); it ends
    with exit 130 and exactly one line on stderr, `infantsim: stopped; ...`."""
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=120)
    return _one_stop_line(proc.returncode, err)


def _one_stop_line(status, err) -> str:
    lines = [x for x in err.splitlines() if x.strip()]
    assert "Traceback" not in err and status == 130, (status, err[-2000:])
    assert len(lines) == 1 and lines[0].startswith("infantsim: stopped; "), err[-2000:]
    return lines[0]


def _resumes_whole(out: Path, uninterrupted) -> None:
    # the resume runs on the local pool: the backend is not part of a run's key
    assert main([*SIGNALLED, "--out", str(out)]) == 0
    for t in TABLES:
        assert (out / t).read_bytes() == uninterrupted[t], t
    assert not (out / "maze_world.parts").exists()


def _signal_at(tmp_path, uninterrupted, sig, after, backend, tries):
    if backend == "dask" and not _has_dask():
        pytest.skip("dask.distributed is not installed")
    retries = 0
    for i in range(tries):
        out = tmp_path / f"try{i}"
        while True:
            proc = _start(out, backend)
            time.sleep(after)
            assert proc.poll() is None, "the run ended before the signal; make it longer"
            os.killpg(proc.pid, sig)
            _, err = proc.communicate(timeout=120)
            # Python itself takes 60-120 ms to start on a loaded 2-core machine (its site
            # module, the venv's path hooks); a signal before it runs the package's first
            # line (which installs the handlers) ends it as any Python program, before
            # anything of infantsim ran: tried again, but only now and then
            if after < 0.2 and _before_the_package(proc.returncode, err, sig) \
                    and retries < 1 + tries // 5:
                retries += 1
                continue
            break
        _one_stop_line(proc.returncode, err)
        _resumes_whole(out, uninterrupted)


def _before_the_package(status, err, sig) -> bool:
    """Whether the signal ended Python before any file of the infantsim package ran:
    killed by SIGTERM with no output, or a KeyboardInterrupt traceback with no frame in
    the package (only Python's startup and the console script's import line)."""
    if status == -sig and not err:
        return True
    frames = re.findall(r'File "([^"]+)"', err)
    return sig == signal.SIGINT and "KeyboardInterrupt" in err and bool(frames) \
        and not any(f"{os.sep}infantsim{os.sep}" in f for f in frames)


MATRIX = [(sig, after, backend) for backend in ("local", "dask")
          for sig in (signal.SIGINT, signal.SIGTERM) for after in (0.1, 0.3, 0.5, 1.0)]
IDS = [f"{b}-{s.name}-{a}s" for s, a, b in MATRIX]


# one try each in the default run; 0.3 and 0.5 s (the same phases as 0.1 and 1 s on this
# machine: the imports) only with -m slow, to keep the default run short
@pytest.mark.parametrize("sig,after,backend", [
    pytest.param(*m, marks=[pytest.mark.slow] if m[1] in (0.3, 0.5) else []) for m in MATRIX], ids=IDS)
def test_a_signal_at_any_moment_is_one_line_and_the_resume_is_whole(tmp_path, uninterrupted,
                                                                    sig, after, backend):
    _signal_at(tmp_path, uninterrupted, sig, after, backend, tries=1)


@pytest.mark.slow
@pytest.mark.parametrize("sig,after,backend", MATRIX, ids=IDS)
def test_a_signal_at_any_moment_ten_times(tmp_path, uninterrupted, sig, after, backend):
    _signal_at(tmp_path, uninterrupted, sig, after, backend, tries=10)


def test_dask_is_stopped_through_its_client_while_it_works(tmp_path, uninterrupted):
    # Ctrl-C reached the workers too, which printed their KeyboardInterrupt tracebacks
    if not _has_dask():
        pytest.skip("dask.distributed is not installed")
    out = tmp_path / "o"
    proc = _start(out, "dask", "--workers", "1")          # one worker starts soonest
    t0 = time.time()
    while not list((out / "maze_world.parts").glob("subject-*.part")):
        assert proc.poll() is None and time.time() - t0 < 120, "no part appeared"
        time.sleep(0.02)
    line = _stopped_cleanly(proc, signal.SIGINT)
    assert "maze_world subjects are saved in" in line
    _resumes_whole(out, uninterrupted)


def test_dask_stopped_while_its_workers_start(tmp_path, uninterrupted):
    # a worker process that is still importing when Ctrl-C reaches the process group
    # printed a KeyboardInterrupt traceback, and the cluster failed to start ("Nanny
    # failed to start", exit 2)
    psutil = pytest.importorskip("psutil")
    if not _has_dask():
        pytest.skip("dask.distributed is not installed")
    out = tmp_path / "o"
    proc = _start(out, "dask", "--workers", "1")
    t0 = time.time()

    def spawning():
        for kid in psutil.Process(proc.pid).children(recursive=True):
            try:
                if "spawn_main" in " ".join(kid.cmdline()):
                    return True
            except psutil.Error:            # it ended meanwhile
                pass
        return False
    while not spawning():
        assert proc.poll() is None and time.time() - t0 < 120, "no Dask worker started"
        time.sleep(0.005)
    line = _stopped_cleanly(proc, signal.SIGINT)
    assert "maze_world subjects are saved in" in line or "nothing was written" in line
    _resumes_whole(out, uninterrupted)


def test_the_console_script_installs_its_handlers_before_numpy(tmp_path):
    # importing the CLI as the console script does, numpy is not yet loaded and Ctrl-C
    # and SIGTERM already stop it with one line
    probe = ("import sys, signal; sys.modules['__main__'].__file__ = '/x/infantsim'; "
             "import infantsim.lab.cli as c; "
             "print('numpy' in sys.modules, all(signal.getsignal(s) is c._on_signal "
             "for s in (signal.SIGINT, signal.SIGTERM)))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert r.stdout.split() == ["False", "True"], r.stdout + r.stderr
    import infantsim                        # the package's names stay importable
    from infantsim import DEFAULT_TIMELINE, InfantsimError, Learner, Schedule  # noqa: F401
    assert set(infantsim.__all__) <= set(dir(infantsim))


# ---- CSV cells are no formulas (OWASP CSV injection) ---------------------------------
def _unsafe_cells(folder: Path) -> list:
    """Every cell of every CSV under `folder` that a spreadsheet would read as a formula."""
    bad = []
    for path in sorted(Path(folder).rglob("*.csv")):
        with open(path, newline="") as f:
            for row in csv.reader(f):
                for c in row:
                    if c[:1] in ("=", "+", "-", "@", "\t", "\r"):
                        try:
                            float(c)
                        except ValueError:
                            bad.append((path.name, c))
    return bad


def test_safe_cell_escapes_what_starts_a_formula_and_keeps_numbers():
    from infantsim.records import safe_cell
    for text in ('=HYPERLINK("http://x","y")', "+1+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)",
                 "\t=1", "\r=1", "-", "- 1"):
        assert safe_cell(text) == "'" + text, text
    for text in ("-1.5", "+2", "-1e-05", "-inf", "abc", "", "−1", "1-2", "a=b"):
        assert safe_cell(text) == text, text


HYPERLINK = '=HYPERLINK("http://example.com/x","click")'


def test_power_tables_escape_a_formula_in_a_hypothesis_name(cli, tmp_path):
    text = (Path(__file__).parent / "data" / "gaze_power.toml").read_text()
    study = tmp_path / "study.toml"
    study.write_text(text.replace('name = "eyes open > eyes closed at 10 months"',
                                  f"name = '{HYPERLINK}'"))
    status, out, err = cli("power", study, "--n", "2:2:1", "--replications", "1", "--fresh",
                           "--workers", "1", "--out", tmp_path / "pw")
    assert status == 0, err
    cells = (tmp_path / "pw" / "power.csv").read_text()
    assert "'" + HYPERLINK.replace('"', '""') in cells
    assert _unsafe_cells(tmp_path / "pw") == []


def _edited_copy(cli, tmp_path, condition: str, study: str) -> Path:
    """A tiny run whose subjects.csv names `condition` (its hash recomputed, as a careful
    attacker would) and whose design is titled `study`."""
    folder = tmp_path / "o" / "maze_world"
    assert cli("run", "maze_world", *TINY, "--out", tmp_path / "o")[0] == 0
    subj = folder / "subjects.csv"
    rows = list(csv.reader(subj.read_text().splitlines()))
    col = rows[0].index("condition")
    old = rows[1][col]
    for r in rows[1:]:
        r[col] = condition
    with open(subj, "w", newline="") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)
    m = json.loads((folder / "manifest.json").read_text())
    m["files"]["subjects.csv"] = hashlib.sha256(subj.read_bytes()).hexdigest()
    m["conditions"] = [condition]
    m["params"] = {condition: m["params"][old]}
    m["design"]["study"] = study
    (folder / "manifest.json").write_text(json.dumps(m))
    return folder


def test_report_csv_tables_escape_a_formula_from_the_data(cli, tmp_path):
    folder = _edited_copy(cli, tmp_path, HYPERLINK, "a study")
    status, _, err = cli("report", folder, "--format", "csv", "--out", tmp_path / "tables")
    assert status == 0, err
    assert any(HYPERLINK.replace('"', '""') in p.read_text()
               for p in (tmp_path / "tables").glob("*.csv"))
    assert _unsafe_cells(tmp_path / "tables") == []


def test_records_and_small_tables_escape_a_formula(tmp_path):
    import pandas as pd

    from infantsim.records import _write_table, table_bytes, write_csv
    _write_table(tmp_path / "a.csv", ["subject", "@head"], [[1, "=1+1"], [-2, "-x"], [3, -1.5]])
    write_csv(tmp_path / "b.csv", ["figure", "value"], [("7b", "-42.62, -16.01"), ("x", "-3")])
    (tmp_path / "c.csv").write_bytes(table_bytes(pd.DataFrame(
        {"+h": ["=x", None, "ok"], "n": [-1.25, 2.0, 3.5]})))
    assert _unsafe_cells(tmp_path) == []
    assert (tmp_path / "a.csv").read_text() == "subject,'@head\n1,'=1+1\n-2,'-x\n3,-1.5\n"
    assert (tmp_path / "c.csv").read_text() == "'+h,n\n'=x,-1.25\n,2\nok,3.5\n"


def test_stimuli_csv_has_no_formula_cells(cli, tmp_path, monkeypatch):
    from infantsim.stimuli import faces
    real = faces.FaceParams.to_row
    # a text field as a hostile caller of the library could give it
    monkeypatch.setattr(faces.FaceParams, "to_row", lambda self: {**real(self), "gesture": HYPERLINK})
    status, _, err = cli("stimuli", "export", tmp_path / "faces", "--set", "n=2")
    assert status == 0, err
    assert HYPERLINK.replace('"', '""') in (tmp_path / "faces" / "stimuli.csv").read_text()
    assert _unsafe_cells(tmp_path / "faces") == []


# ---- terminal lines and Markdown -----------------------------------------------------
def test_control_characters_never_reach_the_terminal(cli, tmp_path):
    out = tmp_path / "o\x1b]0;pwned\x07\x1b[2J"
    status, stdout, err = cli("run", "maze_world", *TINY, "--out", out)
    assert status == 0, err
    assert "\x1b" not in stdout + err and "\x07" not in stdout + err
    assert "o\\x1b]0;pwned\\x07\\x1b[2J/maze_world" in err        # shown, escaped
    status, stdout, err = cli("report", tmp_path / "nothing\x1b[31m")
    assert one_line(status, err) and "\x1b" not in err
    # a study file's `out`, as TOML escapes
    study = tmp_path / "s.toml"
    study.write_text('[study]\nparadigm = "maze_world"\nout = "'
                     + str(tmp_path / "s").replace("\\", "\\\\") + '\\u001b]0;pwned\\u0007"\n'
                     '[design]\nages_months = [18.0]\nn_per_cell = 1\n')
    status, stdout, err = cli("run", study, "--workers", "1", "--no-progress")
    assert status == 0, err
    assert "\x1b" not in stdout + err and "\x07" not in stdout + err and "\\x1b]0;pwned" in err


def test_markdown_escapes_html_from_the_data(cli, tmp_path):
    folder = _edited_copy(cli, tmp_path, "<img src=x onerror=alert(1)>",
                          "<script>alert(1)</script> &lt;b&gt;")
    status, md, err = cli("report", folder)
    assert status == 0, err
    assert "<script" not in md and "<img" not in md and "&lt;b&gt;" not in md
    assert "&lt;script>alert(1)&lt;/script> &amp;lt;b&amp;gt;" in md
    assert "&lt;img src=x onerror=alert(1)>" in md


def test_markdown_keeps_the_bytes_of_plain_text():
    from infantsim.analysis.formats import md_escape as _md_escape
    text = "## maze_world: Shon, Storz, Meltzoff & Rao (2007)\n| p | < .001 | 3 > 2 | a<=b |"
    assert _md_escape(text) == text


def test_a_stop_in_the_middle_of_the_first_submit_leaves_no_worker(monkeypatch):
    # a signal reaching another thread stopped a run while its pool forked: the workers,
    # not yet the pool's, waited for work and the exit waited for them (a hang after the
    # "stopped; ..." line, 1 in 160 tries)
    import multiprocessing
    from concurrent.futures import process

    from infantsim.lab import runner
    from infantsim.lab.registry import get

    def cut_short(self):
        self._launch_processes()            # forked, then the stop comes
        raise KeyboardInterrupt
    monkeypatch.setattr(process.ProcessPoolExecutor, "_start_executor_manager_thread", cut_short)
    subjects = runner.plan(get("maze_world"), 4, 0, [18.0])
    with pytest.raises(KeyboardInterrupt):
        list(runner.execute_many([subjects], workers=2))
    deadline = time.time() + 10
    while multiprocessing.active_children() and time.time() < deadline:
        time.sleep(0.1)
    assert not multiprocessing.active_children()
