"""Object lift: a robot learns to lift a box by watching a human and by trying (section 4.3)."""

from .env import ObjectLiftEnv, env, parallel_env, raw_env  # noqa: F401
