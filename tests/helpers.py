"""What many test modules share: a paradigm's simulated infants, as the CLI writes them."""

import sys
from pathlib import Path

from infantsim.lab.runner import batch

# the console script beside this Python (subprocess tests of the command as a user runs it)
BIN = Path(sys.executable).parent / "infantsim"


def infants(name: str, n: int, ages, conditions=None, seed: int = 1, **sets):
    """The subjects table of `n` infants per cell (both cores), `sets` as --set values."""
    return batch(name, n, seed, ages, conditions, workers=2, **sets)[0]


def infants_and_trials(name: str, n: int, ages, conditions=None, seed: int = 1, **sets):
    """(subjects, trials) of `n` infants per cell."""
    return batch(name, n, seed, ages, conditions, workers=2, **sets)


# ---- a hostile user: one line on stderr, exit 2, no traceback (tests/test_hostile*.py)
def one_line(status, err):
    lines = [x for x in err.strip().splitlines() if x]
    return status == 2 and len(lines) == 1 and lines[0].startswith("infantsim: error: ") \
        and "Traceback" not in err


def refused(cli, *argv):
    status, out, err = cli(*[str(a) for a in argv])
    assert one_line(status, err), (argv, status, err)
    return err
