"""Re-enactment of intended acts (Meltzoff 1995) on pymunk toys."""

from .env import FailedIntentEnv, env, parallel_env, raw_env  # noqa: F401
