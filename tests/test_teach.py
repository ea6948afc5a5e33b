"""`infantsim teach`: the site builds for all six paradigms, works offline, and behaves in
a real browser (headless Chromium through Playwright): sliders show the precomputed value,
a trial steps, a prediction persists, a class's files pool, nothing is fetched, no console
error. Each page's numbers are the printed command's."""

import json
import os
import re
import shutil
from pathlib import Path

import pandas as pd
import pytest

from infantsim.lab import teach

ARTEFACTS = Path(os.environ.get("INFANTSIM_ARTEFACTS", "test-artefacts")) / "teach"


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    teach.build(list(teach.SPECS), out, quick=True, seed=0, workers=2, progress=False)
    return out


def _data(page: Path) -> dict:
    text = page.read_text()
    blob = re.search(r'<script id="data" type="application/json">(.*?)</script>', text, re.S).group(1)
    return json.loads(blob.replace("<\\/", "</"))


def test_the_site_has_every_page_and_loads_nothing_from_the_network(site):
    names = sorted(p.stem for p in site.glob("*.html"))
    assert names == sorted(["index", *teach.SPECS])
    for f in site.iterdir():
        assert not re.search(r"https?://", f.read_text(errors="replace")), f.name
    assert all(p.stat().st_size < 5 * 2**20 for p in site.glob("*.html"))


def test_each_page_shows_the_numbers_its_command_gives(site, tmp_path, monkeypatch):
    """One grid point per paradigm: the page's mean is the printed command's."""
    import contextlib
    import io
    import shlex
    from infantsim.lab.cli import main
    monkeypatch.chdir(tmp_path)
    for name in teach.SPECS:
        d = _data(site / f"{name}.html")
        value = d["values"][0]
        argv = shlex.split(d["commands"][f"{value:g}"])
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(argv[1:] + ["--no-progress", "--workers", "2"]) == 0
        subjects = pd.read_csv(Path(argv[argv.index("--out") + 1]) / name / "subjects.csv")
        c = next(x for x in d["cells"] if x["value"] == value)
        got = subjects[(subjects.condition == c["condition"]) & (subjects.age_months == c["age"])]
        assert got[d["measure"]].notna().sum() == c["n"], name
        assert round(float(got[d["measure"]].mean()), 4) == c["mean"], name


def _chromium():
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        sync_playwright = None
    if exe is None or sync_playwright is None:
        if os.environ.get("INFANTSIM_REQUIRE_BROWSER"):
            pytest.fail("the browser tests need Chromium and Playwright (.ci/run installs them)")
        pytest.skip("no Chromium or Playwright here (Debian: apt install chromium)")
    return exe, sync_playwright


@pytest.fixture(scope="module")
def browser():
    exe, sync_playwright = _chromium()
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=exe, args=["--allow-file-access-from-files"])
        yield b
        b.close()


def _open(browser, url, size=(1280, 800)):
    ctx = browser.new_context(viewport={"width": size[0], "height": size[1]}, accept_downloads=True)
    page = ctx.new_page()
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url))
    page.goto(url)
    return ctx, page, errors, requests


def _expected(d, condition, age, value):
    c = next(x for x in d["cells"] if x["condition"] == condition and x["age"] == age
             and x["value"] == value)
    if c["mean"] is None:
        return "no value (N = 0)"
    return f"{c['mean']:.2f} [{c['low']:.2f}, {c['high']:.2f}], N = {c['n']}"


@pytest.mark.parametrize("name", list(teach.SPECS))
def test_the_page_works_in_a_real_browser(browser, site, tmp_path, name):
    path = site / f"{name}.html"
    d = _data(path)
    ctx, page, errors, requests = _open(browser, path.as_uri())
    try:
        # the slider moves from one precomputed value to another, and the URL keeps the state
        cond = page.eval_on_selector("#condition", "e => e.value")
        age = d["ages"][int(page.eval_on_selector("#age", "e => e.value"))]
        page.focus("#experience")
        page.keyboard.press("Home")
        assert page.text_content("#model-value") == _expected(d, cond, age, d["values"][0])
        assert f"{d['setting']}={d['values'][0]:g}" in page.url
        page.keyboard.press("End")
        assert page.text_content("#model-value") == _expected(d, cond, age, d["values"][-1])
        assert f"{d['setting']}={d['values'][-1]:g}" in page.url
        assert page.text_content("#command") == d["commands"][f"{d['values'][-1]:g}"]
        # one infant's trial, frame by frame
        if d["frames"]:
            first = page.get_attribute("#frame", "src")
            page.click("#next")
            assert page.get_attribute("#frame", "src") != first
            assert page.text_content("#step-value").startswith("2 of ")
        # a prediction survives a reload
        c0 = d["conditions"][0]
        page.fill(f"#predict-{c0}", "0.5")
        page.reload()
        assert page.input_value(f"#predict-{c0}") == "0.5"
        # two students' files pooled
        files = []
        for k, v in enumerate((0.2, 0.6)):
            f = tmp_path / f"s{k}.csv"
            f.write_text(f"paradigm,condition,age_months,prediction,student\n{name},{c0},{age:g},{v},"
                         f"Doe, Jane {k}\nother_paradigm,{c0},{age:g},9,Doe, Jane {k}\n")
            files.append(str(f))
        page.set_input_files("#class-files", files)
        page.wait_for_function("document.getElementById('class-summary').textContent.length > 0")
        summary = page.text_content("#class-summary")
        assert f"Pooled 2 files (2 students), at {age:g} months" in summary, summary
        assert "0.40 (n = 2)" in summary, summary         # the other page's rows left out
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        page.evaluate("window.scrollTo(0, 0)")
        page.screenshot(path=str(ARTEFACTS / f"{name}_1280x800.png"))
        page.set_viewport_size({"width": 390, "height": 844})
        page.screenshot(path=str(ARTEFACTS / f"{name}_390x844.png"))
        assert not errors, errors
        outside = [u for u in requests if not u.startswith(("file://", "data:"))]
        assert not outside, outside
    finally:
        ctx.close()


def test_the_index_links_every_page(browser, site):
    ctx, page, errors, requests = _open(browser, (site / "index.html").as_uri())
    try:
        links = page.eval_on_selector_all("a", "as => as.map(a => a.getAttribute('href'))")
        assert sorted(links) == sorted(f"{n}.html" for n in teach.SPECS)
        assert not errors
    finally:
        ctx.close()
