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


BELIEF = ("maze_world", "failed_intent", "gaze_following")


@pytest.mark.parametrize("name", list(teach.SPECS))
def test_the_learner_belief_steps_with_the_trial(browser, site, name):
    """Beside the trial, the learner's own belief at the frame shown (the maze's and
    failed intent's goal posterior, gaze's P(follow)); not the model's grid numbers."""
    path = site / f"{name}.html"
    d = _data(path)
    ctx, page, errors, _ = _open(browser, path.as_uri())
    try:
        if name not in BELIEF:
            assert d["belief"] is None and not page.is_visible("#belief")
            return
        assert page.is_visible("#belief-chart svg")
        said = []
        for key in ("Home", "End"):
            page.focus("#step")
            page.keyboard.press(key)
            at = d["at"][0 if key == "Home" else -1]
            now = d["belief"]["values"][at]
            text = page.text_content("#belief-now")
            if now is None:
                assert "no belief yet" in text
            for label, v in zip(d["belief"]["labels"], now or []):
                if v is not None:
                    assert f"{label} {v:.2f}" in text, (key, text)
            drawn = page.eval_on_selector_all("#belief-chart .belief-line", "els => els.length")
            assert drawn == sum(v is not None for v in now or []), (key, drawn)
            said.append(text)
        assert said[0] != said[1]            # the belief moves as the trial goes on
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        page.locator("#run").screenshot(path=str(ARTEFACTS / f"{name}_run.png"))
        assert not errors, errors
    finally:
        ctx.close()


OKABE_ITO = {"#e69f00", "#56b4e9", "#009e73", "#f0e442", "#0072b2", "#d55e00", "#cc79a7", "#000000"}
GREYS = {"#111", "#666", "#888", "#ccc", "none"}

_CONTRAST = """() => {
  function rgb(s) { const m = s.match(/[\\d.]+/g).map(Number); return m.length > 3 && m[3] === 0 ? null : m; }
  function lum(c) { const [r, g, b] = c.slice(0, 3).map(v => { v /= 255; return v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4; });
                    return 0.2126 * r + 0.7152 * g + 0.0722 * b; }
  function back(el) { for (; el; el = el.parentElement) { const c = rgb(getComputedStyle(el).backgroundColor); if (c) return c; } return [255, 255, 255]; }
  const low = [];
  for (const el of document.querySelectorAll("body *")) {
    const inSvg = el.closest("svg");
    if (inSvg ? el.tagName !== "text" : !el.offsetParent) continue;
    const own = [...el.childNodes].some(n => n.nodeType === 3 && n.textContent.trim());
    if (!own) continue;
    // SVG text is painted by its fill, on the chart's white
    const a = lum(rgb(inSvg ? getComputedStyle(el).fill : getComputedStyle(el).color)), b = lum(back(inSvg || el));
    const ratio = (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05);
    if (ratio < 4.5) low.push(el.tagName + "#" + el.id + " " + ratio.toFixed(2));
  }
  return low;
}"""


@pytest.mark.parametrize("name", list(teach.SPECS))
def test_every_control_is_labelled_reachable_and_readable(browser, site, name):
    """Labels on every control, alt text on every image, every control reached by the
    keyboard, text at WCAG AA contrast (4.5:1), and the charts drawn in Okabe & Ito's
    colour-blind-safe palette (or greys)."""
    path = site / f"{name}.html"
    ctx, page, errors, _ = _open(browser, path.as_uri())
    try:
        unnamed = page.eval_on_selector_all("input, select, button", """els => els.filter(e =>
            !(e.labels && e.labels.length) && !e.getAttribute('aria-label')
            && !(e.tagName === 'BUTTON' && e.textContent.trim())).map(e => e.id)""")
        assert not unnamed, unnamed
        assert page.eval_on_selector_all("img", "els => els.filter(e => !e.alt).length") == 0
        assert page.eval_on_selector_all("[role=img]", """els => els.filter(e =>
            !e.getAttribute('aria-label') && !e.getAttribute('aria-labelledby')).length""") == 0
        controls = page.eval_on_selector_all("main input, main select, main button",
                                             "els => els.filter(e => !e.disabled).map(e => e.id)")
        reached = []
        for _ in range(4 * len(controls) + 10):
            page.keyboard.press("Tab")
            k = page.evaluate("document.activeElement.id")
            if k in controls and k not in reached:
                reached.append(k)
        assert reached == controls        # every one, in the order the page reads
        before = page.text_content("#step-value")
        page.focus("#step")
        page.keyboard.press("ArrowRight")
        assert page.text_content("#step-value") != before
        assert page.evaluate(_CONTRAST) == []
        page.fill(f"#predict-{_data(path)['conditions'][0]}", "0.5")
        paints = set(page.eval_on_selector_all("#chart [fill], #chart [stroke], #belief-chart [stroke]",
                     "els => els.flatMap(e => [e.getAttribute('fill'), e.getAttribute('stroke')]).filter(Boolean)"))
        assert {c.lower() for c in paints} <= OKABE_ITO | GREYS, paints
        assert not errors, errors
    finally:
        ctx.close()


def test_a_published_interval_is_the_source_s_or_computed_from_what_it_gives():
    from infantsim.analysis.stats import published_ci, wilson
    assert published_ci(0.5, 20, 0.1, ci=(0.4, 0.6)) == (0.4, 0.6)
    assert published_ci(0.5, 20, None, kind="binary") == wilson(10, 20)
    lo, hi = published_ci(0.95, 16, 0.2, kind="proportion", bounds=(0.0, 1.0))
    assert lo < 0.95 and hi == 1.0                    # cut to the measure's range
    assert published_ci(0.5, None, 0.1) is None and published_ci(0.5, 20, None) is None
    assert published_ci(0.5, 20, 0.0) == (0.5, 0.5)            # no spread: no width
    lo, hi = published_ci(0.9, 48, None, kind="binary")       # centred on 0.9, not 43/48
    assert (lo, hi) == wilson(0.9 * 48, 48) and lo < 0.9 < hi
    m = 3.8 + 0.0
    from scipy import stats
    assert published_ci(m, 10, 1.0) == pytest.approx(stats.t.interval(0.95, 9, loc=m, scale=1 / 10 ** 0.5))


def test_a_cell_gets_the_published_values_of_its_group():
    """Meltzoff (1995) describes 18-month-olds (Exp. 1: target 3.8, intention 3.5, baseline
    0.9 acts; N = 10 per group, no SD given): 18-month cells get them, 12-month cells none."""
    from infantsim.lab import registry
    p = registry.get("failed_intent")
    m = next(x for x in p.design.measures if x.name == "target_acts")
    want = {"demonstration_target": 3.8, "demonstration_intention": 3.5, "baseline": 0.9}
    for cond, v in want.items():
        got = teach.published(p, m, cond, 18.0, p.parameters({}, cond))
        assert [(x["value"], x["n"], x["low"]) for x in got] == [(v, 10, None)]
        assert teach.published(p, m, cond, 12.0, p.parameters({}, cond)) == []


def test_a_short_trial_keeps_every_distinct_frame(site):
    """Fewer distinct frames than FRAMES: every one is kept (the gaze demo has eight)."""
    d = _data(site / "gaze_following.html")
    assert d["at"] == [0, 4, 8, 12, 16, 20, 24, 28]
    assert len(set(d["frames"])) == len(d["frames"])
