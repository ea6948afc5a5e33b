"""The report as a methods reviewer reads it: bounded intervals, verdicts that need
evidence, the factorial model, the meta-analysis, tidy CSV, standalone HTML and APA text."""

import html.parser
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, strategies as st

from infantsim.analysis.patterns import pattern_check
from infantsim.analysis.tables import paradigm_tables
from infantsim.lab import registry
from infantsim.protocol import Design


@pytest.fixture(scope="module")
def battery(tmp_path_factory):
    """The default battery (every paradigm, its default ages and conditions), 3 per group."""
    import contextlib
    import io
    from infantsim.lab.cli import main
    out = tmp_path_factory.mktemp("battery")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert main(["run", "--subjects", "3", "--no-progress", "--workers", "2", "--out",
                     str(out), "--set", "intent_trials=2"]) == 0
    (out / "printed.txt").write_text(printed.getvalue())
    return out


def test_main_job_prints_a_summary_and_writes_the_report(battery):
    printed = (battery / "printed.txt").read_text()
    assert "maze_world:" in printed and "failed_intent:" in printed
    assert len(printed.splitlines()) < 120               # a summary, not the tables
    report = (battery / "report.md").read_text()
    assert "imitation_success" in report and "| -1 | 1 |" in report and "| 18 | 4 |" in report


@pytest.fixture(scope="module")
def tables(battery, tmp_path_factory):
    from infantsim.analysis.report import report
    dest = tmp_path_factory.mktemp("tables")
    report(battery, "csv", dest)
    return {p.stem: pd.read_csv(p) for p in dest.glob("*.csv")}


def test_no_interval_leaves_its_measures_range(battery, tables):
    desc = tables["descriptives"]
    assert set(desc.paradigm) == set(registry.paradigms())
    checked = 0
    for name in desc.paradigm.unique():
        manifest = json.loads((battery / name / "manifest.json").read_text())
        measures = {m.name: m for m in Design.from_dict(manifest["design"]).measures}
        for r in desc[desc.paradigm == name].dropna(subset=["ci_low"]).itertuples():
            lo, hi = measures[r.measure].bounds(manifest["params"][r.condition])
            assert lo is None or r.ci_low >= lo - 1e-9, r
            assert hi is None or r.ci_high <= hi + 1e-9, r
            checked += 1
    assert checked > 100


def test_a_null_is_not_reproduced_by_a_nonsignificant_difference():
    # the case: gaze at 9 months, 16 per cell, t(30) = 1.93, p = .063, d = 0.68
    pat = next(p for p in registry.get("gaze_following").design.patterns
               if p.expect == "none" and p.at == {"age_months": 9.0})
    z = np.linspace(-1.6, 1.6, 16)
    z = (z - z.mean()) / z.std(ddof=1)
    df = pd.DataFrame({"condition": ["eyes_open"] * 16 + ["eyes_closed"] * 16,
                       "age_months": 9.0,
                       "looking_score": np.concatenate([0.68 + z, z])})
    verdict, t, p_tost, _ = pattern_check(df, pat, {"condition": ["eyes_open", "eyes_closed"]})
    assert t.statistic == pytest.approx(1.93, abs=0.01) and t.p == pytest.approx(0.063, abs=0.002)
    assert verdict in ("inconclusive", "not reproduced") and p_tost > 0.05
    # a real null, with enough infants, is reproduced by equivalence
    big = pd.DataFrame({"condition": ["eyes_open"] * 200 + ["eyes_closed"] * 200, "age_months": 9.0,
                        "looking_score": np.tile(np.linspace(-2, 2, 200), 2)})
    assert pattern_check(big, pat)[0] == "reproduced"


def test_the_report_gives_each_pattern_the_verdict_of_its_numbers(battery):
    from infantsim.analysis.patterns import verdict
    from infantsim.analysis.tables import paradigm_tables
    from infantsim.records import load_paradigm
    t = paradigm_tables(*load_paradigm(battery / "gaze_following"))
    assert t["patterns"]
    tested = [r for r in t["patterns"] if r["verdict"] != "not testable"]
    assert tested
    for r in tested:
        expect = r["pattern"].expect
        if expect != "none" and r["expected"].split()[0] != r["pattern"].levels[0]:
            expect = {"greater": "less", "less": "greater"}[expect]      # re-oriented
        assert r["verdict"] == verdict(expect, r["test"].statistic, r["p_adj"], r["p_tost_adj"])
        assert r["p_adj"] >= r["test"].p and r["p_tost_adj"] >= r["p_tost"]


