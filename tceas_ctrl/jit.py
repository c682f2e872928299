"""The optional numba backend: the blocks' own kernels compiled to machine code.

tceas-ctrl runs without numba. With it (``pip install "tceas-ctrl[fast]"``),
:func:`tceas_ctrl.simulate` compiles a loop whose blocks all have compiled
forms into one machine-code right-hand side (``engine="numba"``, the
default when numba is installed; see :mod:`tceas_ctrl.jit_loop`).

Nothing of the model is written twice for this. The kernels of
:mod:`tceas_ctrl.model` and :mod:`tceas_ctrl.laws` take the math backend as
an argument ``xp``; this module teaches numba what
:data:`tceas_ctrl.backend.SCALAR` is (a type with no data whose methods are
:mod:`math`'s), and :func:`jit_function` compiles a kernel with every kernel
it calls, from their own bytecode. The parameters reach the kernels as
named tuples of floats (:class:`~tceas_ctrl.model.mechanics.PlantConstants`
and the like), so one compiled function serves every parameter value: a
campaign of a thousand different plants compiles once, and numba keeps the
machine code on disk between processes (:func:`cache_dir`).

Why numba, measured (``benchmarks/bench_rhs.py``, ``bench_engine.py`` and
``bench_sampled.py``; the user guide has the figures): one right-hand side of
the paper's loop costs 17 us in the Python compiled loop and 2 us compiled
(on a slow day); a 10 s road run takes 0.75 s against 0.23 s, and a 10 s
sampled-data run at 10 kHz, whose loop of 100 000 periods is Python
otherwise, about 10 s against 0.5 s.
"""

import math
import os
import sys
import tempfile
import threading
import types

import numpy as np

from .backend import SCALAR, MathBackend

try:                                # optional: everything works without it
    import numba
except ImportError:                 # pragma: no cover - exercised by the no-numba CI job
    numba = None

__all__ = ["available", "jit_function", "compiled_callee", "cache_dir", "JitUnavailableError"]

#: Environment variable that disables the numba backend when set to ``1``.
DISABLE_VARIABLE = "TCEAS_CTRL_DISABLE_NUMBA"


class JitUnavailableError(RuntimeError):
    """``engine='numba'`` was asked for but numba is not installed (or is disabled)."""


def available():
    """Whether numba is importable and not disabled by ``TCEAS_CTRL_DISABLE_NUMBA=1``."""
    return numba is not None and os.environ.get(DISABLE_VARIABLE, "") != "1"


