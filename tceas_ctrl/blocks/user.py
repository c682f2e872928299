"""Your own block from plain functions: a NonlinearIOSystem that every engine runs.

:func:`user_block` turns two plain functions, ``update(t, x, u, params, xp)``
(the state derivatives; the next state for ``dt > 0``) and ``output(t, x, u,
params, xp)`` (the outputs), into a :class:`control.NonlinearIOSystem` with
named signals, its :class:`~tceas_ctrl.blocks.BlockInfo` and a
:class:`~tceas_ctrl.blocks.JitForm`: the same functions then run

* in python-control (``engine="interconnect"``) and in the package's Python
  loop (``engine="compiled"``), on floats (``xp`` is
  :data:`~tceas_ctrl.backend.SCALAR`);
* in machine code, compiled by numba with the rest of the loop
  (``engine="numba"``, the default with the ``fast`` extra);
* on whole trajectories at once (``xp`` is :data:`~tceas_ctrl.backend.ARRAY`)
  when the outputs are rebuilt from the states;
* on CasADi symbols, which gives the loop's exact Jacobian for the stiff
  solver (:mod:`tceas_ctrl.symbolic`).

For that, write the math through ``xp`` (``xp.tanh``, ``xp.sin``,
``xp.where``, ``xp.clip``, ...; :class:`~tceas_ctrl.backend.MathBackend`
lists them) and branch with ``xp.where`` rather than ``if`` on a signal.
A function that cannot be traced still runs (the solver then takes
difference quotients); one that numba cannot compile keeps its loop on the
Python engine under ``engine="auto"``.

numba compiles functions defined at the top level of a module or script
(not lambdas or functions made inside a function), with the Python
functions they call by name (numpy's and math's it knows itself): import a
kernel you call (``from tceas_ctrl.model.mechanics import dynamics_terms``)
rather than reaching it through a module (``tc.model.mechanics...``). The parameters reach the functions as
a named tuple of floats and 1-D float arrays, passed at run time: changing a
value needs no new compilation.
"""

import inspect
import math
import sys
from collections import namedtuple

import numpy as np

from ..backend import ARRAY, SCALAR
from ._base import PLANT_STATES, ROLES, STATE_KINDS, JitForm, Kernel, make_block
from .plant import on_reference

__all__ = ["user_block", "params_type"]

_PREFIX = "Params__"
_TYPES = {}


def params_type(fields):
    """The named-tuple class for parameters named `fields`, importable from this module.

    One class per tuple of names, named ``Params__<f1>__<f2>...`` and found
    by that name in any process (so numba's cached machine code can rebuild
    it).

    Examples
    --------
    >>> P = params_type(("kp", "kd"))
    >>> P.__name__, P(1.0, 2.0).kd
    ('Params__kp__kd', 2.0)
    """
    fields = tuple(fields)
    for f in fields:
        if (not isinstance(f, str) or not f.isidentifier() or f.startswith("_")
                or f.endswith("_") or "__" in f):
            raise ValueError(f"parameter name {f!r} is not allowed: must be a Python identifier "
                             "that neither starts nor ends with '_' and has no '__' (the "
                             "names make the parameter class's name)")
    if len(set(fields)) != len(fields):
        raise ValueError(f"parameter names {fields} repeat a name")
    cls = _TYPES.get(fields)
    if cls is None:
        cls = namedtuple(_PREFIX + "__".join(fields), fields)
        cls.__module__ = __name__
        _TYPES[fields] = cls
    return cls


