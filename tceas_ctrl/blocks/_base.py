"""Signal names shared by the blocks, the blocks' metadata, and the one place blocks are made.

Every block is a :class:`control.NonlinearIOSystem` whose functions close
over their own parameter objects. None of them uses python-control's
``params`` mechanism: python-control merges ``params`` across an
interconnect, so two blocks with a parameter of the same name would silently
share one value. A block built here has ``params == {}``; to change a value,
build a new block.

Each block carries one metadata object, ``block.tceas``, a
:class:`BlockInfo`: what the block is (its role), its parameters and law,
its default initial state, how its states are classified for the solver's
tolerances, and its :class:`Kernel`, the plain-float functions that the
compiled loop of :mod:`tceas_ctrl.engine` calls. :func:`block_info` reads
it (None for a block that is not ours).
"""

import dataclasses
import types
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import control as ct
import numpy as np

__all__ = ["BlockInfo", "Kernel", "JitForm", "block_info", "ROLES", "STATE_KINDS",
           "IgnoredParamsWarning", "state_space_form"]

#: Outputs of a reference block: angle, speed and acceleration per axis.
REFERENCE_SIGNALS = ("xdh", "xda", "vdh", "vda", "adh", "ada")
#: States (and outputs) of the plant.
PLANT_STATES = ("qh", "qa", "wh", "wa")
#: Friction torques (N m), outputs of a friction block.
FRICTION_TORQUES = ("Tfh", "Tfa")
#: Disturbance torques and actuator modelling errors (N m).
DISTURBANCE_TORQUES = ("dh", "da", "fc", "fs")
#: Control voltages (V).
CONTROL_INPUTS = ("uh", "ua")
#: Inputs of the plant.
PLANT_INPUTS = CONTROL_INPUTS + FRICTION_TORQUES + DISTURBANCE_TORQUES
#: Tracking errors z1 = x1 - x1d (rad) and second errors z2 = x2 - alpha1 (rad/s).
ERRORS = ("z1h", "z1a", "z2h", "z2a")
#: Friction estimates, in the order of :data:`tceas_ctrl.params.THETA_NAMES`.
THETA_HAT = tuple(f"thetahat[{i}]" for i in range(6))

#: The roles a block can have (what it is in the block diagram).
ROLES = ("plant", "friction", "disturbance", "reference", "controller", "adaptation", "road",
         "vehicle", "encoder", "estimator", "delay", "voltage_limit", "tracking_error", "other")
#: Kinds of state, for per-kind solver tolerances (see :func:`tceas_ctrl.absolute_tolerances`).
STATE_KINDS = ("angle", "speed", "estimate", "vehicle", "other")
#: Angles the digital controller measures (encoder outputs), rad.
MEASURED_ANGLES = ("qh_meas", "qa_meas")
#: Speeds the digital controller estimates, rad/s.
ESTIMATED_SPEEDS = ("wh_est", "wa_est")
#: Voltages the digital controller commands (before delay and limit), V.
COMMANDED_VOLTAGES = ("uh_cmd", "ua_cmd")
#: Commanded voltages after the computation delay, V.
DELAYED_VOLTAGES = ("uh_delayed", "ua_delayed")
#: 1.0 where the voltage limiter changed the voltage at a sample, else 0.0.
SATURATION_FLAGS = ("sat_h", "sat_a")
#: The digital controller's errors, computed from the measured signals.
MEASURED_ERRORS = ("z1h_meas", "z1a_meas", "z2h_meas", "z2a_meas")


@dataclass(frozen=True)
class JitForm:
    """How numba compiles a block (:mod:`tceas_ctrl.jit_loop`): module-level kernels and numbers.

    Attributes
    ----------
    output, update : function or None
        Module-level functions ``f(t, x, u, constants, xp)`` returning a
        tuple of floats, with `x` and `u` tuples of floats; the block's
        :class:`Kernel` calls the same functions with ``xp=SCALAR``. None
        where the block has no such function (no states; outputs are the
        states).
    constants : tuple
        The block's numbers: a (named) tuple of floats, of such tuples, or
        of 1-D float arrays. They are passed at run time, so one compiled
        loop serves every parameter value.
    """

    output: Optional[Callable] = None
    update: Optional[Callable] = None
    constants: Any = ()


