"""# Maze world

The paper's simulation (Shon et al. 2007, section 4.1): an instructor and a learner move
in a stochastic grid maze with goal cells.

| Import             | `from infantsim.paradigms.maze_world import env, parallel_env`       |
|--------------------|------------------------------------------------------------|
| Registered as      | `infantsim/maze_world-v0` (parallel and AEC)                      |
| Agents             | `instructor`, `learner`                                      |
| Action space       | `Discrete(5)`: 0 N, 1 S, 2 E, 3 W, 4 X (stay)                |
| Observation space  | `MultiDiscrete([n, n, 6])`: own cell, the other agent's cell, the other agent's last action (5 = none yet) |
| Render modes       | `human`, `rgb_array` (numpy/opencv), `ansi`                  |

Cells are numbered (y-1)*width + (x-1) in the paper's coordinates (x right, y up).
An agent whose target goal is set (reset options `instructor_goal`, `learner_goal`,
goal index 0..k-1) terminates with reward 1 when it stands on that goal. Agents do not
block each other. All agents are truncated after `max_cycles` steps.

### Arguments
| argument     | default                   | meaning |
|--------------|---------------------------|---------|
| `layout`     | `"paper"`                 | a `Layout`, a shipped layout name or a file path |
| `p_success`  | `(0.9, 0.9, 0.7, 0.7, 0.9)` | P(intended effect) for N, S, E, W, X |
| `max_cycles` | `500`                     | steps before truncation |
| `wrap`       | `False`                   | torus topology (used for the open babbling field) |
| `render_mode`| `None`                    | `"rgb_array"` or `"ansi"` |

Reset options: `instructor_goal`, `learner_goal` (int or None), `instructor_start`,
`learner_start` (cell; default the layout's start).

### Version History
- v0: the version of infantsim 0.1.
"""

from __future__ import annotations

import cv2
import numpy as np
from gymnasium import spaces

from infantsim.envs import AGENTS, DyadEnv, env_functions
from infantsim.errors import InfantsimError
from infantsim.stimuli.mazes import Layout, load_layout

from .dynamics import DEFAULT_P_SUCCESS, N_ACTIONS, STAY, MazeDynamics

NO_ACTION = N_ACTIONS
GOAL_COLOURS = [(255, 255, 255), (190, 190, 190), (110, 110, 110), (230, 200, 120),
                (120, 200, 230), (200, 120, 230), (120, 230, 140), (230, 120, 120), (160, 160, 60)]
AGENT_COLOURS = {"instructor": (220, 60, 40), "learner": (40, 110, 230)}


