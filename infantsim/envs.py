"""The module functions PettingZoo expects of every env module, made from the env class:

    parallel_env, raw_env, env = env_functions(MyEnv)
"""

from __future__ import annotations

from pettingzoo.utils import parallel_to_aec, wrappers


def env_functions(cls):
    def parallel_env(**kwargs):
        return cls(**kwargs)

    def raw_env(**kwargs):
        return parallel_to_aec(parallel_env(**kwargs))

    def env(**kwargs):
        return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))

    parallel_env.__doc__ = f"A {cls.__name__} (PettingZoo parallel API)."
    raw_env.__doc__ = f"A {cls.__name__} through parallel_to_aec (AEC API)."
    env.__doc__ = "raw_env wrapped in PettingZoo's OrderEnforcingWrapper."
    return parallel_env, raw_env, env
