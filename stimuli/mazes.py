"""Maze layouts: the plain-text format, its parser, and generators.

Format: one character per cell, rows from top to bottom. ``#`` wall, ``.`` free,
``S`` the start, ``1``-``9`` goals (numbered 1..k, each once). Coordinates are the
paper's: x left to right, y bottom to top, both 1-based, so the first character of the
last line is (1, 1). A cell's state index is (y-1)*width + (x-1). A layout has at most
MAX_CELLS cells (width x height) and must fit the memory budget (`infantsim.budget`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from infantsim.errors import InfantsimError, LayoutError
from infantsim.records import read_input

LAYOUT_DIR = "layouts"

# What one subject costs per cell, measured on a 1000x1000 field with 2 goals (a peak of
# 744 MB, 108 MB of it the interpreter; about 30 s a subject): the two cell-to-cell
# tables of the dynamics (the maze's and the open field's, Python tuples) ~470 bytes a
# cell, the instructor's shortest moves ~85 bytes a cell per goal.
BYTES_BASE, BYTES_PER_CELL, BYTES_PER_CELL_PER_GOAL = 110 * 2**20, 470, 85
# Beyond a million cells a subject takes minutes and the parser's and the instructor's
# searches (pure Python) as long again: 4000x4000 ran 140 s before it failed.
MAX_CELLS = 1_000_000


def layout_memory(width: int, height: int, n_goals: int) -> int:
    """The estimated peak memory (bytes) of one maze subject in one process."""
    return BYTES_BASE + width * height * (BYTES_PER_CELL + BYTES_PER_CELL_PER_GOAL * n_goals)


def check_size(source: str, width: int, height: int, n_goals: int) -> None:
    """Refuse, before the cells are parsed, a layout too large for memory or for time."""
    from infantsim.budget import check_memory
    cells = width * height
    what = f"layout {source} ({width}x{height}, {cells:,} cells)"
    check_memory(layout_memory(width, height, n_goals), what, "draw a smaller maze")
    if cells > MAX_CELLS:
        raise InfantsimError(f"{what} has more than the {MAX_CELLS:,} cells a layout may have "
                             "(one subject of a million cells takes about 30 s); draw a "
                             "smaller maze")


@dataclass(frozen=True, eq=False)
class Layout:
    """A parsed maze. `free[y-1, x-1]` is True where an agent may stand."""

    width: int
    height: int
    free: np.ndarray
    start: tuple[int, int]
    goals: tuple[tuple[int, int], ...]
    name: str = "layout"

    @property
    def n_states(self) -> int:
        return self.width * self.height

    def state(self, xy: tuple[int, int]) -> int:
        return (xy[1] - 1) * self.width + (xy[0] - 1)

    def xy(self, state: int) -> tuple[int, int]:
        return state % self.width + 1, state // self.width + 1

    @property
    def start_state(self) -> int:
        return self.state(self.start)

    @property
    def goal_states(self) -> tuple[int, ...]:
        return tuple(self.state(g) for g in self.goals)

    def to_text(self) -> str:
        rows = []
        for y in range(self.height, 0, -1):
            row = ["." if self.free[y - 1, x - 1] else "#" for x in range(1, self.width + 1)]
            rows.append(row)
        def put(xy, ch):
            rows[self.height - xy[1]][xy[0] - 1] = ch
        put(self.start, "S")
        for i, g in enumerate(self.goals):
            put(g, str(i + 1))
        return "\n".join("".join(r) for r in rows) + "\n"


def distances_from(free: np.ndarray, cell: tuple[int, int]) -> np.ndarray:
    """BFS step distances over free cells from (x, y); -1 where unreachable."""
    h, w = free.shape
    dist = np.full((h, w), -1, dtype=np.int64)
    x0, y0 = cell[0] - 1, cell[1] - 1
    dist[y0, x0] = 0
    q = deque([(x0, y0)])
    while q:
        x, y = q.popleft()
        d = dist[y, x] + 1
        for nx, ny in ((x, y + 1), (x, y - 1), (x + 1, y), (x - 1, y)):
            if 0 <= nx < w and 0 <= ny < h and free[ny, nx] and dist[ny, nx] < 0:
                dist[ny, nx] = d
                q.append((nx, ny))
    return dist


def parse_layout(text: str, source: str = "<layout>") -> Layout:
    """Parse the layout text; a fault raises LayoutError with its line and column."""
    lines = text.split("\n")
    while lines and lines[-1].rstrip("\r") == "":
        lines.pop()
    lines = [ln.rstrip("\r") for ln in lines]
    if not lines:
        raise LayoutError(source, 1, 1, "the layout is empty; draw the maze with # . S 1-9")
    width = len(lines[0])
    height = len(lines)
    check_size(source, width, height, sum(d in text for d in "123456789"))    # goals at most
    start = None
    goals: dict[int, tuple[int, int, int, int]] = {}
    free = np.zeros((height, width), dtype=bool)
    for i, line in enumerate(lines, start=1):
        if len(line) != width:
            col = min(len(line), width) + 1
            raise LayoutError(source, i, col,
                              f"ragged row: {len(line)} cells where line 1 has {width}; "
                              "make every row the same length")
        y = height - i + 1
        for j, ch in enumerate(line, start=1):
            if ch == "#":
                continue
            if ch == "S":
                if start is not None:
                    raise LayoutError(source, i, j, "a second start 'S'; keep exactly one")
                start = (j, y, i, j)
            elif ch in "123456789":
                k = int(ch)
                if k in goals:
                    raise LayoutError(source, i, j, f"goal {k} appears twice; number goals once each")
                goals[k] = (j, y, i, j)
            elif ch != ".":
                # the character is not quoted: an error never shows a file's content
                raise LayoutError(source, i, j,
                                  "not a layout character; use # (wall), . (free), S (start) "
                                  "or 1-9 (goals)")
            free[y - 1, j - 1] = True
    if start is None:
        raise LayoutError(source, 1, 1, "no start: mark one cell with 'S'")
    if not goals:
        raise LayoutError(source, 1, 1, "no goal: mark goal cells with 1, 2, ...")
    for k in range(1, len(goals) + 1):
        if k not in goals:
            _, _, li, co = goals[max(goals)]
            raise LayoutError(source, li, co, f"goals must be numbered 1..{len(goals)} without gaps; "
                              f"goal {k} is missing")
    dist = distances_from(free, start[:2])
    for k in sorted(goals):
        x, y, li, co = goals[k]
        if dist[y - 1, x - 1] < 0:
            raise LayoutError(source, li, co, f"goal {k} cannot be reached from the start; "
                              "open a path to it")
    return Layout(width, height, free, start[:2],
                  tuple(goals[k][:2] for k in sorted(goals)), name=source)


def shipped_layouts() -> list[str]:
    return sorted(p.name[:-4] for p in resources.files("infantsim.stimuli").joinpath(LAYOUT_DIR).iterdir()
                  if p.name.endswith(".txt"))


def layout_file(name_or_path: str) -> Path | None:
    """The file a layout setting names (a path, an existing file or a `.txt` name in any
    case), or None for a shipped layout's name."""
    p = Path(name_or_path)
    if p.suffix.lower() == ".txt" or p.exists() or "/" in name_or_path:
        return p
    return None


