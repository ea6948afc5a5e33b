"""The memory a command may plan to use before it loads something large: half of this
machine's memory by default, or INFANTSIM_MEMORY_MB megabytes."""

from __future__ import annotations

import os

from .errors import InfantsimError

# when the system does not say how much memory it has (ours, set before any result: a
# small laptop's memory; it only decides which layouts are refused, never a result)
FALLBACK = 4 * 2**30


def machine_memory() -> int | None:
    """This machine's physical memory in bytes (None if the system does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def memory_budget() -> tuple[int, str]:
    """(bytes, where the number comes from)."""
    text = os.environ.get("INFANTSIM_MEMORY_MB", "").strip()
    if text:
        try:
            mb = float(text)
        except ValueError:
            mb = -1.0
        if not 1 <= mb <= 2**40:
            raise InfantsimError(f"INFANTSIM_MEMORY_MB must be a number of megabytes >= 1, "
                                 f"got {text!r}")
        return int(mb * 2**20), "set by INFANTSIM_MEMORY_MB"
    total = machine_memory()
    if total is None:
        return FALLBACK, ("a default, as this system does not report its memory; set "
                          "INFANTSIM_MEMORY_MB to change it")
    return total // 2, "half this machine's memory; set INFANTSIM_MEMORY_MB to change it"


def check_memory(need: int, what: str, fix: str) -> None:
    """Refuse `what` if it would need more than the budget; `fix` says what to do."""
    budget, source = memory_budget()
    if need > budget:
        raise InfantsimError(f"{what} would need about {need / 2**20:,.0f} MB of memory per "
                             f"process, more than the budget of {budget / 2**20:,.0f} MB "
                             f"({source}); {fix}")
