"""The command line: runs, determinism, tables against scipy, and every bad input."""

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

DATA = Path(__file__).parent / "data"
SMALL = ["--subjects", "4", "--age", "0", "18", "--no-progress", "--set", "intent_trials=3"]


def test_list(cli):
    status, out, _ = cli("list")
    assert status == 0
    assert "maze_world" in out and "imitation_success" in out and "Shon" in out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from infantsim.lab.cli import main
    base = tmp_path_factory.mktemp("runs")
    for w in (1, 2):
        assert main(["run", "maze_world", "--out", str(base / f"w{w}"), "--workers", str(w),
                     "--seed", "3"] + SMALL) == 0
    return base


def test_run_writes_tidy_tables(runs):
    folder = runs / "w1" / "maze_world"
    subj = pd.read_csv(folder / "subjects.csv")
    assert list(subj.columns[:6]) == ["subject", "paradigm", "condition", "age_months", "stage", "seed"]
    for m in ("imitation_success", "imitation_steps", "intent_accuracy",
              "intent_accuracy_accumulated", "forward_model_error"):
        assert m in subj.columns
    assert len(subj) == 8 and subj["subject"].is_unique
    # the stage is measured: at birth nothing watched yet (stage 1), at 18 months all four
    assert set(subj.loc[subj.age_months == 0, "stage"]) == {1}
    assert set(subj.loc[subj.age_months == 18, "stage"]) == {4}
    assert {"evidence_prior", "usable_age_goal"} <= set(subj.columns)
    trials = pd.read_csv(folder / "trials.csv")
    assert {"subject", "phase", "goal", "reached", "steps"} <= set(trials.columns)
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["seed"] == 3 and "numpy" in manifest["versions"]
    assert manifest["params"]["standard"]["intent_trials"] == 3


def test_workers_do_not_change_the_bytes(runs):
    for name in ("subjects.csv", "trials.csv"):
        a = (runs / "w1" / "maze_world" / name).read_bytes()
        b = (runs / "w2" / "maze_world" / name).read_bytes()
        assert a == b


def _tables(cli, folder, tmp):
    status, out, err = cli("report", folder, "--format", "csv", "--out", tmp)
    assert status == 0, err
    return {p.stem: pd.read_csv(p) for p in Path(tmp).glob("*.csv")}


def test_report_numbers_equal_scipy(cli, runs, tmp_path):
    folder = runs / "w1"
    subj = pd.read_csv(folder / "maze_world" / "subjects.csv")
    t = _tables(cli, folder, tmp_path)
    desc = t["descriptives"]
    assert len(desc)
    for r in desc.itertuples():
        x = subj.loc[(subj.condition == r.condition) & (subj.age_months == float(r.age_months)),
                     r.measure].dropna()
        assert r.n == len(x)
        assert r.mean == pytest.approx(x.mean())
        if len(x) > 1 and x.std() > 0:
            assert r.sd == pytest.approx(x.std(ddof=1))
            if r.ci_method == "t":
                lo, hi = stats.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=stats.sem(x))
                assert (r.ci_low, r.ci_high) == pytest.approx((lo, hi))
            else:                  # a bootstrap percentile interval stays inside the data
                assert r.ci_method == "bootstrap percentile"
                assert x.min() <= r.ci_low <= r.ci_high <= x.max()
    tests = t["tests"]
    for r in tests[tests.test == "Welch t"].itertuples():
        old, young = (subj.loc[subj.age_months == a, r.measure].dropna() for a in (18.0, 0.0))
        res = stats.ttest_ind(old, young, equal_var=False)
        assert r.effect == "18 - 0" and r.statistic == pytest.approx(res.statistic)
        assert r.p == pytest.approx(res.pvalue)


def test_report_formats(cli, runs, tmp_path):
    for fmt, needle in (("md", "| measure |"), ("latex", "\\begin{longtable}"),
                        ("html", "<table>"), ("apa", "maze_world")):
        status, out, _ = cli("report", runs / "w1", "--format", fmt)
        assert status == 0 and needle in out, fmt
    status, out, _ = cli("report", runs / "w1", "--format", "csv", "--out", tmp_path)
    assert status == 0 and (tmp_path / "descriptives.csv").exists()