@dataclass(frozen=True)
class Kernel:
    """The plain-float functions of a block, for the compiled loop.

    Attributes
    ----------
    output : callable or None
        ``output(t, x, u) -> sequence`` of the block's outputs, with `x` and
        `u` sequences of floats (states and inputs in label order). None:
        the outputs are the states.
    update : callable or None
        ``update(t, x, u) -> sequence`` of the state derivatives; None for a
        static block.
    output_many : callable or None
        Vectorized output: ``output_many(t, X, U) -> sequence`` of arrays,
        with `t` an array of shape ``(n,)`` and `X`, `U` sequences of such
        arrays (one per state and input). Used to reconstruct the outputs
        from a state trajectory in one pass. None: the compiled loop calls
        `output` point by point for this block.
    jit : JitForm or None
        The same functions in the form numba compiles; None for a block
        that the numba engine cannot compile (then it is evaluated in Python
        if it is a function of time alone, else the loop stays on the
        Python engine).

    Notes
    -----
    Kernels must be pure: no state kept between calls except caches keyed by
    their arguments (an ODE solver evaluates at times out of order and
    repeats points).
    """

    output: Optional[Callable] = None
    update: Optional[Callable] = None
    output_many: Optional[Callable] = None
    jit: Optional[JitForm] = None


def _affine(M, N, x, u, rows, xp):
    """``M x + N u`` for flattened ``M`` (rows x len(x)) and ``N`` (rows x len(u))."""
    nx, nu = len(x), len(u)
    out = xp.zeros(rows)        # through xp: symbols need an array that holds them
    for i in range(rows):
        acc = 0.0
        for j in range(nx):
            acc += M[i * nx + j] * x[j]
        for j in range(nu):
            acc += N[i * nu + j] * u[j]
        out[i] = acc
    return out


def state_space_rates(t, x, u, k, xp):
    """Compiled kernel of a linear block: ``A x + B u`` as an array (``k = (A, B, C, D)``, flat)."""
    return _affine(k[0], k[1], x, u, len(x), xp)


