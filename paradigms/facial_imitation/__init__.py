"""Neonatal facial imitation (Meltzoff & Moore 1977, 1983), perceived from rendered faces."""

from .env import FacialImitationEnv, env, parallel_env, raw_env  # noqa: F401
