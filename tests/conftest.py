import pytest
from hypothesis import HealthCheck, settings

from infantsim.cli import main

# every property suite runs at least 200 examples, in CI too; no deadline (CI machines vary)
settings.register_profile("infantsim", max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("infantsim")


@pytest.fixture
def cli(capsys):
    """Run the CLI in-process; returns (status, stdout, stderr)."""
    def run(*argv):
        status = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err
    return run