def __getattr__(name):
    # the generated numba modules import a parameter class by its name
    if name.startswith(_PREFIX) and len(name) > len(_PREFIX):
        return params_type(name[len(_PREFIX):].split("__"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _as_constant(name, value):
    """A parameter as a float, a 1-D float array or a named tuple of them, checked finite."""
    if isinstance(value, tuple) and hasattr(type(value), "_fields"):
        return type(value)(*(_as_constant(f"{name}.{f}", v)
                             for f, v in zip(value._fields, value)))
    if isinstance(value, (bool, np.bool_)) or isinstance(value, str):
        raise TypeError(f"params[{name!r}] = {value!r} is not allowed: must be a real number "
                        "or a 1-D array of them")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"params[{name!r}] = {value!r} is not allowed: must be a real number "
                        "or a 1-D array of them") from None
    if array.ndim > 1:
        raise ValueError(f"params[{name!r}] has shape {array.shape}: must be a number or a 1-D "
                         "array (flatten a matrix and index it by hand)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"params[{name!r}] = {value!r} is not allowed: must be finite")
    return float(array) if array.ndim == 0 else array


def _params(params):
    """The named tuple of `params` (a dict, or a named tuple of the user's own)."""
    if params is None or (isinstance(params, dict) and not params):
        return ()
    if isinstance(params, tuple) and hasattr(type(params), "_fields"):
        values = [_as_constant(f, v) for f, v in zip(params._fields, params)]
        return type(params)(*values)
    if not isinstance(params, dict):
        raise TypeError(f"params = {params!r} is not allowed: must be a dict of numbers (or "
                        "1-D arrays), a named tuple, or None")
    return params_type(tuple(params))(*(_as_constant(k, v) for k, v in params.items()))


def _check_function(name, func):
    if func is None:
        return
    if not callable(func):
        raise TypeError(f"{name} = {func!r} is not allowed: must be a function "
                        f"{name}(t, x, u, params, xp)")
    try:
        signature = inspect.signature(func)
        signature.bind(0.0, (), (), (), SCALAR)
    except TypeError:
        raise TypeError(f"{name} = {func!r} is not allowed: must take five arguments "
                        f"{name}(t, x, u, params, xp)") from None
    except ValueError:          # no signature (a builtin): let a call tell
        pass


def _why_not_compiled(functions):
    """Why numba cannot compile `functions`, or None if it can (by their definitions alone)."""
    for func in functions:
        if func is None:
            continue
        if not inspect.isfunction(func):
            return f"{func!r} is not a plain Python function"
        module = sys.modules.get(func.__module__)
        if "<locals>" in func.__qualname__ or func.__name__ == "<lambda>" or module is None \
                or getattr(module, func.__qualname__, None) is not func:
            return (f"{func.__qualname__} cannot be imported by name from its module "
                    f"{func.__module__!r} (a lambda, a function made inside another, or code "
                    "run outside a module, e.g. by exec): numba's cached code imports it so")
    return None


def _probe(name, func, nstates, ninputs, params, expected, block="user_block"):
    """Call `func` on zeros: its result must have `expected` entries (if the call succeeds)."""
    try:
        values = func(0.0, [0.0] * nstates, [0.0] * ninputs, params, SCALAR)
        length = len(values)
    except Exception:       # noqa: BLE001 - zeros may be outside its domain; a run will tell
        return
    if length != expected:
        raise ValueError(f"user block {block!r}: {name} = {func.__qualname__} returns {length} "
                         "values at t = 0 on zero states and inputs: "
                         f"must return {expected}, one per "
                         + ("state" if name == "update" else "output"))


def _vectorizes(func, nstates, ninputs, params):
    """Whether `func` on arrays (``xp = ARRAY``) gives, row by row, what it gives on floats.

    Checked at two distinct points (a reduction over the array, or a branch on a
    signal, would not): else the outputs are rebuilt point by point.
    """
    rng = np.random.default_rng(0)
    t = np.array([0.1, 0.7])
    x = [rng.uniform(0.1, 0.9, 2) for _ in range(nstates)]
    u = [rng.uniform(0.1, 0.9, 2) for _ in range(ninputs)]
    try:
        rows = [np.broadcast_to(np.asarray(v, dtype=float), (2,))
                for v in func(t, x, u, params, ARRAY)]
        for k in range(2):
            point = func(float(t[k]), [float(v[k]) for v in x], [float(v[k]) for v in u],
                         params, SCALAR)
            if len(point) != len(rows) or not np.allclose(
                    [float(v) for v in point], [r[k] for r in rows], rtol=1e-12, atol=1e-12,
                    equal_nan=True):
                return False
        return True
    except Exception:       # noqa: BLE001 - a branch on a signal, say: evaluate point by point
        return False


def user_block(update=None, output=None, *, inputs=(), outputs=(), states=(), params=None,
               name=None, role="other", feedthrough=True, dt=0, initial_state=None,
               state_kinds=None, tolerance_scales=None):
    """A block from plain functions that python-control, numba and CasADi all run.

    Parameters
    ----------
    update : function, optional
        ``update(t, x, u, params, xp) -> sequence`` of the state derivatives
        (the next state for ``dt > 0``), one per state. `x` and `u` are
        sequences of the states and inputs in the order of `states` and
        `inputs`; `params` is the named tuple of `params`; `xp` the math
        backend. Required if the block has states.
    output : function, optional
        ``output(t, x, u, params, xp) -> sequence`` of the outputs, one per
        name of `outputs`. Omitted: the outputs are the first states.
    inputs, outputs, states : sequence of str
        Signal and state names. Signals connect by name: a controller reads
        ``xdh, ..., qh, ..., wa`` and provides ``uh, ua`` (see
        :mod:`tceas_ctrl.blocks.contract` for every role's signals).
    params : dict or named tuple, optional
        Numbers, 1-D float arrays, or named tuples of them (such as
        :func:`tceas_ctrl.model.plant_constants`, for a law that calls the
        package's model kernels), which the functions read as
        ``params.<name>``.
    name : str, optional
        Block name (its states appear as ``<name>_<state>`` in the loop); the
        role's name if omitted.
    role : str, optional
        The block's role (:data:`~tceas_ctrl.blocks.ROLES`), e.g.
        ``'controller'``; ``'other'`` by default.
    feedthrough : bool, optional
        Whether the outputs depend on the inputs at the same instant (True
        by default, the safe choice). Say False for a block whose outputs are
        functions of its states and time alone (a plant): the loop's
        evaluation order needs it to break a cycle.
    dt : float, optional
        0 (continuous-time, the default) or the sample time of a
        discrete-time block (a digital controller for
        :func:`tceas_ctrl.sampled_loop`).
    initial_state : sequence of float or callable, optional
        The default initial state: values, or ``(t0, context) -> values``
        (see :class:`~tceas_ctrl.blocks.BlockInfo`); zeros if omitted, but
        for a plant (``role='plant'``, states ``qh, qa, wh, wa``), which
        starts on the loop's command (:func:`~tceas_ctrl.blocks.plant.on_reference`).
    state_kinds : sequence of str, optional
        The kind of each state for the solver's per-kind absolute
        tolerances (:data:`~tceas_ctrl.blocks.STATE_KINDS`); ``'other'``
        if omitted (angles and speeds for such a plant).
    tolerance_scales : sequence of float, optional
        Factors on those tolerances, one per state (1 if omitted).

    Returns
    -------
    control.NonlinearIOSystem
        With ``params == {}`` (the numbers are bound, not python-control
        parameters) and ``block.tceas`` its :class:`~tceas_ctrl.blocks.BlockInfo`;
        ``block.tceas.extra['jit_note']`` says why numba cannot compile it
        (None if it can).

    Raises
    ------
    TypeError
        For a function that does not take ``(t, x, u, params, xp)`` or a
        parameter that is not a number.
    ValueError
        For states without `update`, neither function given, a function that
        returns the wrong number of values, or a bad role, kind or name.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> from tceas_ctrl.blocks import REFERENCE_SIGNALS, PLANT_STATES
    >>> def pd_output(t, x, u, p, xp):
    ...     xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa = u
    ...     return (p.kp * (xdh - qh) + p.kd * (vdh - wh),
    ...             p.kp * (xda - qa) + p.kd * (vda - wa))
    >>> pd = user_block(output=pd_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
    ...                 outputs=("uh", "ua"), params={"kp": 2e3, "kd": 40.0},
    ...                 role="controller", name="pd")
    >>> pd.input_labels[-4:], pd.output_labels
    (['qh', 'qa', 'wh', 'wa'], ['uh', 'ua'])
    """
    _check_function("update", update)
    _check_function("output", output)
    inputs, outputs, states = (tuple(inputs), tuple(outputs), tuple(states))
    for label, names in (("inputs", inputs), ("outputs", outputs), ("states", states)):
        bad = [n for n in names if not isinstance(n, str) or not n]
        if bad:
            raise TypeError(f"{label} {bad} are not allowed: signal and state names are "
                            "non-empty strings")
        if len(set(names)) != len(names):
            raise ValueError(f"{label} {list(names)} repeat a name")
    if update is None and output is None:
        raise ValueError("neither update nor output is given: a block needs at least one")
    if states and update is None:
        raise ValueError(f"states {list(states)} are given but no update function: "
                         "update(t, x, u, params, xp) must return their derivatives")
    if update is not None and not states:
        raise ValueError("update is given but the block has no states: name them with states=")
    if not outputs:
        raise ValueError("outputs is empty: a block needs at least one output")
    if output is None and len(outputs) != len(states):
        raise ValueError(f"outputs {list(outputs)} without an output function are the states "
                         f"{list(states)}, one each: give as many, or an output(t, x, u, "
                         "params, xp)")
    if role not in ROLES:
        raise ValueError(f"role = {role!r} is not allowed: must be one of {ROLES}")
    if not isinstance(feedthrough, bool):
        raise TypeError(f"feedthrough = {feedthrough!r} is not allowed: must be True or False")
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name = {name!r} is not allowed: must be a string")
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt) \
            or dt < 0:
        raise ValueError(f"dt = {dt!r} is not allowed: must be 0 (continuous-time) or a "
                         "sample time > 0 s")
    if state_kinds is not None:
        state_kinds = tuple(state_kinds)
        if len(state_kinds) != len(states) or not set(state_kinds) <= set(STATE_KINDS):
            raise ValueError(f"state_kinds = {list(state_kinds)} is not allowed: one of "
                             f"{STATE_KINDS} per state ({len(states)})")
    if tolerance_scales is not None:
        tolerance_scales = tuple(float(s) for s in tolerance_scales)
        if len(tolerance_scales) != len(states) or not all(s > 0 for s in tolerance_scales):
            raise ValueError(f"tolerance_scales = {list(tolerance_scales)} is not allowed: one "
                             f"positive factor per state ({len(states)})")
    k = _params(params)
    if update is not None:
        _probe("update", update, len(states), len(inputs), k, len(states), name or role)
    if output is not None:
        _probe("output", output, len(states), len(inputs), k, len(outputs), name or role)

    plant_like = role == "plant" and states == PLANT_STATES
    if plant_like and initial_state is None:
        initial_state = on_reference          # a plant starts on the loop's command
    if plant_like and state_kinds is None:
        state_kinds = ("angle", "angle", "speed", "speed")
    if initial_state is None or callable(initial_state):
        initial = initial_state
    else:
        values = [float(v) for v in np.asarray(initial_state, dtype=float).reshape(-1)]
        if len(values) != len(states):
            raise ValueError(f"initial_state has {len(values)} values: must have one per "
                             f"state ({len(states)})")

        def initial(t0, context):
            return list(values)

    kernel_update = None if update is None else (
        lambda t, x, u: update(t, x, u, k, SCALAR))
    kernel_output = None if output is None else (
        lambda t, x, u: output(t, x, u, k, SCALAR))
    output_many = None
    if output is not None and _vectorizes(output, len(states), len(inputs), k):
        def output_many(t, x, u):
            return output(t, x, u, k, ARRAY)
    note = _why_not_compiled((update, output))
    jit = None if note else JitForm(output=output, update=update, constants=k)
    return make_block(Kernel(output=kernel_output, update=kernel_update,
                             output_many=output_many, jit=jit),
                      inputs, outputs, states, name or role, role,
                      feedthrough=feedthrough if output is not None else False,
                      initial_state=initial, state_kinds=state_kinds,
                      tolerance_scales=tolerance_scales, params=k,
                      extra={"jit_note": note, "user": True}, dt=dt)
