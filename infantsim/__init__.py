"""infantsim: the Bayesian imitation-learning framework of Shon, Storz, Meltzoff & Rao
(2007) as developmental experiments. The mind and the lab: learner, histograms, the
experience schedule, stages, batch runner, records and CLI. It knows nothing about any
particular paradigm.

Installed, the design card's folders `paradigms/`, `analysis/` and `stimuli/` are this
package's subpackages (pyproject's package-dir). Run from a source checkout without an
install, the checkout's root joins this package's path, so that the same names resolve.
"""

import os as _os
import sys as _sys

if _os.path.basename(getattr(_sys.modules.get("__main__"), "__file__", None) or "") == "infantsim":
    # The console script is starting: a Ctrl-C or SIGTERM now, before anything is written,
    # is one line (infantsim.lab.cli, imported next, installs the full handlers).
    import signal as _signal

    def _stop(signum, frame):
        _os.write(2, b"infantsim: stopped; nothing was written\n")
        _os._exit(130)
    for _s in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(_s, _stop)

from pathlib import Path as _Path  # noqa: E402

_checkout = _Path(__file__).resolve().parent.parent
if (_checkout / "pyproject.toml").is_file() and (_checkout / "paradigms" / "__init__.py").is_file():
    __path__.append(str(_checkout))        # noqa: F821 (a package's own __path__)

# The public names load on first use (PEP 562), so that `import infantsim.lab.cli` (the
# console script) is light and installs its signal handlers before numpy is imported.
_EXPORTS = {"Schedule": "development", "InfantsimError": "errors", "LayoutError": "errors",
            "SparseHistogram": "histogram", "encode": "histogram", "IntentTracker": "learner",
            "Learner": "learner", "Trajectory": "learner", "EgocentricForwardModel": "models",
            "GridBody": "models", "TabularForwardModel": "models", "DEFAULT_TIMELINE": "stages",
            "Stage": "stages", "Timeline": "stages"}


def __getattr__(name):
    if name in _EXPORTS:
        import importlib
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


__version__ = "0.1.0"
__all__ = ["InfantsimError", "LayoutError", "SparseHistogram", "encode", "Learner",
           "IntentTracker", "Trajectory", "EgocentricForwardModel", "GridBody", "TabularForwardModel",
           "Stage", "Timeline", "DEFAULT_TIMELINE", "Schedule"]
