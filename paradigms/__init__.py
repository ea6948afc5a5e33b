"""Developmental paradigms: one PettingZoo env per paradigm, plus its protocol.

A paradigm's name is its package's name, and nothing else: `maze_world/` is the paradigm
`maze_world`, whose env is registered as `infantsim/maze_world-v0` in both PettingZoo
forms (`pettingzoo.make("parallel" | "aec", "infantsim/maze_world-v0")`). A package here
with `protocol.py` (defining `PARADIGM`) and `env.py` is found without reinstalling;
another distribution adds a paradigm through the `infantsim.paradigms` entry-point group.
"""

from __future__ import annotations

import pkgutil
from importlib.metadata import entry_points

import pettingzoo

GROUP = "infantsim.paradigms"


def env_id(name: str) -> str:
    return f"infantsim/{name}-v0"


def modules() -> dict[str, str]:
    """name -> the module holding its `PARADIGM`: this folder's packages, then plugins."""
    found = {m.name: f"{__name__}.{m.name}.protocol" for m in pkgutil.iter_modules(__path__)
             if m.ispkg}
    for ep in entry_points(group=GROUP):
        found.setdefault(ep.name, ep.value.partition(":")[0])
    return dict(sorted(found.items()))


def register() -> None:
    """Register every paradigm's env, parallel and AEC, under its id."""
    for name, module in modules().items():
        package = module.rpartition(".")[0]
        for form, factory in (("parallel", "parallel_env"), ("aec", "env")):
            registry = pettingzoo.parallel_registry if form == "parallel" else pettingzoo.aec_registry
            if env_id(name) not in registry:
                pettingzoo.register(form, env_id(name), f"{package}:{factory}")


register()