def test_the_factorial_model_equals_statsmodels(battery, tables):
    import statsmodels.formula.api as smf
    from statsmodels.stats.anova import anova_lm
    subj = pd.read_csv(battery / "gaze_following" / "subjects.csv")
    fit = smf.ols("looking_score ~ C(condition, Sum) * C(age_months, Sum)", data=subj.assign(
        age_months=subj.age_months.astype(str))).fit()
    ref = anova_lm(fit, typ=3)
    row = ref.loc["C(condition, Sum):C(age_months, Sum)"]
    t = tables["tests"]
    got = t[(t.paradigm == "gaze_following") & (t.measure == "looking_score")
            & (t.effect == "condition x age_months")].iloc[0]
    assert got.test == "F" and got.statistic == pytest.approx(row.F)
    assert (got.df1, got.df2) == (row.df, ref.loc["Residual", "df"])
    eta = row.sum_sq / (row.sum_sq + ref.loc["Residual", "sum_sq"])
    assert got.effect_size == "partial eta2" and got.effect_size_value == pytest.approx(eta)
    # the interval is for the population value (Steiger 2004); the observed partial eta
    # squared is biased upwards, so with few infants per cell it may lie above it
    assert 0 <= got.effect_size_ci_low <= got.effect_size_ci_high <= 1
    assert got.p_adjusted >= got.p                   # Holm over the table


def test_partial_eta_squared_interval_inverts_the_noncentral_f():
    from scipy import stats
    from infantsim.analysis.stats import partial_eta2_ci
    f, d1, d2 = 5.0, 3, 120
    lo, hi = partial_eta2_ci(f, d1, d2)
    lam = lambda e: e / (1 - e) * (d1 + d2 + 1)
    assert stats.ncf.cdf(f, d1, d2, lam(lo)) == pytest.approx(0.95, abs=1e-6)
    assert stats.ncf.cdf(f, d1, d2, lam(hi)) == pytest.approx(0.05, abs=1e-6)


def test_meta_analysis_equals_statsmodels():
    from statsmodels.stats.meta_analysis import combine_effects
    from infantsim.analysis.meta import pool, published, study_level
    pub = published("neonatal_imitation")
    st = study_level(pub, "study_ID")
    assert len(st) == 26
    for method in ("dl", "pm"):
        ref = combine_effects(st["d"].to_numpy(), st["v"].to_numpy(), method_re=method)
        got = pool(st["d"], st["v"], method)
        assert got["d"] == pytest.approx(ref.mean_effect_re) and got["tau2"] == pytest.approx(ref.tau2)
    # Davis et al. (2021) report 0.68 [0.39, 0.96] from a multilevel model; pooling the 26
    # study means by DerSimonian-Laird gives 0.71 (tolerance 0.01)
    assert pool(st["d"], st["v"], "dl")["d"] == pytest.approx(0.71, abs=0.01)


def test_csv_tables_are_tidy(tables):
    assert {"descriptives", "tests", "published", "patterns", "meta", "trajectory"} <= set(tables)
    for kind, df in tables.items():
        for col in df.columns:
            values = df[col].dropna()
            numeric = pd.to_numeric(values, errors="coerce").notna()
            assert numeric.all() or not numeric.any(), (kind, col)      # one kind per column
    d = tables["descriptives"]
    assert {"measure", "condition", "age_months", "n", "mean", "ci_low", "ci_high"} <= set(d.columns)
    assert pd.api.types.is_numeric_dtype(d["ci_low"]) and pd.api.types.is_numeric_dtype(d["age_months"])


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.charset, self.images = [], None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "meta" and "charset" in a:
            self.charset = a["charset"]
        if tag == "img":
            self.images.append(a.get("src", ""))


