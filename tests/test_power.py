"""Simulation-based power: the vectorised tests, the curve, and pooled against fresh."""

from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from infantsim.analysis import power
from infantsim.lab import study
from infantsim.lab.runner import study_simulator

STUDY = Path(__file__).parent / "data" / "gaze_power.toml"


def test_vectorised_welch_and_tost_match_scipy_and_statsmodels():
    from statsmodels.stats.weightstats import ttost_ind
    rng = np.random.default_rng(0)
    a, b = rng.normal(0.5, 1, (20, 12)), rng.normal(0, 2, (20, 12))
    p = power.welch_p(a, b, "greater")
    q = power.tost_p(a, b, 0.5)
    for k in range(20):
        ref = stats.ttest_ind(a[k], b[k], equal_var=False, alternative="greater")
        assert p[k] == pytest.approx(ref.pvalue)
        sp = np.sqrt((11 * a[k].var(ddof=1) + 11 * b[k].var(ddof=1)) / 22)
        ref_q = ttost_ind(a[k], b[k], -0.5 * sp, 0.5 * sp, usevar="unequal")[0]
        assert q[k] == pytest.approx(ref_q)
    assert (power.welch_p(a, b, "less") == pytest.approx(1 - p))


def test_power_needs_a_hypothesis_and_a_sane_grid(cli, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[study]\nparadigm = "gaze_following"\n')
    status, _, err = cli("power", f, "--out", tmp_path / "p")
    assert status == 2 and "hypothesis" in err and err.count("\n") == 1
    status, _, err = cli("power", STUDY, "--n", "8:4:2", "--out", tmp_path / "p")
    assert status == 2 and "--n" in err


@pytest.mark.slow
def test_gaze_power_curve_is_monotone_with_n_for_80_percent():
    # eyes open against eyes closed at 10 months, N = 8..64, 1,000 replications
    s = study.load(STUDY)
    df = power.run_power(s, study_simulator(s, 2), list(range(8, 65, 8)), 1000)
    rows = df.to_dict("records")
    for a, b in zip(rows, rows[1:]):              # monotone within the CIs
        assert b["power"] >= a["ci_low"] and a["power"] <= b["ci_high"]
    assert power.n_for(rows, 0.8) is not None


@pytest.mark.slow
def test_pooled_and_fresh_power_agree_within_their_cis():
    s = study.load(STUDY)
    ns = [8, 12]
    pooled = power.run_power(s, study_simulator(s, 2), ns, 400)
    fresh = power.run_power(s, study_simulator(s, 2), ns, 100, fresh=True)
    for p, f in zip(pooled.itertuples(), fresh.itertuples()):
        assert p.n_per_cell == f.n_per_cell
        assert p.ci_low <= f.ci_high and f.ci_low <= p.ci_high, (p, f)


@pytest.mark.slow
def test_fit_recovers_a_known_experience_rate():
    from infantsim.analysis import fit
    s = study.load(Path(__file__).parent / "data" / "maze_fit.toml")
    free = {"experience.watched_actions": (0.25, 4.0)}
    rec = fit.recovery(s, study_simulator(s, 2), ["imitation_success", "intent_accuracy"], free,
                       {"experience.watched_actions": 1.0}, n=30, seed=3, grid=7)
    lo, hi = rec["interval"]["experience.watched_actions"]
    assert rec["recovered"] and lo < 1.0 < hi and hi / lo < 16        # informative, and right
