"""Property-based tests (hypothesis): every parser and the command line as a whole either
succeed or refuse with one line that names the fault; they never crash."""

import contextlib
import io
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, event, given, strategies as st

from infantsim.lab import registry
from infantsim.errors import InfantsimError
from infantsim.learner import Learner
from infantsim.models import TabularForwardModel
from infantsim.protocol import SubjectResult
from infantsim.stages import Stage, Timeline
from infantsim.stimuli.mazes import parse_layout, random_maze

PARADIGMS = registry.paradigms()
KEYS = sorted((name, key) for name, p in PARADIGMS.items() for key in p.settings)
# texts that sit on the edges of what parsers accept
EDGES = ["", " ", "0", "1", "-1", "2", "0.5", "1e309", "-1e309", "nan", "inf", "true", "no",
         "1,2", "0.2,0.3,0.5", "1,,2", ",", "paper", "map", "sample", "bip", "open", "maze",
         "right_down_high", "9" * 30, "1_000", "0x10", "é", "a=b", "\x00"]
texts = st.one_of(st.sampled_from(EDGES), st.text(max_size=20))


def one_line(e: Exception) -> bool:
    return "\n" not in str(e) and len(str(e)) > 0


@pytest.mark.parametrize("name,key", KEYS, ids=[f"{n}.{k}" for n, k in KEYS])
@given(text=texts)
def test_every_set_parser_parses_or_names_its_key(name, key, text):
    setting = PARADIGMS[name].settings[key]
    try:
        value = setting.parse(key, text)
    except InfantsimError as e:
        assert one_line(e) and key in str(e)
    else:
        if isinstance(value, float):
            assert math.isfinite(value)


@given(name=st.sampled_from(sorted(PARADIGMS)), data=st.data())
def test_settings_together_resolve_or_refuse(name, data):
    """Any mix of --set values, in any condition: parameters, or a one-line refusal."""
    p = PARADIGMS[name]
    keys = data.draw(st.lists(st.sampled_from(sorted(p.settings)), max_size=4, unique=True))
    overrides = {k: data.draw(texts) for k in keys}
    condition = data.draw(st.sampled_from(sorted(p.conditions)))
    try:
        params = p.parameters(overrides, condition)
    except InfantsimError as e:
        assert one_line(e)
    else:
        assert set(p.settings) <= set(params)


@given(st.one_of(st.text(max_size=30), st.lists(st.floats(allow_nan=True), max_size=7)
                 .map(lambda v: ",".join(map(str, v)))))
def test_timeline_parses_or_refuses(text):
    try:
        t = Timeline.parse(text)
    except InfantsimError as e:
        assert one_line(e)
    else:
        assert t.to_text() and Timeline.parse(t.to_text()) == t


@given(st.lists(st.one_of(st.text(max_size=15),
                          st.builds("{}={}".format, st.sampled_from(
                              ["kind", "n", "seed", "pan", "tilt", "eyes_open", "gesture",
                               "radius", "n_objects", "colour"]), texts)), max_size=4))
def test_stimulus_sets_parse_or_refuse(items):
    from infantsim.stimuli.export import parse_sets
    try:
        parse_sets(items)
    except InfantsimError as e:
        assert one_line(e)


@given(st.text(max_size=80))
def test_layout_parser_never_crashes_on_any_text(text):
    from infantsim.errors import LayoutError
    try:
        lay = parse_layout(text, "any.txt")
    except LayoutError as e:
        assert e.line >= 1 and e.column >= 1 and one_line(e)
    else:
        assert parse_layout(lay.to_text()).goals == lay.goals


@given(st.integers(3, 25), st.integers(3, 25), st.integers(1, 4), st.integers(0, 2**32))
def test_random_mazes_round_trip_through_the_text_format(w, h, k, seed):
    assume(w * h > 2 * k + 4)
    try:
        lay = random_maze(w, h, k, np.random.default_rng(seed))
    except InfantsimError:
        return                                   # too small for k goals: refused, fine
    again = parse_layout(lay.to_text())
    assert (again.free == lay.free).all() and again.goals == lay.goals
    assert again.start == lay.start


counts = st.lists(st.tuples(st.integers(0, 3), st.integers(0, 3), st.integers(0, 3),
                            st.integers(0, 2)), max_size=25)


alphas = st.one_of(st.just(0.0), st.floats(0.0, 2.0))


