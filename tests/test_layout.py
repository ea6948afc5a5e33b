import pytest
from hypothesis import given, settings, strategies as st

from infantsim import InfantsimError, LayoutError
from infantsim.stimuli.mazes import load_layout, parse_layout, random_maze, shipped_layouts

import numpy as np


def test_paper_layout_follows_fig3a():
    lay = load_layout("paper")
    assert (lay.width, lay.height) == (20, 20)
    assert lay.start == (1, 1)
    assert lay.goals[0] == (19, 19) and lay.goals[1] == (8, 1) and len(lay.goals) == 3
    assert lay.state((1, 1)) == 0 and lay.xy(lay.state((19, 19))) == (19, 19)
    assert "paper" in shipped_layouts()


def test_coordinates_are_the_papers():
    lay = parse_layout("..1\n#..\nS.#\n")
    assert lay.start == (1, 1)                 # bottom-left
    assert lay.goals == ((3, 3),)              # top-right
    assert not lay.free[0, 2] and not lay.free[1, 0]   # (3,1) and (1,2) are walls


@pytest.mark.parametrize("text, line, col, words", [
    ("...\n.1.\n...\n", 1, 1, "no start"),
    ("S..\n.1.\n..S\n", 3, 3, "second start"),
    ("S..\n.x.\n.1.\n", 2, 2, "unknown character"),
    ("S..\n.1\n...\n", 2, 3, "ragged"),
    ("S.#\n.##\n#.1\n", 3, 3, "cannot be reached"),
    ("S..\n.1.\n..3\n", 3, 3, "without gaps"),
    ("S1.\n...\n..1\n", 3, 3, "twice"),
    ("", 1, 1, "empty"),
])
def test_malformed_layouts_give_line_and_column(text, line, col, words):
    with pytest.raises(LayoutError) as e:
        parse_layout(text, "maze.txt")
    assert (e.value.line, e.value.column) == (line, col)
    assert words in str(e.value) and f"maze.txt:{line}:{col}:" in str(e.value)


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="#.S123x\n \r", max_size=60))
def test_parser_accepts_or_names_the_fault(text):
    try:
        lay = parse_layout(text)
    except LayoutError as e:
        assert e.line >= 1 and e.column >= 1
    else:
        assert lay.free[lay.start[1] - 1, lay.start[0] - 1]
        assert len(lay.goals) >= 1


def test_unknown_layout_name():
    with pytest.raises(InfantsimError, match="unknown layout"):
        load_layout("no_such_maze")


@pytest.mark.parametrize("size", [5, 10, 20, 33])
def test_random_mazes_are_valid(size):
    lay = random_maze(size, size, 3, np.random.default_rng(size))
    again = parse_layout(lay.to_text())        # round trip through the text format
    assert again.goals == lay.goals and again.start == lay.start