def test_html_is_a_standalone_page(battery, tmp_path):
    from infantsim.analysis.report import report
    page = report(battery, "html")
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    p = _Page()
    p.feed(page)
    assert p.charset == "utf-8" and p.tags.count("table") > 10
    assert p.images and all(src.startswith("data:image/png;base64,") for src in p.images)
    # each figure numbered, through the whole report
    import re
    numbers = [int(k) for k in re.findall(r"<figcaption><b>Figure (\d+)\.</b>", page)]
    assert numbers == list(range(1, len(p.images) + 1))
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (the parse above still checked the page)")
    path = tmp_path / "report.html"
    path.write_text(page, encoding="utf-8")
    with sync_playwright() as pw:
        try:
            browser = pw.chromium.launch()
        except Exception:                  # playwright's own browser absent: a system one
            exe = shutil.which("chromium") or shutil.which("chromium-browser")
            if exe is None:
                pytest.skip("no Chromium for playwright")
            browser = pw.chromium.launch(executable_path=exe)
        tab = browser.new_page()
        tab.goto(path.as_uri())
        assert tab.locator("table").count() == p.tags.count("table")
        assert tab.evaluate("Array.from(document.images).every(i => i.naturalWidth > 0)")
        browser.close()


@pytest.fixture(scope="module")
def latex(battery):
    from infantsim.analysis.report import report
    return report(battery, "latex")


def test_latex_escapes_text_mode_symbols(latex):
    tex = latex
    assert tex.startswith("\\documentclass") and tex.rstrip().endswith("\\end{document}")
    body = tex.split("\\begin{document}", 1)[1]
    assert "η" not in body and "χ" not in body and "²" not in body
    assert " < ." not in body and "$<$" in body