@given(counts, alphas, alphas, st.booleans(), st.data())
def test_learner_posteriors_never_nan_even_with_zero_counts(seen, a_fwd, a_pri, observed, data):
    """Eq. 5 and Eq. 8 (and the accumulated variant) stay distributions when histograms
    are empty and pseudocounts are 0, where naive products would be 0/0."""
    forward = TabularForwardModel(4, 4, alpha=a_fwd)
    lrn = Learner(4, 4, 3, forward, Stage.INFERRING_INTENT, alpha_prior=a_pri)
    for s, a, s2, g in seen:
        lrn.learn_forward([s], [a], [s2])
        lrn.watch([s, s2], [a], g)
        lrn.observe_goal(g)
    s, a, s2, g = data.draw(st.tuples(st.integers(0, 3), st.integers(0, 3),
                                      st.integers(0, 3), st.integers(0, 2)))
    post = lrn.action_posterior(s, s2, g)
    intent = lrn.intent(s, a if observed else None, s2)
    tracker = lrn.intent_tracker()
    acc = [tracker.update(s, a if observed else None, s2) for _ in range(3)][-1]
    batch = lrn.intent_trajectory([s, s2], [a] if observed else None)[0]
    assert np.allclose(batch, intent, atol=1e-9)
    for p in (post, intent, acc, batch):
        assert np.all(np.isfinite(p)) and np.all(p >= 0) and p.sum() == pytest.approx(1.0)
    e = lrn.action_entropy(s, g)
    assert 0.0 <= e <= math.log(4) + 1e-9


# ---- the command line as a whole ----------------------------------------------------
def _fake_execute(subjects, *args, **kwargs):
    """Stand-in for the subjects themselves (tested per paradigm): instant, seeded records,
    so every generated command line exercises planning, records, merging and tables."""
    for s in subjects:
        rng = np.random.default_rng(s.seed)
        p = registry.get(s.paradigm)
        yield s.subject, SubjectResult({m: float(rng.random()) for m in p.measures},
                                       [{"phase": "x", "value": float(rng.random())}])


def _fake_hook(self, name):
    return lambda *a, **k: None


values = {
    "--subjects": ["1", "2", "0", "-1", "x", "1.5", ""],
    "--seed": ["0", "7", "-1", "x", "99999999999999999999"],
    "--age": ["18", "0", "-1", "9", "0.5", "400", "nan", "inf", "x"],
    "--condition": sorted({c for p in PARADIGMS.values() for c in p.conditions}) + ["zzz"],
    "--set": [f"{k}={v}" for _, k in KEYS[::3] for v in ("1", "0", "x")] + ["a", "=", "k="],
    "--timeline": ["-3,0,9,18,36", "1,2", "x", "5,4,3,2,1", "-3,0,9,18,nan"],
    "--workers": ["1", "0", "-2", "x"],
    "--backend": ["local", "dask", "slurm"],
    "--scheduler": ["tcp://127.0.0.1:1"],
    "--format": ["md", "csv", "latex", "html", "pdf"],
    "--quick": [], "--no-progress": [], "--overwrite": [], "--help": [],
}
words = st.one_of(st.sampled_from(sorted(PARADIGMS) + ["nope", "export", "-", "--"]),
                  st.text(max_size=8))


@st.composite
def argv(draw):
    cmd = draw(st.sampled_from(["list", "run", "run", "run", "report", "replicate", "demo",
                                "stimuli", "frobnicate", ""]))
    out = [cmd] if cmd else []
    for _ in range(draw(st.integers(0, 6))):
        if draw(st.booleans()):
            flag = draw(st.sampled_from(sorted(values) + ["--out", "--bogus"]))
            out.append(flag)
            if flag == "--out":
                out.append(draw(st.sampled_from(["OUT", "OUT/sub", "FILE", "FILE/x", "OUT/a.gif"])))
            elif values.get(flag):
                out.append(draw(st.sampled_from(values[flag])))
        else:
            out.append(draw(words))
    if draw(st.booleans()) and "--out" not in out and cmd in ("run", "replicate", "demo"):
        out += ["--out", "OUT" if cmd != "demo" else "OUT/a.gif"]
    return out


