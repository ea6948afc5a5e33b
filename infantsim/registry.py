"""Paradigms are found through the `infantsim.paradigms` entry-point group, so a paradigm
in another package joins `infantsim list` and `infantsim run` by declaring, in its own
pyproject.toml:

    [project.entry-points."infantsim.paradigms"]
    my_paradigm = "my_package.my_module:PARADIGM"
"""

from __future__ import annotations

import functools
from importlib.metadata import entry_points

from .errors import InfantsimError
from .protocol import Paradigm

GROUP = "infantsim.paradigms"


@functools.lru_cache(maxsize=1)
def paradigms() -> dict[str, Paradigm]:
    found = {}
    for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
        p = ep.load()
        found[p.name] = p
    return found


def get(name: str) -> Paradigm:
    table = paradigms()
    if name not in table:
        known = ", ".join(table) or "none (is infantsim installed? pip install .)"
        raise InfantsimError(f"unknown paradigm {name!r}; known paradigms: {known}")
    return table[name]
