"""`infantsim fit` says what it did not find (issue 27): honest profile intervals, an
estimate on a bound flagged, a setting the data do not identify not "recovered", and a
failed recovery exits 1; `--out` writes the fit's tables and its profile plot."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from infantsim.analysis import fit

DATA = Path(__file__).parent / "data"


def test_one_inside_point_still_gives_an_interval_of_the_grid_resolution():
    xs = [0.25, 0.5, 1.0, 2.0, 4.0]
    ds = [40.0, 20.0, 0.0, 30.0, 50.0]
    assert fit.profile_interval(xs, ds, 0.0, 0.25, 4.0) == (0.5, 2.0)
    # inside up to the range's end: open at the bound
    assert fit.profile_interval(xs, [9, 5, 2, 1, 0], 0.0, 0.25, 4.0) == (0.5, 4.0)
    assert fit.profile_interval(xs, [0, 0, 0, 0, 0], 0.0, 0.25, 4.0) == (0.25, 4.0)


def test_flags_say_what_an_estimate_cannot_claim():
    free = {"a": (0.25, 4.0)}
    assert fit.flags({"a": 4.0}, {"a": (2.0, 4.0)}, free)["a"] == [
        "on the bound 4", "the interval reaches a bound of the range"]
    assert fit.flags({"a": 1.0}, {"a": (0.25, 4.0)}, free)["a"] == [
        "not identified: the interval spans the whole range"]
    assert fit.flags({"a": 1.0}, {"a": (0.5, 2.0)}, free)["a"] == []


def test_two_settings_each_get_a_profile_interval():
    """A known bowl in two settings, fitted through the Objective's interface."""
    truth = {"x": 1.0, "y": 2.0}

    def simulate(values, conditions, ages, n, seed):
        rng = np.random.default_rng(seed)
        m = 0.3 * values["x"] + 0.1 * values["y"]            # cell 1 reads x and y
        k = 0.05 * values["y"]                               # cell 2 reads y
        rows = [{"condition": "c", "age_months": 1.0, "m": m + rng.normal(0, 0.05)} for _ in range(n)]
        rows += [{"condition": "c", "age_months": 2.0, "m": k + rng.normal(0, 0.05)} for _ in range(n)]
        return pd.DataFrame(rows)

    study = {"n": 40, "seed": 1, "conditions": ["c"], "ages": [1.0, 2.0], "paradigm": None}
    free = {"x": (0.0, 3.0), "y": (0.0, 4.0)}
    rec = fit.recovery(study, simulate, ["m"], free, truth, n=40, seed=1, grid=9)
    assert set(rec["interval"]) == {"x", "y"}
    for k in truth:
        lo, hi = rec["interval"][k]
        assert lo <= truth[k] <= hi and (lo, hi) != free[k], (k, lo, hi)
    assert rec["recovered"]


@pytest.mark.slow
def test_a_setting_the_data_do_not_identify_is_not_recovered_and_exits_1(cli, tmp_path):
    """The maze has no object play: its rate moves nothing, so every candidate fits alike.
    Before, such a fit printed "recovered"; now it says "not identified" and exits 1."""
    from infantsim.lab.cli import main
    assert main(["run", "maze_world", "--subjects", "4", "--age", "6", "--condition", "standard",
                 "--set", "intent_trials=3", "--seed", "2", "--no-accounts", "--no-progress",
                 "--workers", "2", "--out", str(tmp_path / "d")]) == 0
    study = tmp_path / "s.toml"
    study.write_text('[study]\nparadigm = "maze_world"\nseed = 3\n[design]\nconditions = '
                     '["standard"]\nages_months = [6.0]\nn_per_cell = 4\n[settings]\nintent_trials = 3\n')
    status, out, err = cli("fit", study, "--data", tmp_path / "d" / "maze_world" / "subjects.csv",
                           "--free", "experience.object_play=0.5:2", "--grid", "3",
                           "--workers", "2", "--out", tmp_path / "fit")
    assert status == 1, err
    assert "not identified" in out and "not recovered" in out
    est = pd.read_csv(tmp_path / "fit" / "estimates.csv")
    assert est["flags"].iloc[0].startswith("not identified")
    assert (tmp_path / "fit" / "profile.png").stat().st_size > 0
    assert not pd.read_csv(tmp_path / "fit" / "recovery.csv").recovered.iloc[0]