def state_space_outputs(t, x, u, k, xp):
    """Compiled kernel of a linear block: ``C x + D u`` as an array."""
    nx, nu = len(x), len(u)
    return _affine(k[2], k[3], x, u, k[2].size // nx if nx else k[3].size // nu, xp)


def state_space_gain(t, x, u, k, xp):
    """Compiled kernel of a static linear block (no states): ``D u`` as an array."""
    nu = len(u)
    rows = k[3].size // nu if nu else 0
    out = xp.zeros(rows)
    for i in range(rows):
        acc = 0.0
        for j in range(nu):
            acc += k[3][i * nu + j] * u[j]
        out[i] = acc
    return out


def state_space_form(A, B, C, D):
    """The :class:`JitForm` of the linear system ``(A, B, C, D)``.

    A static one (no states, a gain ``D``) gets an output-only kernel: numba
    cannot index the empty state tuple of the general one.
    """
    constants = tuple(np.asarray(m, dtype=float).reshape(-1) for m in (A, B, C, D))
    if np.asarray(A).size == 0:
        return JitForm(output=state_space_gain, constants=constants)
    return JitForm(output=state_space_outputs, update=state_space_rates, constants=constants)


def _zeros(n):
    def initial(t0, context):
        return [0.0] * n
    return initial


@dataclass(frozen=True)
class BlockInfo:
    """What tceas-ctrl knows about one of its blocks (``block.tceas``).

    Attributes
    ----------
    role : str
        One of :data:`ROLES`; blocks are found by role, never by name.
    kernel : Kernel
        Plain-float functions for the compiled loop.
    feedthrough : bool
        Whether the outputs depend on the inputs at the same instant. The
        compiled loop orders the blocks by this; a cycle of feedthrough
        blocks is an algebraic loop.
    initial_state : callable
        ``(t0, context) -> list`` of the default initial state; `context`
        maps ``'reference'`` to the loop's reference signal, ``'road'`` to
        its road block's :class:`BlockInfo` and ``'theta_hat0'`` to a
        requested initial estimate (each None if absent).
    state_kinds : tuple of str
        Kind of each state (:data:`STATE_KINDS`).
    tolerance_scales : tuple of float
        Factor applied to each state's per-kind absolute tolerance (``Gamma_i``
        for the estimates, 1 otherwise).
    params : object, optional
        The block's parameter object (PlantParams, FrictionParams,
        ReferenceSignal, RoadProfile, ...).
    law : object, optional
        The bound law of a controller or adaptation block.
    extra : dict
        Role-specific facts (a road block's ``harmonics`` and
        ``vehicle_params``; a mount-load block's ``plant_params``).
    """

    role: str
    kernel: Kernel
    feedthrough: bool
    initial_state: Callable
    state_kinds: tuple = ()
    tolerance_scales: tuple = ()
    params: Any = None
    law: Any = None
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.role not in ROLES:
            raise ValueError(f"role = {self.role!r} is not allowed: must be one of {ROLES}")
        unknown = set(self.state_kinds) - set(STATE_KINDS)
        if unknown:
            raise ValueError(f"state_kinds {sorted(unknown)} are not allowed: must be in "
                             f"{STATE_KINDS}")
        if len(self.tolerance_scales) != len(self.state_kinds):
            raise ValueError("tolerance_scales must have one entry per state")


def block_info(block):
    """The :class:`BlockInfo` of a tceas-ctrl block, or None for any other system."""
    info = getattr(block, "tceas", None)
    return info if isinstance(info, BlockInfo) else None


def parameter_names(obj, depth=3):
    """Names of the dataclass fields in `obj`, its fields and (for a law) its attributes."""
    names = set()
    if depth == 0 or obj is None or isinstance(obj, (str, bytes, int, float, np.ndarray)):
        return names
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            names.add(f.name)
            names |= parameter_names(getattr(obj, f.name), depth - 1)
    elif isinstance(obj, (tuple, list)):
        for item in obj:
            names |= parameter_names(item, depth - 1)
    elif hasattr(obj, "__dict__") and not isinstance(obj, (types.FunctionType, type)):
        for key, value in vars(obj).items():
            if not key.startswith("_"):
                names |= parameter_names(value, depth - 1)
    return names


class IgnoredParamsWarning(UserWarning):
    """python-control passed ``params`` that name a block's own parameters; they are ignored."""


def _warn_params(name, params, own):
    """Say once per block that python-control ``params`` naming its parameters are ignored.

    A warning, not an error: python-control hands every block of a diagram the
    merged params of all its blocks, so the names may come from a user's block
    rather than from a ``params=`` argument, and nothing here can tell which.
    """
    hit = sorted(own.intersection(params))
    warnings.warn(IgnoredParamsWarning(
        f"params {hit} reached block {name!r} and are ignored: tceas-ctrl blocks bind their "
        "parameters when they are built, e.g. closed_loop(..., plant_params=PlantParams(...)) "
        "or plant_block(plant_params=...); build a new loop instead of passing params= (if "
        "another block of the diagram has parameters of these names, this warning is about "
        "them and can be ignored)"), stacklevel=3)


def make_block(kernel, inputs, outputs, states, name, role, *, feedthrough, initial_state=None,
               state_kinds=None, tolerance_scales=None, params=None, law=None, extra=None,
               dt=0):
    """Create a NonlinearIOSystem from a kernel, with named signals and its BlockInfo.

    The python-control functions call the same kernel as the compiled loop,
    so the two engines evaluate the same arithmetic. ``dt > 0`` makes a
    discrete-time block, whose update is the next state.
    """
    states = tuple(states or ())
    k_out, k_upd = kernel.output, kernel.update

    # python-control hands every block of an interconnect the merged params of all
    # blocks (a user's block may have some) plus those of the call: say so when some
    # name one of this block's own parameters, which are ignored
    own = frozenset(parameter_names(params) | parameter_names(law))
    warned = []        # once per block: the warning changes no output

    def check(params):
        if params and not warned and not own.isdisjoint(params):
            warned.append(True)
            _warn_params(name, params, own)

    def updfcn(t, x, u, params):
        check(params)
        return np.array(k_upd(t, x.tolist(), u.tolist()), dtype=float)

    def outfcn(t, x, u, params):
        check(params)
        return np.array(k_out(t, x.tolist(), u.tolist()), dtype=float)

    kwargs = {"states": list(states)} if states else {}    # static: leave states unset
    block = ct.nlsys(updfcn if k_upd is not None else None,
                     outfcn if k_out is not None else None, inputs=list(inputs),
                     outputs=list(outputs), name=name,
                     params={}, dt=dt, **kwargs)
    kinds = tuple(state_kinds) if state_kinds is not None else ("other",) * len(states)
    block.tceas = BlockInfo(
        role=role, kernel=kernel, feedthrough=feedthrough,
        initial_state=initial_state or _zeros(len(states)), state_kinds=kinds,
        tolerance_scales=tuple(tolerance_scales) if tolerance_scales is not None
        else (1.0,) * len(states),
        params=params, law=law, extra=dict(extra or {}))
    return block
