"""The table of constants (issue 26): every paradigm declares its constants with a valid
provenance, each value is the live module's, and the README's table is what the command
generates."""

import csv
import importlib
import io
import re
from dataclasses import replace
from pathlib import Path

import pytest

from infantsim import constants as C
from infantsim import development
from infantsim.lab import registry
from infantsim.protocol import Setting, parse_float

ROOT = Path(__file__).resolve().parent.parent
MARKER = "<!-- from: infantsim list --format md -->\n"
CITES = re.compile(r"\b(19|20)\d\d\b|\bEq\. \d")
SHARED_MODULES = {"development": "infantsim.development", "perception": "infantsim.perception",
                  "stages": "infantsim.stages"}


def rows(name):
    return {c.name: c for c in registry.constants(name)}


def test_every_paradigm_declares_its_constants_with_a_valid_provenance():
    for name, p in registry.paradigms().items():
        assert registry.constants_module(name) is not None, f"{name} has no constants.py"
        table = registry.constants(name)
        for c in table:
            assert c.provenance in C.PROVENANCES and c.source, (name, c.name)
            if c.provenance == "published":
                assert CITES.search(c.source), f"{name}: {c.name} is published but cites nothing"
        settings = [c.name for c in table if c.kind == "setting"]
        assert settings == list(p.settings), name     # every setting, in order, at its default
        assert [c for c in table if c.kind == "constant"], f"{name} declares no constant"


def test_a_provenance_outside_the_four_is_refused():
    with pytest.raises(ValueError, match="provenance"):
        C.Constant("x", 1, "tuned", "a check failed")
    with pytest.raises(ValueError, match="source"):
        C.Constant("x", 1, "ours", "")


def _module_of(paradigm: str, prefix: str):
    if prefix in SHARED_MODULES:
        return importlib.import_module(SHARED_MODULES[prefix])
    try:
        return importlib.import_module(f"infantsim.paradigms.{paradigm}.{prefix}")
    except ModuleNotFoundError:
        return None


def test_every_named_module_constant_is_the_live_value():
    checked = 0
    for name in registry.paradigms():
        for c in registry.constants(name):
            m = re.fullmatch(r"(\w+)\.([A-Z_]+)", c.name)
            module = m and _module_of(name, m.group(1))
            live = getattr(module, m.group(2)) if module else None
            if not isinstance(live, (int, float, str, tuple, list, frozenset, set)):
                continue                    # e.g. the Timeline, shown as its fields
            if isinstance(live, (set, frozenset)):
                live = sorted(live)
            assert C.show(c.value) == C.show(live), (name, c.name)
            checked += 1
    assert checked >= 20


def test_the_table_follows_the_code(monkeypatch):
    from infantsim.paradigms.failed_intent import experience
    monkeypatch.setattr(development, "EXPERIENCE_CV", 0.5)
    monkeypatch.setattr(experience, "N_STATES", 999)
    assert rows("maze_world")["development.EXPERIENCE_CV"].value == 0.5
    fi = rows("failed_intent")
    assert fi["experience.N_STATES"].value == 999
    assert fi["new_learner: goal_space"].value == 999     # read off a learner built now
    # the object-play ramp is read off development.share, not copied
    monkeypatch.setattr(development, "share", lambda kind, age: max(0.0, min(0.4, (age - 2) / 20)))
    assert C.show(rows("gaze_following")["development.share(object_play)"].value) == \
        "onset 2, full at 10, share 0.4"


def test_settings_come_from_the_settings_dict_with_one_shared_provenance():
    p = registry.get("gaze_following")
    settings = {k: st for k, st in p.settings.items() if k != "pooling"}   # removed: vanishes
    settings["prior_odds"] = Setting(1.0, parse_float(0.0, 1e6), "prior odds")
    settings["trials"] = Setting(7, settings["trials"].parse, settings["trials"].help)
    settings["mystery"] = Setting(3, parse_float(), "undeclared")
    declared = registry.constants_module("gaze_following")
    table = {c.name: c for c in C.paradigm_rows(replace(p, settings=settings), declared)}
    assert "pooling" not in table and table["trials"].value == 7
    odds = table["prior_odds"]
    assert (odds.value, odds.provenance) == (1.0, "ours") and "Kass & Raftery 1995" in odds.source
    assert table["mystery"].provenance == "unknown"


def test_a_derived_default_is_shown_as_the_paradigm_resolves_it():
    from infantsim.paradigms.failed_intent import protocol
    rate = rows("failed_intent")["adult_goal_rate"]
    assert C.show(rate.value) == f"{protocol.SHARED_ONLY['adult_goal_rate']:g} (derived)"


def test_the_known_cases_are_marked():
    from infantsim.paradigms.maze_world import protocol
    fi, maze = rows("failed_intent"), rows("maze_world")
    assert fi["experience.N_STATES"].changed_after_result is True      # 24 -> 336 states
    assert maze["evidence unit"].changed_after_result is True          # d07f04b
    assert maze["make_learner: goal_space"].value == protocol._layout("paper").n_states
    assert rows("gaze_following")["self_closed_share"].provenance == "calibrated"


def test_list_paradigm_shows_the_section(cli):
    for name in registry.paradigms():
        status, out, _ = cli("list", name)
        assert status == 0
        assert out.index("  settings (--set") < out.index("  constants that shape its results")
        for c in registry.constants(name):
            assert f"{'setting ' * (c.kind == 'setting')}{c.name} = {C.show(c.value)}; " \
                   f"{c.provenance}; " in out, (name, c.name)
        marked = [c for c in registry.constants(name) if c.changed_after_result]
        assert out.count("[changed after a result]") == len(marked), name


def test_list_csv_is_the_table(cli):
    status, out, _ = cli("list", "failed_intent", "--format", "csv")
    got = list(csv.DictReader(io.StringIO(out)))
    names = [c.name for c in registry.constants("failed_intent")]
    assert status == 0 and [r["name"] for r in got] == names
    assert {r["paradigm"] for r in got} == {"failed_intent"}
    states = next(r for r in got if r["name"] == "experience.N_STATES")
    assert states["changed_after_result"] == "yes"


def test_the_docs_table_is_what_the_command_generates(cli):
    readme = (ROOT / "docs" / "model.md").read_text()
    assert readme.count(MARKER) == 1
    block = readme.split(MARKER, 1)[1]
    block = block[:block.index("\n\n")] + "\n" if "\n\n" in block else block
    status, out, _ = cli("list", "--format", "md")
    assert status == 0
    assert block == out, ("docs/model.md's table of constants differs from `infantsim list "
                          "--format md`: replace the table after the marker with its output")
