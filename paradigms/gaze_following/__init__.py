"""Gaze following (Brooks & Meltzoff 2002, 2005), read from rendered scenes."""

from .env import GazeFollowingEnv, env, parallel_env, raw_env  # noqa: F401
