"""infantsim: the Bayesian imitation-learning framework of Shon, Storz, Meltzoff & Rao
(2007) as developmental experiments. The mind and the lab: learner, histograms, the
experience schedule, stages, batch runner, records and CLI. It knows nothing about any
particular paradigm."""

from .development import Schedule
from .errors import InfantsimError, LayoutError
from .histogram import SparseHistogram, encode
from .learner import IntentTracker, Learner
from .models import EgocentricForwardModel, GridBody, TabularForwardModel
from .stages import DEFAULT_TIMELINE, Stage, Timeline

__version__ = "0.1.0"
__all__ = ["InfantsimError", "LayoutError", "SparseHistogram", "encode", "Learner",
           "IntentTracker", "EgocentricForwardModel", "GridBody", "TabularForwardModel",
           "Stage", "Timeline", "DEFAULT_TIMELINE", "Schedule"]