def cache_dir():
    """Directory for the generated loop modules and numba's machine code.

    ``$TCEAS_CTRL_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/tceas-ctrl`` (by
    default ``~/.cache/tceas-ctrl``); a directory under the system's
    temporary directory if that cannot be created. Deleting it is always
    safe: it only costs a compilation.
    """
    configured = os.environ.get("TCEAS_CTRL_CACHE_DIR")
    if configured:
        candidates = [configured]
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"),
                                                                 ".cache")
        candidates = [os.path.join(base, "tceas-ctrl")]
    uid = os.getuid() if hasattr(os, "getuid") else "user"
    candidates.append(os.path.join(tempfile.gettempdir(), f"tceas-ctrl-{uid}"))
    for path in candidates:
        path = os.path.join(path, f"jit-py{sys.version_info[0]}{sys.version_info[1]}")
        try:
            os.makedirs(path, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return path
    raise OSError(f"no writable cache directory among {candidates}: set TCEAS_CTRL_CACHE_DIR")


_compiled = {}
_lock = threading.RLock()


#: Packages whose Python functions numba compiles by its own rules (its overloads of
#: ``np.clip`` and the like): their functions are left to it.
NUMBA_KNOWS = frozenset({"numpy", "numba", "scipy", "math", "cmath", "operator"})


def compiled_callee(value, caller):
    """Whether `value`, a global that `caller` reads, is compiled with it.

    Every plain Python function: tceas-ctrl's kernels, and a user's (see
    :func:`tceas_ctrl.blocks.user_block`) with the functions they call, in any
    module; but those of :data:`NUMBA_KNOWS`, which numba has its own forms
    of.
    """
    return (isinstance(value, types.FunctionType)
            and (value.__module__ or "").partition(".")[0] not in NUMBA_KNOWS)


def jit_function(func):
    """`func` compiled by numba, with every tceas-ctrl kernel it calls.

    The function is rebuilt from its own bytecode with its globals pointing
    at the compiled forms of the tceas-ctrl functions it calls, then handed
    to ``numba.njit(cache=True)``. Kernels must take the math backend ``xp``
    as an argument and pass it on; inside compiled code it is
    :data:`~tceas_ctrl.backend.SCALAR`.

    Parameters
    ----------
    func : function
        A module-level kernel of tceas-ctrl, or a user's (see
        :func:`tceas_ctrl.blocks.user_block`); the Python functions it
        calls are compiled with it (:func:`compiled_callee`).

    Returns
    -------
    numba dispatcher

    Raises
    ------
    JitUnavailableError
        If numba is not installed.
    """
    if numba is None:
        raise JitUnavailableError("numba is not installed: pip install 'tceas-ctrl[fast]'")
    with _lock:
        if func in _compiled:
            return _compiled[func]
        namespace = dict(func.__globals__)
        for name in func.__code__.co_names:
            value = namespace.get(name)
            if value is not func and compiled_callee(value, func):
                namespace[name] = jit_function(value)
        rebuilt = types.FunctionType(func.__code__, namespace, func.__name__, None,
                                     func.__closure__)
        rebuilt.__qualname__, rebuilt.__module__ = func.__qualname__, func.__module__
        rebuilt.__doc__ = func.__doc__
        # not cached on its own: numba checks only the stamp of a cached function's own file,
        # not of the kernels it calls; the generated loop modules are cached instead,
        # under a name that hashes the source of every module they compile
        dispatcher = numba.njit(rebuilt)
        _compiled[func] = dispatcher
        return dispatcher


# --- SCALAR inside compiled code ---------------------------------------------------

if numba is not None:
    from numba.core import types as nbtypes
    from numba.core.imputils import lower_constant
    from numba.extending import (NativeValue, models, overload_method,
                                 register_model, typeof_impl, unbox)

    class ScalarMathType(nbtypes.Type):
        """numba's type of :data:`~tceas_ctrl.backend.SCALAR`: no data, only methods."""

        def __init__(self):
            super().__init__(name="tceas_ctrl.ScalarMath")

    scalar_math_type = ScalarMathType()

    @typeof_impl.register(MathBackend)
    def _typeof_backend(value, context):
        if value is SCALAR:
            return scalar_math_type
        return None                  # ARRAY stays a Python object (not for compiled code)

    register_model(ScalarMathType)(models.OpaqueModel)

    @lower_constant(ScalarMathType)
    def _constant(context, builder, ty, value):
        return context.get_dummy_value()

    @unbox(ScalarMathType)
    def _unbox(typ, obj, c):
        return NativeValue(c.context.get_dummy_value())

    # each method of SCALAR, as numba should compile it (the typing function returns
    # the implementation, which has the call's signature)
    def _unary(name, impl):
        overload_method(ScalarMathType, name, jit_options={})(
            lambda self, x: impl)

    def _binary(name, impl):
        overload_method(ScalarMathType, name, jit_options={})(
            lambda self, a, b: impl)

    def _ternary(name, impl):
        overload_method(ScalarMathType, name, jit_options={})(
            lambda self, a, b, c: impl)

    _unary("sin", lambda self, x: math.sin(x))
    _unary("cos", lambda self, x: math.cos(x))
    _unary("tanh", lambda self, x: math.tanh(x))
    _unary("exp", lambda self, x: math.exp(x))
    _unary("sqrt", lambda self, x: math.sqrt(x))
    _unary("floor", lambda self, x: math.floor(x))
    _unary("abs", lambda self, x: abs(x))
    _unary("any", lambda self, x: bool(x))
    _unary("zeros", lambda self, x: np.zeros(x))
    _binary("maximum", lambda self, a, b: max(a, b))
    _binary("minimum", lambda self, a, b: min(a, b))
    _binary("logical_and", lambda self, a, b: a and b)
    _binary("logical_or", lambda self, a, b: a or b)
    _ternary("clip", lambda self, a, b, c: b if a < b else c if a > c else a)
    _ternary("where", lambda self, a, b, c: b if a else c)