def test_tests_match_scipy_and_statsmodels():
    from infantsim.analysis.stats import compare
    from statsmodels.stats.oneway import anova_oneway
    rng = np.random.default_rng(0)
    g = [rng.normal(m, s, 12) for m, s in ((0, 1), (0.5, 2), (1.5, 1))]
    r = compare("x", "continuous", "age", "", ["a", "b", "c"], g)            # Welch by default
    ref = anova_oneway(g, use_var="unequal")
    assert r.test == "Welch F" and r.statistic == pytest.approx(ref.statistic)
    assert r.df == pytest.approx((ref.df_num, ref.df_denom))
    s = compare("x", "continuous", "age", "", ["a", "b", "c"], g, equal_var=True)
    ref = stats.f_oneway(*g)
    assert s.test == "F" and s.statistic == pytest.approx(ref.statistic) and s.p == pytest.approx(ref.pvalue)
    allx = np.concatenate(g)
    eta = sum(len(x) * (x.mean() - allx.mean()) ** 2 for x in g) / ((allx - allx.mean()) ** 2).sum()
    assert s.effect == pytest.approx(eta)
    w = compare("x", "continuous", "age", "", ["a", "b"], g[:2])
    ref = stats.ttest_ind(*g[:2], equal_var=False)
    assert w.test == "Welch t" and w.statistic == pytest.approx(ref.statistic)
    assert w.p == pytest.approx(ref.pvalue) and w.df[0] == pytest.approx(ref.df)
    st = compare("x", "continuous", "age", "", ["a", "b"], g[:2], equal_var=True)
    ref = stats.ttest_ind(*g[:2])
    assert st.test == "t" and st.statistic == pytest.approx(ref.statistic) and st.df == (22.0,)
    lo, hi = w.effect_ci
    assert lo < w.effect < hi and w.effect == pytest.approx(st.effect)      # one d for both
    b = [np.array([0, 0, 1, 1, 1, 1]), np.array([0, 0, 0, 0, 1, 0])]
    r3 = compare("y", "binary", "cond", "", ["a", "b"], b)
    chi2, p, dof, _ = stats.chi2_contingency([[2, 4], [5, 1]])
    assert r3.test == "chi2" and r3.statistic == pytest.approx(chi2) and r3.p == pytest.approx(p)


def test_replicate_quick(cli, tmp_path):
    status, out, err = cli("replicate", "maze_world", "--out", tmp_path, "--quick")
    assert status == 0, err
    for f in ("fig3c_kernel.png", "fig4a_imitation.png", "fig4c_intent.png", "fig4d_prior.png",
              "fig5a_scaling.png", "fig5b_entropy.png", "figures_maze_world.csv", "scaling.csv"):
        assert (tmp_path / f).stat().st_size > 0, f
    sc = pd.read_csv(tmp_path / "scaling.csv")
    assert list(sc.columns) == ["n_states", "seconds"] and (sc.seconds > 0).all()
    figs = pd.read_csv(tmp_path / "figures_maze_world.csv")
    row = figs[figs.quantity == "goal 1 argmax in every epoch (this seed)"]
    assert row.value.iloc[0] == "True"
    assert "slope" in out


from infantsim.lab import registry as _registry


@pytest.mark.parametrize("name", [n for n, p in _registry.paradigms().items() if p.demo])
def test_demo_gif(cli, tmp_path, name):
    from PIL import Image
    status, _, err = cli("demo", name, "--out", tmp_path / f"{name}.gif")
    assert status == 0, err
    im = Image.open(tmp_path / f"{name}.gif")
    assert im.n_frames > 5


def _decoded(path):
    from PIL import Image, ImageSequence
    return [np.asarray(f.convert("RGB")).astype(int) for f in ImageSequence.Iterator(Image.open(path))]


