import os

import pytest
from hypothesis import HealthCheck, settings

from infantsim.lab.cli import main

# Every property suite runs at least 200 examples, in CI too, with no deadline (CI machines
# vary). The default run is derandomized: the same examples every time, so a landing
# cannot fail on luck. HYPOTHESIS_PROFILE=thorough draws 2,000 fresh ones each, to hunt.
settings.register_profile("infantsim", max_examples=200, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("thorough", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "infantsim"))


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process; returns (status, stdout, stderr)."""
    def run(*argv):
        status = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err
    return run