@given(argv())
def test_any_command_line_succeeds_or_exits_2_with_one_line(monkeypatch_session, args):
    from infantsim.lab.cli import main
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "FILE").write_text("x")
        args = [a.replace("OUT", f"{tmp}/out").replace("FILE", f"{tmp}/FILE") for a in args]
        out, err = io.StringIO(), io.StringIO()
        with (contextlib.chdir(tmp), contextlib.redirect_stdout(out),   # relative paths too
              contextlib.redirect_stderr(err)):
            try:
                status = main(args)
            except SystemExit as e:             # --help: argparse prints usage, exits 0
                status = e.code
        err = err.getvalue()
        event(f"{args[0] if args else '(none)'} -> {status}")
        assert "Traceback" not in err
        assert status in (0, 2), (args, status, err)
        if status == 2:
            lines = err.strip().splitlines()
            assert len(lines) == 1 and lines[0].startswith("infantsim: error: "), (args, err)


def _fake_execute_many(batches, *args, **kwargs):
    for i, subjects in enumerate(batches):
        for k, r in _fake_execute(subjects):
            yield i, k, r


@pytest.fixture(scope="module")
def monkeypatch_session():
    import infantsim.lab.runner as runner
    from infantsim.protocol import Paradigm
    mp = pytest.MonkeyPatch()
    mp.setattr(runner, "execute", _fake_execute)
    mp.setattr(runner, "execute_many", _fake_execute_many)
    mp.setattr(Paradigm, "hook", _fake_hook)
    yield mp
    mp.undo()


# ---- real subjects under any valid settings ---------------------------------------------
MAZE_SETTINGS = {
    "babbling_steps": st.integers(0, 150).map(str),
    "p_success": st.sampled_from(["0.9,0.9,0.7,0.7,0.9", "1,1,1,1,1", "0,0.25,0.7,1,0.5"]),
    "max_steps": st.integers(1, 60).map(str),
    "actions_observed": st.sampled_from(["true", "false"]),
    "goal_observations": st.integers(0, 10).map(str),
    "intent_trials": st.integers(1, 2).map(str),
    "epsilon": st.sampled_from(["0", "0.1", "1"]),
    "babbling_arena": st.sampled_from(["open", "maze"]),
    "action_selection": st.sampled_from(["map", "sample"]),
    "alpha_prior": st.sampled_from(["0", "0.1", "5"]),
    "alpha_forward": st.sampled_from(["0", "0.1"]),
    "observer": st.sampled_from(["greedy", "bip"]),
    "bip_beta": st.sampled_from(["0", "2"]),
    "bip_gamma": st.sampled_from(["0", "0.25", "1"]),
    "demos": st.sampled_from(["0,0,0", "1,0,2", "3,4,3"]),
    "development": st.just("maturation"),
    "protocol": st.just("paper"),              # the paper's amounts need its protocol
}
maze_settings = st.fixed_dictionaries(MAZE_SETTINGS)
experience_settings = st.fixed_dictionaries({
    **{k: v for k, v in MAZE_SETTINGS.items()
       if k not in ("babbling_steps", "goal_observations", "demos", "development", "protocol")},
    "gate": st.sampled_from(["bayes", "evidence", "none"]),
    "usable_evidence": st.sampled_from(["0", "1", "1000"]),
    **{f"experience.{k}": st.sampled_from(["0", "0.05", "0.3"])
       for k in ("babbling", "watched_actions", "object_play", "watched_goals")},
})


@given(st.one_of(maze_settings, experience_settings), st.sampled_from([-1.0, 0.0, 9.0, 18.0]),
       st.integers(0, 2**31))
def test_a_maze_subject_runs_under_any_valid_settings(settings_, age, seed):
    """The real subject, not a stand-in: measures are numbers in range or NaN (nothing to
    measure), never an exception, whatever valid settings and age."""
    from infantsim.lab.runner import plan
    p = PARADIGMS["maze_world"]
    [subject] = plan(p, 1, seed, ages=[age], overrides=settings_)
    m = p.run_subject(subject).measures
    for k in ("imitation_success", "intent_accuracy", "intent_accuracy_accumulated"):
        assert 0.0 <= m[k] <= 1.0, (k, m[k])
    for k in ("bip_accuracy_m1", "bip_accuracy_m2"):
        assert math.isnan(m[k]) if settings_["observer"] == "greedy" else 0 <= m[k] <= 1
    assert 0.0 <= m["forward_model_error"] <= 1.0
