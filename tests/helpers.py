"""What many test modules share: a paradigm's simulated infants, as the CLI writes them."""

from infantsim.lab.runner import batch


def infants(name: str, n: int, ages, conditions=None, seed: int = 1, **sets):
    """The subjects table of `n` infants per cell (both cores), `sets` as --set values."""
    return batch(name, n, seed, ages, conditions, workers=2, **sets)[0]


def infants_and_trials(name: str, n: int, ages, conditions=None, seed: int = 1, **sets):
    """(subjects, trials) of `n` infants per cell."""
    return batch(name, n, seed, ages, conditions, workers=2, **sets)
