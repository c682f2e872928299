"""tceas-ctrl: the two-axis coupled electromechanical actuation system and its
adaptive robust stable tracking control, as python-control blocks.

Quick start::

    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning")
    >>> resp = tc.simulate(loop, T=0.5)
    >>> metrics = tc.tracking_metrics(resp)

Layout, following the block diagram:

* :mod:`tceas_ctrl.params`: parameter objects (the paper's values);
* :mod:`tceas_ctrl.model`: pure plant math (geometry, ``M K C G``, friction);
* :mod:`tceas_ctrl.laws`: pure control math (ARSTC/ARSC/ARC, projection);
* :mod:`tceas_ctrl.signals`: reference trajectories;
* :mod:`tceas_ctrl.blocks`: the python-control blocks, one module each;
* :mod:`tceas_ctrl.wiring`: :func:`closed_loop`, the one place they are wired,
  and what a loop's blocks are (initial state, kinds of state);
* :mod:`tceas_ctrl.program`: a diagram as the ordered, typed steps of one
  evaluation; :mod:`tceas_ctrl.engine` (:func:`compile_loop`) emits it as one
  Python function, :mod:`tceas_ctrl.jit_loop` as machine code (numba, optional);
* :mod:`tceas_ctrl.simulation`: options resolved into a
  :mod:`~tceas_ctrl.solver_plan`, the engine into an
  :mod:`~tceas_ctrl.evaluators` evaluator, the attempts run by
  :mod:`~tceas_ctrl.integrators`; :mod:`tceas_ctrl.metrics`;
* :mod:`tceas_ctrl.hybrid`: :func:`simulate_sampled`, the digital controller
  (:func:`sampled_loop`) at its samples with the plant in between.
* :mod:`tceas_ctrl.execution`: one run of a built loop and its statistics,
  as every study runs it.

The names are imported on first use (PEP 562), so that ``tceas-ctrl --help``
and ``import tceas_ctrl.cli`` do not pay for python-control, SciPy and NumPy.
"""

import importlib

__all__ = [
    "closed_loop", "simulate", "initial_state", "tracking_metrics",
    "PlantParams", "AxisFriction", "FrictionParams", "ControllerGains", "AdaptationParams",
    "DigitalParams",
    "THETA_NAMES", "TrackingMetrics", "AxisMetrics", "SimulationError", "DEFAULT_SOLVER",
    "LOOP_OUTPUTS", "blocks", "laws", "model", "signals", "compile_loop", "CompiledLoop",
    "AlgebraicLoopError", "absolute_tolerances", "state_kinds", "sampled_loop", "SampledLoop",
    "sampled_initial_state", "simulate_sampled", "plot_loop",
]

#: Public name -> the submodule defining it (relative to this package).
_ORIGIN = {
    "AxisMetrics": ".metrics", "TrackingMetrics": ".metrics", "tracking_metrics": ".metrics",
    "THETA_NAMES": ".params", "AdaptationParams": ".params", "AxisFriction": ".params",
    "DigitalParams": ".params",
    "ControllerGains": ".params", "FrictionParams": ".params", "PlantParams": ".params",
    "DEFAULT_SOLVER": ".simulation", "SimulationError": ".simulation", "simulate": ".simulation",
    "LOOP_OUTPUTS": ".wiring", "closed_loop": ".wiring", "initial_state": ".wiring",
    "absolute_tolerances": ".wiring", "state_kinds": ".wiring", "sampled_loop": ".wiring",
    "SampledLoop": ".wiring", "sampled_initial_state": ".wiring", "simulate_sampled": ".hybrid",
    "plot_loop": ".plotting",
    "compile_loop": ".engine", "CompiledLoop": ".engine", "AlgebraicLoopError": ".engine",
}
# the submodules an eager import of the names above used to leave as attributes
_SUBMODULES = ("_validation", "backend", "blocks", "engine", "hybrid", "jit", "jit_loop", "laws",
               "metrics", "model", "params", "plotting", "signals", "simulation", "wiring",
               # the studies, reachable as tc.linear and so on, as the README says
               "campaign", "digital", "linear", "reproduction")


def _version():
    import importlib.metadata
    try:
        return importlib.metadata.version("tceas-ctrl")
    except importlib.metadata.PackageNotFoundError:   # running from a source tree
        return "0+unknown"


def __getattr__(name):
    if name in _ORIGIN:
        value = getattr(importlib.import_module(_ORIGIN[name], __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    elif name == "__version__":
        value = _version()
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value      # later look-ups do not come here again
    return value


def __dir__():
    return sorted({*globals(), *_ORIGIN, *_SUBMODULES, "__version__"})
