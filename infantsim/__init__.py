"""infantsim: the Bayesian imitation-learning framework of Shon, Storz, Meltzoff & Rao
(2007) as developmental experiments. The mind and the lab: learner, histograms, the
experience schedule, stages, batch runner, records and CLI. It knows nothing about any
particular paradigm.

Installed, the design card's folders `paradigms/`, `analysis/` and `stimuli/` are this
package's subpackages (pyproject's package-dir). Run from a source checkout without an
install, the checkout's root joins this package's path, so that the same names resolve.
"""

from pathlib import Path as _Path

_checkout = _Path(__file__).resolve().parent.parent
if (_checkout / "pyproject.toml").is_file() and (_checkout / "paradigms" / "__init__.py").is_file():
    __path__.append(str(_checkout))        # noqa: F821 (a package's own __path__)

from .development import Schedule
from .errors import InfantsimError, LayoutError
from .histogram import SparseHistogram, encode
from .learner import IntentTracker, Learner, Trajectory
from .models import EgocentricForwardModel, GridBody, TabularForwardModel
from .stages import DEFAULT_TIMELINE, Stage, Timeline

__version__ = "0.1.0"
__all__ = ["InfantsimError", "LayoutError", "SparseHistogram", "encode", "Learner",
           "IntentTracker", "Trajectory", "EgocentricForwardModel", "GridBody", "TabularForwardModel",
           "Stage", "Timeline", "DEFAULT_TIMELINE", "Schedule"]
