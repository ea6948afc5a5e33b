"""Body babbling: an infant learns its arm's forward model from its own motor commands."""

from .env import BodyBabblingEnv, env, parallel_env, raw_env  # noqa: F401
