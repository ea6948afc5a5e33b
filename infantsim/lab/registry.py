"""The paradigms the lab can run: every package of `infantsim.paradigms` (a paradigm's
name is its folder's name), and any paradigm another distribution declares in its own
pyproject.toml:

    [project.entry-points."infantsim.paradigms"]
    my_paradigm = "my_package.protocol:PARADIGM"

(`my_package` then also provides the env functions `parallel_env` and `env`.)
"""

from __future__ import annotations

import functools
import importlib

from .. import paradigms as _paradigms
from ..errors import InfantsimError
from ..protocol import Paradigm


@functools.lru_cache(maxsize=1)
def paradigms() -> dict[str, Paradigm]:
    found = {}
    for name, module in _paradigms.modules().items():
        p = importlib.import_module(module).PARADIGM
        if p.name != name:
            raise InfantsimError(f"{module} defines paradigm {p.name!r} under the name {name!r}; "
                                 "a paradigm's name is its package's name")
        found[name] = p
    return found


def get(name: str) -> Paradigm:
    table = paradigms()
    if name not in table:
        known = ", ".join(table) or "none"
        raise InfantsimError(f"unknown paradigm {name!r}; known paradigms: {known}")
    return table[name]


def constants_module(name: str):
    """A paradigm's `constants` module, beside its protocol (None: it declares none)."""
    module = _paradigms.modules()[name].rpartition(".")[0] + ".constants"
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as e:
        if e.name != module:
            raise
        return None


def constants(name: str) -> list:
    """One paradigm's table of constants (`infantsim.constants`)."""
    from ..constants import paradigm_rows
    return paradigm_rows(get(name), constants_module(name))

