"""The disturbance block: load torques and actuator modelling errors.

The plant takes four torques (N m): the load disturbances ``dh, da`` (the
paper's ``dh(t), da(t)``, which *oppose* the drive: ``M qddot = ... - d``)
and the actuator modelling errors ``fc, fs`` (which add: ``+ f``). This block
supplies all four as functions of time. A state-dependent disturbance (the
road of :mod:`tceas_ctrl.blocks.road`) is another block with the same outputs
and inputs such as ``qh``; :func:`tceas_ctrl.closed_loop` connects signals by
name.
"""

import math
import numbers

import numpy as np

from .._validation import as_real
from ._base import DISTURBANCE_TORQUES, JitForm, Kernel, make_block

__all__ = ["disturbance_block", "constant_outputs"]


def constant_outputs(t, x, u, k, xp):
    """Compiled kernel of a disturbance block whose four torques are constants `k`."""
    return (k[0], k[1], k[2], k[3])


def _on_grid(function, t):
    """A function of time on an array of times (one call per time: user functions are scalar)."""
    return np.fromiter((float(function(ti)) for ti in t.tolist()), dtype=float, count=t.size)


def _signal(name, value):
    """A constant or a callable of t, checked once at t = 0 and for finiteness always."""
    if callable(value):
        try:
            probe = value(0.0)
        except Exception as exc:   # report the user's error with the signal's name
            raise ValueError(f"{name}(0.0) raised {type(exc).__name__}: {exc}") from exc
        if (isinstance(probe, bool) or not isinstance(probe, numbers.Real)
                or not math.isfinite(float(probe))):
            raise ValueError(f"{name}(0.0) = {probe!r} is not allowed: {name} must return a "
                             "finite float (N m)")

        def checked(t):          # every value checked: a non-finite one raises, naming t
            result = value(t)
            if not math.isfinite(result):
                raise ValueError(f"disturbance {name}(t = {float(t)!r}) = {result!r}: the "
                                 f"function given for {name} must return finite values (N m)")
            return result
        return checked
    constant = as_real(name, value)
    return lambda t: constant


def disturbance_block(dh=0.0, da=0.0, fc=0.0, fs=0.0, name="disturbance"):
    """Disturbance torques as a static block with no inputs.

    Parameters
    ----------
    dh, da : float or callable, optional
        Load disturbance torque on each axis, N m, a constant or a function
        ``t -> float``. Default 0.
    fc, fs : float or callable, optional
        Actuator modelling error of the cylinder and of the azimuth gear,
        N m. Default 0.
    name : str, optional
        Block name (default ``'disturbance'``).

    Returns
    -------
    control.NonlinearIOSystem
        Outputs ``dh, da, fc, fs``.

    Notes
    -----
    A callable must be a deterministic function of ``t``: python-control
    evaluates output functions several times per step. Draw any random
    signal ahead of time from a seed and interpolate it.

    Examples
    --------
    >>> import math
    >>> blk = disturbance_block(dh=lambda t: 1e3 * math.sin(10 * t))
    >>> blk.output_labels
    ['dh', 'da', 'fc', 'fs']
    """
    values = (dh, da, fc, fs)
    functions = tuple(_signal(n, v) for n, v in zip(DISTURBANCE_TORQUES, values))
    # constants compile; a callable stays a Python function of time
    jit = None if any(callable(v) for v in values) else JitForm(
        output=constant_outputs, constants=tuple(f(0.0) for f in functions))
    f_dh, f_da, f_fc, f_fs = functions

    def output(t, x, u):
        return (f_dh(t), f_da(t), f_fc(t), f_fs(t))

    def output_many(t, x, u):
        if jit is not None:              # constants: no call per time
            return [np.full(np.shape(t), value) for value in jit.constants]
        return [_on_grid(f, t) for f in functions]

    return make_block(Kernel(output=output, output_many=output_many, jit=jit), (),
                      DISTURBANCE_TORQUES,
                      (), name, "disturbance", feedthrough=False)