def test_latex_compiles_into_an_appendix_whose_tables_fit_the_page(battery, latex, tmp_path):
    """Sections with their tables and figures in place, booktabs, 8 pt at the smallest, no
    table wider than the text (no Overfull box), and every figure found."""
    import re
    import subprocess
    assert "\\resizebox" not in latex and "\\scriptsize" not in latex and "\\tiny" not in latex
    assert "\\toprule" in latex and latex.count("\\includegraphics") >= 5
    engine = shutil.which("pdflatex")
    if engine is None:
        pytest.skip("no pdflatex (Debian: texlive-latex-recommended; .ci/run installs it)")
    folder = tmp_path / "results"
    shutil.copytree(battery, folder, ignore=shutil.ignore_patterns("*.csv", "*.json"))
    (folder / "report.tex").write_text(latex)
    for _ in range(2):             # longtable settles its widths on the second pass
        r = subprocess.run([engine, "-interaction=nonstopmode", "-halt-on-error", "report.tex"],
                           cwd=folder, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout[-3000:]
    log = (folder / "report.log").read_text(errors="replace")
    assert (folder / "report.pdf").stat().st_size > 0
    overfull = re.findall(r"Overfull \\hbox \((\d+\.\d+)pt too wide\)[^\n]*\n[^\n]*", log)
    assert not [w for w in overfull if float(w) > 1.0], overfull[:5]
    assert "is not beside this file" not in subprocess.run(
        ["pdftotext", "report.pdf", "-"], cwd=folder, capture_output=True, text=True).stdout \
        if shutil.which("pdftotext") else True


def _numbers(text: str) -> set[str]:
    """The statistics of a text: decimals, and integers after '=' or in a df '(3)'."""
    import re
    from infantsim.analysis.notation import plain
    text = plain(text)
    found = set(re.findall(r"(?<![\w.])-?\d*\.\d+", text))
    found |= set(re.findall(r"= (-?\d+)(?![\d.])", text))
    found |= {n for pair in re.findall(r"\((\d+)(?:, (\d+))?\)", text) for n in pair if n}
    return found


def test_the_apa_text_says_what_the_tables_say_number_by_number(battery):
    """Every statistic in each paradigm's Results is a number its tables print; each of the
    six paradigms has Results; no direction is written for a non-significant difference."""
    import re
    from infantsim.analysis.formats import render
    from infantsim.analysis.report import prose
    from infantsim.analysis.account_tables import table_rows
    from infantsim.analysis.accounts import account_table
    from infantsim.records import find_results, load_paradigm
    seen = 0
    for folder in find_results(battery):
        manifest, subj, trials = load_paradigm(folder)
        t = paradigm_tables(manifest, subj, trials)
        t["accounts"] = account_table(folder, manifest, subj)
        from infantsim.analysis.notation import as_md
        text = prose(t, subj)
        results = as_md(" ".join(text["results"]))
        assert text["results"] and text["results"][0].startswith("Results. "), folder.name
        tables = render(t, "md")
        if t["accounts"] is not None:
            tables += "\n".join(" ".join(r) for r in table_rows(t["accounts"])[1])
        missing = _numbers(results) - _numbers(tables) - set(re.findall(r"-?\d*\.?\d+", tables))
        assert not missing, f"{folder.name}: {sorted(missing)[:8]} are not in its tables"
        for sentence in re.split(r"(?<=\.) (?=[A-Z])", results):
            ps = [float(p) for p in re.findall(r"p\* = (\.\d+) \(Holm", sentence)]
            if ps and min(ps) >= .05:
                assert not re.search(r"was (higher|lower|above|below)", sentence), sentence
        assert "*p*" in results and "*M*" in results
        seen += 1
    assert seen == 6


def test_apa_has_one_paragraph_per_planned_comparison(battery):
    from infantsim.analysis.apa import results_paragraphs, sweeps
    from infantsim.records import load_paradigm
    manifest, subj, trials = load_paradigm(battery / "failed_intent")
    t = paradigm_tables(manifest, subj, trials)
    from infantsim.analysis.notation import as_md
    paras = [as_md(p) for p in results_paragraphs(t, subj) if p.startswith("Exp.")]
    items = [x for x in sweeps(t["contrasts"]) if isinstance(x, tuple) or x.test != "none"]
    assert len(paras) == len(items)                 # a sweep of the threshold in one sentence
    for x, p in zip(items, paras):
        if isinstance(x, tuple):
            assert "threshold 0.3 to 0.7" in p and "significant at" in p, p
            continue
        assert f"= {x.statistic:.2f}" in p and "*SD* =" in p and "95% CI" in p
        # a direction only where the (corrected) p says so
        sig = (x.p_adj if x.p_adj == x.p_adj else x.p) < 0.05
        assert ("was higher" in p or "was lower" in p) == sig, p
        assert ("did not differ significantly" in p) == (not sig), p
    # the sweep's measure at the default threshold repeats target_acts: out of the family
    assert t["aliases"].get("target_acts_threshold_50") == "target_acts"
    assert not [x for x in t["contrasts"] if x.measure == "target_acts_threshold_50"]


def test_published_rows_only_where_they_apply(battery, tmp_path):
    from infantsim.analysis.tables import paradigm_tables
    from infantsim.lab.cli import main
    from infantsim.records import load_paradigm
    t = paradigm_tables(*load_paradigm(battery / "maze_world"))
    assert len(t["published"]) == 2                    # the paper's layout: Fig. 4 rows
    assert not [x for x in t["tests"] if x.measure.startswith("bip_")]    # bip was not run
    own = Path(__file__).parent / "data" / "four_goals.txt"           # a user's own maze
    assert main(["run", "maze_world", "--subjects", "2", "--age", "18", "--no-progress",
                 "--workers", "1", "--out", str(tmp_path), "--set", f"layout={own}",
                 "--set", "intent_trials=2"]) == 0
    t2 = paradigm_tables(*load_paradigm(tmp_path / "maze_world"))
    assert t2["published"] == []
    # a published d is set beside a simulated d, never beside a raw mean
    f = paradigm_tables(*load_paradigm(battery / "facial_imitation"))
    for r in f["published"]:
        assert r["scale"] in ("d", "text")
        assert r["scale"] != "text" or r["simulated"] == ""
    assert all(math.isfinite(float(r["simulated"])) for r in f["published"] if r["scale"] == "d")


def test_compare_sets_published_cell_means_beside_the_simulation(cli, tmp_path):
    data = Path(__file__).parent / "data" / "gaze_published_cells.csv"   # made from means
    assert cli("run", "gaze_following", "--subjects", "6", "--age", "12", "18", "--condition",
               "eyes_open", "eyes_closed", "--no-progress", "--workers", "2", "--out", tmp_path)[0] == 0
    status, out, err = cli("compare", tmp_path / "gaze_following", "--data", data,
                           "--map", "id=subject", "--map", "correct=prop_correct")
    assert status == 0, err
    folder = tmp_path / "gaze_following" / "compare"
    cells = pd.read_csv(folder / "cells.csv")
    assert len(cells) == 4 and set(cells.measure) == {"prop_correct"}
    obs = cells.set_index(["condition", "age_months"]).obs_mean
    assert obs["eyes_open", 12] == pytest.approx(0.906, abs=0.001)
    fit = pd.read_csv(folder / "fit.csv")
    assert 0 <= fit.rmse.iloc[0] <= 1 and 0 <= fit.coverage.iloc[0] <= 1
    effects = pd.read_csv(folder / "effects.csv")
    assert {"direction_agrees", "significance_agrees"} <= set(effects.columns) and len(effects)
    assert (folder / "simulated_against_observed.png").stat().st_size > 0


def test_compare_refuses_bad_infant_files_with_one_line(cli, tmp_path):
    assert cli("run", "gaze_following", "--subjects", "2", "--age", "12", "--condition",
               "eyes_open", "eyes_closed", "--no-progress", "--workers", "1",
               "--out", tmp_path / "r")[0] == 0
    good = "subject,condition,age_months,prop_correct\n"
    faults = {
        "missing.csv": None,                                                     # no file
        "empty.csv": "",                                                         # empty
        "nosubject.csv": "condition,age_months,prop_correct\neyes_open,12,1\n",   # column
        "noage.csv": "subject,condition,prop_correct\na,eyes_open,1\n",           # age
        "nomeasure.csv": "subject,condition,age_months,x\na,eyes_open,12,1\n",    # measure
        "cond.csv": good + "a,eyes_shut,12,1\n",                                 # condition
        "age.csv": good + "a,eyes_open,400,1\n",                                 # age range
        "text.csv": good + "a,eyes_open,12,yes\n",                               # not a number
        "range.csv": good + "a,eyes_open,12,1.5\n",                              # out of range
        "twice.csv": good + "a,eyes_shut,12,1\na,eyes_closed,30,0\n",            # nothing left
        "binary.csv": "\x00\x01\x02",                                            # not a CSV
    }
    for name, text in faults.items():
        f = tmp_path / name
        if text is not None:
            f.write_bytes(text.encode("latin-1"))
        status, _, err = cli("compare", tmp_path / "r" / "gaze_following", "--data", f)
        assert status == 2 and err.count("\n") == 1 and "Traceback" not in err, (name, err)
    status, _, err = cli("compare", tmp_path / "r" / "gaze_following", "--data", tmp_path / "cond.csv",
                         "--map", "nope")
    assert status == 2 and "--map" in err


def test_the_method_names_the_design_and_who_took_part():
    import pandas as pd
    from infantsim.analysis.apa import design_name as _design_name
    from infantsim.lab import registry
    five = pd.DataFrame({"condition": list("abcde") * 2, "age_months": [18.0] * 10})
    fi = registry.get("failed_intent").design
    assert _design_name(five, "a, b, c, d, e", "18", fi) == \
        "a 5 (condition: a, b, c, d, e) between-subjects design"
    two_by_three = pd.DataFrame({"condition": ["aim", "associative"] * 3,
                                 "age_months": [0.0, 0.0, 0.69, 0.69, 1.38, 1.38],
                                 "matching_contrast": 0.0})
    name = _design_name(two_by_three, "aim, associative", "0, 0.69, 1.38",
                        registry.get("facial_imitation").design)
    assert name.startswith("a 2 (condition: aim, associative) x 3 (age: 0, 0.69, 1.38 months) "
                           "between-subjects design with the stimuli within subjects")
    assert registry.get("object_lift").design.participant == "robot"
    assert registry.get("body_babbling").design.participant == "arm"
    assert registry.get("maze_world").design.participant == "infant"


@given(st.lists(st.one_of(st.floats(0, 1), st.sampled_from([0.0, -0.0, 0.01, 0.04, 1.0, 1.5, math.nan,
                                                              math.inf, -math.inf])),
                max_size=12),
       st.sampled_from(["holm", "bonferroni", "fdr_bh", "none"]))
def test_adjusted_p_values_are_statsmodels_to_the_bit(ps, method):
    """Holm's step-down is computed here (statsmodels' Holm branch collects garbage on every
    call); every correction gives multipletests' numbers exactly, ties and NaN included."""
    import gc
    from statsmodels.stats.multitest import multipletests
    from infantsim.analysis.stats import adjust
    got = adjust(ps, method)
    finite = [p for p in ps if math.isfinite(p)]
    with pytest.MonkeyPatch.context() as mp:        # (its collections, not its numbers)
        mp.setattr(gc, "collect", lambda *a: 0)
        want = (multipletests(finite, method=method)[1].tolist() if finite and method != "none"
                else finite)
    assert [math.isnan(g) for g in got] == [not math.isfinite(p) for p in ps]
    assert [g for g in got if not math.isnan(g)] == list(want)
