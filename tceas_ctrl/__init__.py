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
* :mod:`tceas_ctrl.wiring`: :func:`closed_loop`, the one place they are wired;
* :mod:`tceas_ctrl.simulation` and :mod:`tceas_ctrl.metrics`.
"""

import importlib.metadata

from . import blocks, laws, model, signals
from .metrics import AxisMetrics, TrackingMetrics, tracking_metrics
from .params import (THETA_NAMES, AdaptationParams, AxisFriction, ControllerGains,
                     FrictionParams, PlantParams)
from .engine import AlgebraicLoopError, CompiledLoop, compile_loop
from .simulation import DEFAULT_SOLVER, SimulationError, simulate
from .wiring import LOOP_OUTPUTS, absolute_tolerances, closed_loop, initial_state, state_kinds

try:
    __version__ = importlib.metadata.version("tceas-ctrl")
except importlib.metadata.PackageNotFoundError:   # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "closed_loop", "simulate", "initial_state", "tracking_metrics",
    "PlantParams", "AxisFriction", "FrictionParams", "ControllerGains", "AdaptationParams",
    "THETA_NAMES", "TrackingMetrics", "AxisMetrics", "SimulationError", "DEFAULT_SOLVER",
    "LOOP_OUTPUTS", "blocks", "laws", "model", "signals", "compile_loop", "CompiledLoop",
    "AlgebraicLoopError", "absolute_tolerances", "state_kinds",
]