class MazeWorldEnv(DyadEnv):
    metadata = {"render_fps": 8}
    action_help = {"instructor": "N, S, E, W, X", "learner": "N, S, E, W, X"}

    def __init__(self, layout: Layout | str = "paper", p_success=DEFAULT_P_SUCCESS,
                 max_cycles: int = 500, wrap: bool = False, render_mode: str | None = None):
        self.layout = load_layout(layout) if isinstance(layout, str) else layout
        if len(p_success) != N_ACTIONS or not all(0.0 <= p <= 1.0 for p in p_success):
            raise InfantsimError("p_success needs five probabilities in [0, 1] for N, S, E, W, X")
        n = self.layout.n_states
        super().__init__(dict.fromkeys(AGENTS, spaces.MultiDiscrete([n, n, N_ACTIONS + 1])),
                         dict.fromkeys(AGENTS, spaces.Discrete(N_ACTIONS)), max_cycles, render_mode)
        self.dynamics = MazeDynamics(self.layout, p_success, wrap=wrap)
        self._goal_cells = self.layout.goal_states
        self.pos = {a: self.layout.start_state for a in AGENTS}
        self.last_action = dict.fromkeys(AGENTS, NO_ACTION)
        self.target: dict[str, int | None] = dict.fromkeys(AGENTS)

    def observe(self) -> dict:
        def own(agent):
            other = "learner" if agent == "instructor" else "instructor"
            return np.array([self.pos[agent], self.pos[other], self.last_action[other]],
                            dtype=np.int64)
        return {a: own(a) for a in AGENTS}

    def reset_world(self, options: dict) -> None:
        start = self.layout.start_state
        n_goals = len(self._goal_cells)
        for a in AGENTS:
            g = options.get(f"{a}_goal")
            if g is not None and not (isinstance(g, (int, np.integer)) and 0 <= g < n_goals):
                raise InfantsimError(f"{a}_goal must be a goal index 0..{n_goals - 1}, got {g!r}")
            self.target[a] = None if g is None else int(g)
            cell = options.get(f"{a}_start", start)
            if not (0 <= int(cell) < self.layout.n_states):
                raise InfantsimError(f"{a}_start must be a cell 0..{self.layout.n_states - 1}")
            self.pos[a] = int(cell)
        self.last_action = dict.fromkeys(AGENTS, NO_ACTION)

    def step_world(self, actions: dict) -> tuple[dict, dict]:
        rewards, terms = {}, {}
        for agent, a in actions.items():
            terms[agent] = self._move(agent, STAY if a is None else int(a))  # no action: stays put
            rewards[agent] = float(terms[agent])
        return rewards, terms

    def _move(self, agent: str, a: int) -> bool:
        """One agent's part of the world step: its move (one draw of the env's generator),
        its last action; whether it now stands on its target goal."""
        self.pos[agent] = cell = self.dynamics.step(self.pos[agent], a, self.np_random)
        self.last_action[agent] = a
        t = self.target[agent]
        return t is not None and cell == self._goal_cells[t]

    def walk(self, agent: str, choose, steps: int | None = None) -> tuple[list[int], list[int], bool]:
        """`agent` acts and the other stays (X), step after step, exactly as
        `advance({agent: choose(cell), other: X})` would (the same checks, draws in the
        same order, cycles, and `agents` afterwards), without its per-step dictionaries:
        the protocol's hot path for babbling and the instructor's runs. Goes on while
        `agent` is live, for at most `steps` steps. Returns its cells (the first before
        any step), its actions, and whether it reached its target goal."""
        if not self.agents:
            raise InfantsimError("a step after the episode has ended; call reset() first")
        cells, actions = [self.pos[agent]], []
        while agent in self.agents and (steps is None or len(actions) < steps):
            a = choose(cells[-1])
            if a.__class__ is not int or not 0 <= a < N_ACTIONS:
                self.check_action(agent, a)
                a = int(a)
            self.cycles += 1
            live = self.agents
            done = [self._move(who, a if who == agent else STAY) for who in live]
            trunc = self.cycles >= self.max_cycles
            if trunc or any(done):
                self.agents = [who for who, d in zip(live, done) if not (d or trunc)]
            cells.append(self.pos[agent])
            actions.append(a)
            if agent not in self.agents:            # arrived, or truncated
                return cells, actions, done[live.index(agent)]
        return cells, actions, False

    def draw(self) -> np.ndarray:
        return render_maze(self.layout, self.pos)

    def describe(self) -> str:
        rows = [list(r) for r in self.layout.to_text().splitlines()]
        for agent, ch in (("instructor", "I"), ("learner", "L")):
            x, y = self.layout.xy(self.pos[agent])
            rows[self.layout.height - y][x - 1] = ch
        return "\n".join("".join(r) for r in rows)


def render_maze(layout: Layout, positions: dict[str, int] | None = None, cell: int = 16,
                trails: dict[str, list[int]] | None = None, numbers: bool = False) -> np.ndarray:
    """An RGB image of the maze: walls dark, goals shaded (with their numbers, 1 up, if
    `numbers`), agents as discs."""
    h, w = layout.height, layout.width
    img = np.full((h * cell, w * cell, 3), 235, dtype=np.uint8)
    free = layout.free[::-1]                 # image rows run top to bottom
    wall = np.kron(~free, np.ones((cell, cell), dtype=bool))
    img[wall] = (40, 40, 40)
    def centre(s):
        x, y = layout.xy(s)
        return (x - 1) * cell + cell // 2, (h - y) * cell + cell // 2
    for i, g in enumerate(layout.goal_states):
        cv2.ellipse(img, centre(g), (cell // 2 - 1, cell // 3), 0, 0, 360,
                    GOAL_COLOURS[i % len(GOAL_COLOURS)], -1)
        cv2.ellipse(img, centre(g), (cell // 2 - 1, cell // 3), 0, 0, 360, (0, 0, 0), 1)
        if numbers:
            x, y = centre(g)
            cv2.putText(img, str(i + 1), (x - cell // 4, y + cell // 4), cv2.FONT_HERSHEY_SIMPLEX,
                        cell / 32, (0, 0, 0), 1, cv2.LINE_AA)
    for agent, trail in (trails or {}).items():
        pts = np.array([centre(s) for s in trail], dtype=np.int32)
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, AGENT_COLOURS.get(agent, (0, 0, 0)), 2)
    for agent, s in (positions or {}).items():
        cv2.circle(img, centre(s), cell // 3, AGENT_COLOURS.get(agent, (0, 0, 0)), -1)
    x, y = centre(layout.start_state)
    cv2.drawMarker(img, (x, y), (0, 0, 0), cv2.MARKER_STAR, cell // 2, 1)
    return img


parallel_env, raw_env, env = env_functions(MazeWorldEnv)