def load_layout(name_or_path: str) -> Layout:
    """A shipped layout by name (see `shipped_layouts()`), or a path to a layout file."""
    p = layout_file(name_or_path)
    if p is not None:
        return parse_layout(read_input(p, "layout file"), str(p))
    res = resources.files("infantsim.stimuli").joinpath(LAYOUT_DIR, name_or_path + ".txt")
    if not res.is_file():
        raise InfantsimError(f"unknown layout {name_or_path!r}; give a file path or one of: "
                             + ", ".join(shipped_layouts()))
    return parse_layout(res.read_text(encoding="utf-8"), name_or_path)


def open_field(width: int, height: int) -> Layout:
    """A wall-free field (no goals needed), e.g. for body babbling."""
    free = np.ones((height, width), dtype=bool)
    return Layout(width, height, free, (1, 1), (), name=f"open-{width}x{height}")


def random_maze(width: int, height: int, n_goals: int, rng: np.random.Generator,
                start: tuple[int, int] = (1, 1), name: str | None = None) -> Layout:
    """A random perfect maze (depth-first backtracker) with goals at distinct dead ends.

    Rooms sit at odd paper coordinates; walls are cells, corridors are one cell wide.
    """
    if width < 3 or height < 3:
        raise InfantsimError(f"a random maze needs at least 3x3 cells, got {width}x{height}")
    free = np.zeros((height, width), dtype=bool)
    rooms_x, rooms_y = range(0, width, 2), range(0, height, 2)
    sx, sy = (start[0] - 1) // 2 * 2, (start[1] - 1) // 2 * 2
    free[sy, sx] = True
    stack = [(sx, sy)]
    while stack:
        x, y = stack[-1]
        nbrs = [(x + dx, y + dy) for dx, dy in ((2, 0), (-2, 0), (0, 2), (0, -2))
                if (x + dx) in rooms_x and (y + dy) in rooms_y and not free[y + dy, x + dx]]
        if not nbrs:
            stack.pop()
            continue
        nx, ny = nbrs[int(rng.integers(len(nbrs)))]
        free[(y + ny) // 2, (x + nx) // 2] = True
        free[ny, nx] = True
        stack.append((nx, ny))
    cells = [(x, y) for y in rooms_y for x in rooms_x if (x, y) != (sx, sy)]
    def degree(c):
        x, y = c
        return sum(0 <= x + dx < width and 0 <= y + dy < height and free[y + dy, x + dx]
                   for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)))
    dead = [c for c in cells if degree(c) == 1]
    pool = dead if len(dead) >= n_goals else cells
    if len(pool) < n_goals:
        raise InfantsimError(f"a {width}x{height} maze has room for fewer than {n_goals} goals")
    pick = rng.choice(len(pool), size=n_goals, replace=False)
    goals = tuple((pool[i][0] + 1, pool[i][1] + 1) for i in sorted(pick.tolist()))
    return Layout(width, height, free, (sx + 1, sy + 1), goals,
                  name=name or f"random-{width}x{height}")