@pytest.mark.slow
def test_fit_recovers_two_known_experience_rates():
    """Issue 27: data simulated with two known settings are fitted back within both
    intervals (maze, 3 and 6 months, 30 per cell, tests/data/maze_fit.toml)."""
    from infantsim.lab import study
    from infantsim.lab.runner import study_simulator
    s = study.load(DATA / "maze_fit.toml")
    free = {"experience.watched_actions": (0.25, 4.0), "experience.babbling": (0.25, 4.0)}
    truth = {"experience.watched_actions": 1.0, "experience.babbling": 1.0}
    rec = fit.recovery(s, study_simulator(s, 2), ["imitation_success", "intent_accuracy"], free,
                       truth, n=30, seed=3, grid=9)
    for k in truth:
        lo, hi = rec["interval"][k]
        assert lo <= truth[k] <= hi, (k, rec["interval"][k], rec["estimate"][k])
    assert rec["recovered"], rec["flags"]


@pytest.mark.slow
def test_a_fit_predicts_held_out_infants_better_than_the_unfitted_model(cli, tmp_path):
    """`fit --holdout`: infants simulated at a quarter of the schedule's watched actions
    (two runs, two seeds: one to fit, one held out) are predicted better at the estimate
    than with the study's own rate (1), and the holdout tables are written."""
    from infantsim.lab.cli import main
    for name, seed in (("fit", "11"), ("held", "12")):
        assert main(["run", "maze_world", "--subjects", "12", "--age", "3", "6", "--condition",
                     "standard", "--set", "intent_trials=3", "--set", "experience.watched_actions=0.25",
                     "--seed", seed, "--no-accounts", "--no-progress", "--workers", "2",
                     "--out", str(tmp_path / name)]) == 0
    status, out, err = cli("fit", DATA / "maze_fit.toml",
                           "--data", tmp_path / "fit" / "maze_world" / "subjects.csv",
                           "--holdout", tmp_path / "held" / "maze_world" / "subjects.csv",
                           "--free", "experience.watched_actions=0.1:2", "--grid", "5",
                           "--no-recovery", "--workers", "2", "--out", tmp_path / "f")
    assert status == 0, err
    line = next(x for x in out.splitlines() if x.startswith("holdout (subjects.csv"))
    at_fit, unfitted = map(float, re.search(r"distance ([\d.]+) over .* estimate, ([\d.]+) with",
                                             line).groups())
    assert at_fit < unfitted, line
    assert set(pd.read_csv(tmp_path / "f" / "holdout.csv").columns) >= {"mean_obs", "mean_sim", "chi2"}
    assert len(pd.read_csv(tmp_path / "f" / "holdout_scores.csv")) >= 1


def test_three_settings_are_found_by_the_global_search_each_with_an_interval():
    """A known bowl in three settings (one cell each, and one reading two of them): the
    global search (differential evolution) recovers each inside an interval narrower
    than its range, and a setting no cell reads is flagged not identified."""
    truth = {"x": 1.0, "y": 2.0, "z": 0.5}

    def simulate(values, conditions, ages, n, seed):
        rng = np.random.default_rng(seed)
        means = {1.0: 0.3 * values["x"], 2.0: 0.05 * values["y"] + 0.1 * values["x"],
                 3.0: 0.4 * values["z"]}
        return pd.DataFrame([{"condition": "c", "age_months": a, "m": m + rng.normal(0, 0.05)}
                             for a, m in means.items() for _ in range(n)])

    study = {"n": 40, "seed": 1, "conditions": ["c"], "ages": [1.0, 2.0, 3.0], "paradigm": None}
    free = {"x": (0.0, 3.0), "y": (0.0, 4.0), "z": (0.0, 2.0)}
    rec = fit.recovery(study, simulate, ["m"], free, truth, n=40, seed=1, grid=9)
    for k in truth:
        lo, hi = rec["interval"][k]
        assert lo <= truth[k] <= hi and (lo, hi) != free[k], (k, lo, hi, rec["estimate"])
    assert rec["recovered"]
    population = 2 ** int(np.ceil(np.log2(fit.GLOBAL_POPSIZE * 3)))     # Sobol's start
    assert rec["evaluations"] <= (fit.GLOBAL_ITERATIONS + 1) * population + 3 * 9

    def blind(values, conditions, ages, n, seed):       # nothing reads w
        return simulate({k: values[k] for k in truth}, conditions, ages, n, seed)
    got = fit.fit(study, blind, simulate(truth, None, None, 40, 9), ["m"],
                  {**free, "w": (0.0, 1.0)}, n=40, seed=1)
    assert got["flags"]["w"] == ["not identified: the interval spans the whole range"]