def test_a_gif_of_few_colours_is_lossless_and_of_many_is_close(tmp_path):
    """Every frame goes on one palette: exact when the clip uses at most 256 colours,
    otherwise the nearest of a median cut that sees every colour used: one colour is drawn
    alike in every frame, and a colour of a few frames only is not lost."""
    from infantsim.records import write_gif
    rng = np.random.default_rng(3)
    few = rng.integers(0, 255, size=(200, 3), dtype=np.uint8)
    still = few[rng.integers(0, 200, size=(5, 480))]         # 480 px wide: not scaled
    frames = [np.concatenate([still, few[rng.integers(0, 200, size=(5, 480))]]) for _ in range(6)]
    write_gif(tmp_path / "few.gif", frames)
    assert all(np.array_equal(a, b) for a, b in zip(_decoded(tmp_path / "few.gif"), frames))
    v = [np.add.outer(np.arange(10) * 20, np.arange(480) // 2) + k for k in range(0, 60, 10)]
    smooth = [np.stack([x // 2 % 256, x * 2 % 256, np.full_like(x, 128)], -1).astype(np.uint8)
              for x in v]                    # over 256 colours in each frame, most shared
    write_gif(tmp_path / "many.gif", smooth)
    assert len(np.unique(np.concatenate(smooth).reshape(-1, 3), axis=0)) > 256
    got = _decoded(tmp_path / "many.gif")
    assert len(got) == len(smooth) and max(np.abs(a - b).mean() for a, b in zip(got, smooth)) < 4.0
    drawn = {}                       # each input colour, as every frame draws it
    for a, b in zip(smooth, got):
        for c, d in zip(a.reshape(-1, 3).tolist(), b.reshape(-1, 3).tolist()):
            assert drawn.setdefault(tuple(c), d) == d, c
    greys = [np.repeat(np.arange(200, dtype=np.uint8)[None, :, None], 3, 2).repeat(5, 0)]
    reds = [np.stack([np.arange(100, 200), np.zeros(100), np.zeros(100)], -1).astype(np.uint8)[None].repeat(5, 0)]
    brief = [np.pad(x, ((0, 0), (0, 480 - x.shape[1]), (0, 0)), mode="edge")
             for k in range(16) for x in (greys if k % 2 == 0 else reds)]
    write_gif(tmp_path / "brief.gif", brief)
    assert max(np.abs(a - b).max() for a, b in zip(_decoded(tmp_path / "brief.gif"), brief)) < 24


def test_stimuli_export(cli, tmp_path):
    status, _, err = cli("stimuli", "export", tmp_path / "faces", "--set", "n=4", "--set", "gesture=mouth_opening")
    assert status == 0, err
    rows = pd.read_csv(tmp_path / "faces" / "stimuli.csv")
    assert len(rows) == 4 and set(rows.gesture) == {"mouth_opening"}
    assert all((tmp_path / "faces" / f).stat().st_size > 0 for f in rows.file)
    status, _, err = cli("stimuli", "export", tmp_path / "scenes", "--set", "kind=scenes", "--set", "n=2")
    assert status == 0 and len(pd.read_csv(tmp_path / "scenes" / "stimuli.csv")) == 2
    # a folder with a set is refused, or (--overwrite) the new set replaces it, old images gone
    status, _, err = cli("stimuli", "export", tmp_path / "faces", "--set", "n=2")
    assert status == 2 and "already holds files" in err and "--overwrite" in err
    status, _, err = cli("stimuli", "export", tmp_path / "faces", "--set", "n=2", "--overwrite")
    assert status == 0 and sorted(p.name for p in (tmp_path / "faces").iterdir()) == [
        "face_00000.png", "face_00001.png", "stimuli.csv"]
    (tmp_path / "faces" / "notes.txt").write_text("mine")
    status, _, err = cli("stimuli", "export", tmp_path / "faces", "--set", "n=2", "--overwrite")
    assert status == 2 and "not a stimulus set" in err
    assert (tmp_path / "faces" / "notes.txt").read_text() == "mine"


def test_replicate_gaze_following(cli, tmp_path):
    status, out, err = cli("replicate", "gaze_following", "--out", tmp_path)
    assert status == 0, err
    assert (tmp_path / "fig7b_pose_likelihood.png").stat().st_size > 0


def test_replicate_object_lift(cli, tmp_path):
    status, out, err = cli("replicate", "object_lift", "--out", tmp_path, "--quick")
    assert status == 0, err
    for f in ("fig8_switch.png", "fig9_left_prior_forward.png", "fig9_right_pushes.png",
              "figures_object_lift.csv"):
        assert (tmp_path / f).stat().st_size > 0, f
    # beside another paradigm's replication in the same folder, each keeps its numbers
    assert cli("replicate", "gaze_following", "--out", tmp_path)[0] == 0
    assert {"figures_object_lift.csv", "figures_gaze_following.csv"} <= {p.name for p in tmp_path.iterdir()}
    figs = pd.read_csv(tmp_path / "figures_object_lift.csv")
    assert (figs.figure == "9 right").sum() >= 6 and "switch iteration" in set(figs.quantity)


# ---- bad input: one line on stderr, exit 2, nothing half-written ---------------------
def _bad(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


BAD_LAYOUTS = {
    "no_start.txt": ("...\n.1.\n", "no start"),
    "two_starts.txt": ("S.S\n.1.\n", "second start"),
    "unknown.txt": ("S.?\n.1.\n", "1:3: not a layout character"),
    "ragged.txt": ("S..\n.1\n", "ragged"),
    "unreachable.txt": ("S#.\n##1\n", "cannot be reached"),
}


def _cases(tmp_path):
    out = tmp_path / "out"
    layouts = {k: _bad(tmp_path, k, v[0]) for k, v in BAD_LAYOUTS.items()}
    afile = _bad(tmp_path, "a_file", "x")
    cases = [
        (["run", "no_such_paradigm", "--out", out], "unknown paradigm"),
        (["run", "--set", "colour=red", "--out", out], "unknown --set key"),
        (["run", "--set", "nokeyvalue", "--out", out], "KEY=VALUE"),
        (["run", "--subjects", "0", "--out", out], "--subjects"),
        (["run", "--subjects", "-3", "--out", out], "--subjects"),
        (["run", "--age", "400", "--out", out], "outside the"),
        (["run", "--age", "-10", "--out", out], "outside the"),
        (["run", "--set", "goal_prior=0.5,0.3,0.1", "--out", out], "sum to 1"),
        (["run", "--set", "goal_prior=0.5,0.5", "--out", out], "one per goal"),
        (["run", "maze_world", "--set", "demos=1,2", "--set", "protocol=paper", "--out", out],
         "one per goal"),
        (["run", "maze_world", "--set", "demos=1,2", "--out", out], "protocol=paper"),
        (["run", "--set", "p_success=0.9,0.9", "--out", out], "5 comma-separated"),
        (["run", "--set", "babbling_steps=many", "--out", out], "whole number"),
        (["run", "--condition", "nonsense", "--out", out], "unknown condition"),
        (["run", "--workers", "0", "--out", out], "--workers"),
        (["run", "--timeline", "1,2", "--out", out], "--timeline"),
        (["run", "--out", afile], "is a file"),
        (["run", "--out", afile / "sub"], "cannot write"),
        (["run", "--set", f"layout={tmp_path / 'missing.txt'}", "--out", out], "cannot read layout"),
        (["report", tmp_path / "nothing_here"], "no results"),
        (["report", tmp_path], "no results"),
        (["replicate", "nope", "--out", out], "unknown paradigm"),
        (["demo", "maze_world", "--out", tmp_path / "x.mp4"], ".gif"),
        (["frobnicate"], "invalid choice"),
        (["run", "object_lift", "--set", "demos=-3", "--out", out], "demos: must be between 0 and 100,"),
        (["run", "object_lift", "--set", "styles=right_down_high,flying", "--out", out], "unknown action style"),
        (["run", "object_lift", "--set", "epsilon=abc", "--out", out], "epsilon: expected a number"),
        (["run", "object_lift", "--set", "epsilon=nan", "--out", out], "epsilon: expected a finite number"),
        (["run", "body_babbling", "--set", "bins=1", "--out", out], "bins: must be between"),
        (["stimuli", "export", out, "--set", "pan=400"], "pan 400 is outside"),
        (["stimuli", "export", out, "--set", "gesture=wink"], "--set gesture: choose one of"),
        (["stimuli", "export", out, "--set", "colour=red"], "unknown --set key"),
        (["run", "gaze_following", "--age", "30", "--out", out], "outside the ages gaze_following accepts"),
    ]
    for name, (_, words) in BAD_LAYOUTS.items():
        cases.append((["run", "--set", f"layout={layouts[name]}", "--out", out], words))
    return cases, out


def test_every_bad_input_is_one_line_exit_2(cli, tmp_path):
    cases, out = _cases(tmp_path)
    for argv, words in cases:
        status, stdout, err = cli(*argv)
        assert status == 2, (argv, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, (argv, err)
        assert words in lines[0], (argv, lines[0])
        assert "Traceback" not in err
        assert not out.exists() or not any(out.iterdir()), argv


def test_layout_errors_carry_line_and_column(cli, tmp_path):
    p = _bad(tmp_path, "bad.txt", "S..\n.1.\n..?\n")
    status, _, err = cli("run", "--set", f"layout={p}", "--out", tmp_path / "o")
    assert status == 2 and f"{p}:3:3:" in err


def test_corrupt_results_are_refused(cli, runs, tmp_path):
    import shutil
    dst = tmp_path / "copy"
    shutil.copytree(runs / "w1", dst)
    with open(dst / "maze_world" / "subjects.csv", "a") as f:
        f.write("garbage\n")
    status, _, err = cli("report", dst)
    assert status == 2 and "does not match" in err


def test_console_script_end_to_end(tmp_path):
    """The installed command, as a user runs it: no traceback on bad input."""
    exe = Path(sys.executable).parent / "infantsim"
    r = subprocess.run([str(exe), "run", "--subjects", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_list_shows_each_paradigms_settings_in_full(cli):
    from infantsim.lab import registry
    from infantsim.protocol import accepts
    for name, p in registry.paradigms().items():
        status, out, _ = cli("list", name)
        assert status == 0, name
        for c in p.conditions:
            assert f"    {c}" in out, (name, c)
        for m in p.design.measures:
            assert f"    {m.name} [{m.kind}" in out, (name, m.name)
        for k, st in p.settings.items():
            assert f"    {k} = " in out and st.help in out, (name, k)
            assert accepts(st.parse) in out
    status, _, err = cli("list", "nope")
    assert status == 2 and err.count("\n") == 1


def test_every_subcommand_says_what_it_does_with_an_example(capsys):
    from infantsim.lab.cli import main
    for cmd in ("list", "run", "report", "replicate", "demo", "stimuli"):
        with pytest.raises(SystemExit) as e:
            main([cmd, "--help"])
        out = capsys.readouterr().out
        assert e.value.code == 0 and "Example: infantsim " in " ".join(out.split()), cmd


def _edit(text: str, **fields) -> str:
    for key, value in fields.items():
        text = re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", text, count=1)
    return text


@pytest.mark.parametrize("name", ["maze_world", "body_babbling", "object_lift", "facial_imitation",
                                  "gaze_following", "failed_intent"])
def test_a_study_file_runs_as_its_command_line_does(cli, tmp_path, name):
    from infantsim.lab import registry
    p = registry.get(name)
    study = tmp_path / "study.toml"
    assert cli("init", study, "--paradigm", name)[0] == 0
    cond, age = p.default_conditions[0], p.default_ages[-1]
    study.write_text(_edit(study.read_text(), conditions=f'["{cond}"]', ages_months=f"[{age!r}]",
                           n_per_cell="1", out=f'"{tmp_path / "a"}"', seed="5"))
    status, _, err = cli("run", study, "--no-progress", "--workers", "1")
    assert status == 0, err
    assert cli("run", name, "--seed", "5", "--subjects", "1", "--age", str(age), "--condition",
               cond, "--out", tmp_path / "b", "--no-progress", "--workers", "1")[0] == 0
    for f in ("subjects.csv", "trials.csv"):
        assert (tmp_path / "a" / name / f).read_bytes() == (tmp_path / "b" / name / f).read_bytes()
    ma, mb = (json.loads((tmp_path / x / name / "manifest.json").read_text()) for x in "ab")
    assert ma.pop("study") == study.read_text()
    ma.pop("command"), mb.pop("command")
    assert ma == mb
    # the manifest turns back into the study file that repeats the run
    again = tmp_path / "again.toml"
    assert cli("init", again, "--from", tmp_path / "b" / name)[0] == 0
    text = again.read_text()
    assert f'"{cond}"' in text and "n_per_cell = 1" in text and "seed = 5" in text


def test_a_malformed_study_file_gets_one_line_with_its_line(cli, tmp_path):
    cases = {
        '[study]\nparadigm = "gaze_following"\n[design]\nn_per_cell = "x"\n': "line 4",
        '[study]\nparadigm = "nope"\n': "line 2",
        "[study\nparadigm = 1\n": "line 1",
        '[study]\nparadigm = "gaze_following"\n[settings]\ntrials = 1000\n': "line 4",
        '[study]\nparadigm = "gaze_following"\n[design]\nconditions = ["eyes_shut"]\n': "line 4",
        '[study]\nparadigm = "gaze_following"\n[colours]\nx = 1\n': "line 3",
        '[study]\nparadigm = "gaze_following"\n[[hypothesis]]\nmeasure = "nope"\nfactor = "condition"\n'
        'levels = ["eyes_open", "eyes_closed"]\ndirection = "greater"\n': "line 4",
    }
    for text, where in cases.items():
        f = tmp_path / "s.toml"
        f.write_text(text)
        status, _, err = cli("run", f)
        assert status == 2 and err.count("\n") == 1 and where in err, (text, err)


def test_a_per_age_cap_keeps_the_first_infants_of_the_plan(cli, tmp_path):
    common = ["gaze_following", "--age", "9", "12", "--condition", "eyes_open", "--subjects", "3",
              "--no-progress", "--workers", "1"]
    assert cli("run", *common, "--out", tmp_path / "full")[0] == 0
    assert cli("run", *common, "--cap", "9=1", "--out", tmp_path / "cap")[0] == 0
    full = pd.read_csv(tmp_path / "full" / "gaze_following" / "subjects.csv")
    cap = pd.read_csv(tmp_path / "cap" / "gaze_following" / "subjects.csv")
    assert cap.groupby("age_months").size().to_dict() == {9.0: 1, 12.0: 3}
    kept = full.set_index("subject").loc[cap.subject]
    assert (kept.looking_score.to_numpy() == cap.looking_score.to_numpy()).all()   # same infants
    study = tmp_path / "s.toml"
    study.write_text('[study]\nparadigm = "gaze_following"\nout = "%s"\n[design]\n'
                     'conditions = ["eyes_open"]\nages_months = [9.0, 12.0]\nn_per_cell = 3\n'
                     'caps = { "9" = 1 }\n' % (tmp_path / "st"))
    assert cli("run", study, "--no-progress", "--workers", "1")[0] == 0
    assert ((tmp_path / "st" / "gaze_following" / "subjects.csv").read_bytes()
            == (tmp_path / "cap" / "gaze_following" / "subjects.csv").read_bytes())


def test_apa_method_states_the_counterbalancing(cli, tmp_path):
    for scheme, words in (("latin_square", "cyclic Latin square"), ("none", "the same for every")):
        out = tmp_path / scheme
        assert cli("run", "facial_imitation", "--subjects", "2", "--age", "0", "--condition", "aim",
                   "--set", f"counterbalance={scheme}", "--out", out)[0] == 0
        status, text, _ = cli("report", out, "--format", "apa")
        assert status == 0 and words in text
