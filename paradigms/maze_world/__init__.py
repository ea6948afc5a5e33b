"""Maze world: the paper's simulation (section 4.1) as a PettingZoo task."""

from .env import MazeWorldEnv, env, parallel_env, raw_env  # noqa: F401
