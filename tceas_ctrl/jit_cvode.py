"""The compiled stiff solver: SUNDIALS' CVODE (BDF) on the numba loop, with its exact Jacobian.

:class:`CvodeLoop` emits, for one :class:`~tceas_ctrl.program.LoopProgram`,
a module that numba compiles: the loop's right-hand side (as
:mod:`tceas_ctrl.jit_loop` emits it), its Jacobian (straight-line code
written from the CasADi graph of :mod:`tceas_ctrl.symbolic`), the two as C
callbacks of CVODE (``numba.cfunc``), and a driver that calls ``CVode``
from one output time to the next. So the whole integration runs in machine
code: no evaluation, no Jacobian and no output point goes through Python.
The module is cached on disk like the loop's (:func:`tceas_ctrl.jit.cache_dir`).

The C functions are called through their addresses, passed in at run time
(:func:`pointer_data`, :func:`cvode_call`), not through ctypes objects
that numba would have to freeze into the machine code: an address differs
between processes, and numba cannot cache a function that holds one.

Without CasADi, or for a loop whose kernels cannot be traced on symbols,
CVODE forms the Jacobian itself by difference quotients (one right-hand
side per state); :attr:`CvodeLoop.jacobian` says which, and why.
"""

import ctypes
import json
import os
import threading
import warnings
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import jit, sundials, symbolic
from .jit_loop import (JitUnsupportedError, NumbaModule, _time_alone_in_python, _too_large,
                       _uncompilable, cache_key)

__all__ = ["CvodeLoop", "CvodeRun", "pointer_data", "cvode_call", "float_pointer",
           "word_pointer", "STATUS_SLOTS"]

if jit.numba is not None:
    from llvmlite import ir
    from numba.core import types as nbtypes
    from numba.extending import intrinsic

    _I8P = ir.IntType(8).as_pointer()
    _F64P = ir.DoubleType().as_pointer()

    @intrinsic
    def pointer_data(typingctx, function, obj):
        """``function(obj)`` for a C function ``double *f(void *)`` at address `function`."""
        def codegen(context, builder, signature, args):
            fnty = ir.FunctionType(_F64P, [_I8P])
            callee = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(callee, [builder.inttoptr(args[1], _I8P)])
        return nbtypes.CPointer(nbtypes.float64)(nbtypes.uint64, nbtypes.uint64), codegen

    @intrinsic
    def cvode_call(typingctx, function, mem, tout, y, tret, task):
        """``CVode(mem, tout, y, tret, task)`` for CVode at address `function`."""
        def codegen(context, builder, signature, args):
            fnty = ir.FunctionType(ir.IntType(32), [_I8P, ir.DoubleType(), _I8P, _F64P,
                                                    ir.IntType(32)])
            callee = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(callee, [
                builder.inttoptr(args[1], _I8P), args[2], builder.inttoptr(args[3], _I8P),
                builder.inttoptr(args[4], _F64P), args[5]])
        u64 = nbtypes.uint64
        return nbtypes.int32(u64, u64, nbtypes.float64, u64, u64, nbtypes.int32), codegen

    @intrinsic
    def float_pointer(typingctx, address):
        """The address as a ``double *`` (for ``numba.carray``)."""
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], _F64P)
        return nbtypes.CPointer(nbtypes.float64)(nbtypes.uint64), codegen

    @intrinsic
    def word_pointer(typingctx, address):
        """The address as a ``uint64 *`` (for ``numba.carray``)."""
        def codegen(context, builder, signature, args):
            return builder.inttoptr(args[0], ir.IntType(64).as_pointer())
        return nbtypes.CPointer(nbtypes.uint64)(nbtypes.uint64), codegen

#: The run's status array: evaluations, Jacobians, whether a non-finite derivative was
#: met, its time, then the state there (``STATUS_SLOTS + nstates`` entries).
STATUS_SLOTS = 4
#: What the driver returns when the evaluation budget is spent.
_STALLED = -1000

def _callbacks(n, sizes, exact):
    """Source of the C callbacks and of the driver (``sizes``: P, u and cache lengths)."""
    nP, nu, nc = sizes
    # user_data: addresses of N_VGetArrayPointer, SUNDenseMatrix_Data, P, u, cache, status
    unpack = [
        "    H = carray(word_pointer(user_data), 6)",
        f"    P = carray(float_pointer(H[2]), {nP})",
        f"    u = carray(float_pointer(H[3]), {nu})",
        f"    cache = carray(float_pointer(H[4]), {nc})",
        f"    status = carray(float_pointer(H[5]), {STATUS_SLOTS + n})",
    ]
    lines = [
        "from numba import carray",
        "from tceas_ctrl.jit_cvode import pointer_data, cvode_call, float_pointer, "
        "word_pointer",
        "",
        "_EMPTY_S = np.zeros(0)           # no table: every block of time alone is compiled",
        "",
        "",
        "@numba.cfunc('int32(float64, uint64, uint64, uint64)', cache=True)",
        "def cvode_rhs(t, y, ydot, user_data):",
        *unpack,
        "    status[0] += 1.0",
        f"    x = carray(pointer_data(H[0], y), {n})",
        f"    d = carray(pointer_data(H[0], ydot), {n})",
        "    try:",
        "        out = rhs(t, x, u, _EMPTY_S, P, cache)",
        "    except Exception:              # a C callback cannot raise: keep it, and stop",
        "        status[2] = 2.0",
        "        status[3] = t",
        f"        for i in range({n}):",
        f"            status[{STATUS_SLOTS} + i] = x[i]",
        "        return -1",
        "    good = True",
        f"    for i in range({n}):",
        "        v = out[i]",
        "        d[i] = v",
        "        if not (v - v == 0.0):        # NaN or inf",
        "            good = False",
        "    if good:",
        "        return 0",
        "    if status[2] == 0.0:           # keep the first, for the error message",
        "        status[2] = 1.0",
        "        status[3] = t",
        f"        for i in range({n}):",
        f"            status[{STATUS_SLOTS} + i] = x[i]",
        "    return 1                        # recoverable: CVODE tries a smaller step",
    ]
    if exact:
        lines += [
            "",
            "",
            "@numba.cfunc('int32(float64, uint64, uint64, uint64, uint64, uint64, uint64, "
            "uint64)', cache=True)",
            "def cvode_jac(t, y, fy, Jm, user_data, tmp1, tmp2, tmp3):",
            *unpack,
            "    status[1] += 1.0",
            f"    x = carray(pointer_data(H[0], y), {n})",
            f"    J = carray(pointer_data(H[1], Jm), {n * n})",
            "    try:",
            "        jac(t, x, u, _EMPTY_S, P, cache, J)",
            "    except Exception:",
            "        return 1",
            f"    for i in range({n * n}):",
            "        if not (J[i] - J[i] == 0.0):",
            "            return 1",
            "    return 0",
        ]
    lines += [
        "",
        "",
        "@numba.njit(cache=True)",
        "def drive(cvode, array_pointer, mem, y, tret, timepts, out, status, total, window):",
        "    since = 0.0",
        f"    x = carray(pointer_data(array_pointer, y), {n})",
        "    for k in range(1, timepts.size):",
        "        flag = cvode_call(cvode, mem, timepts[k], y, tret, 1)",
        "        if flag < 0:",
        "            return flag, k",
        f"        for i in range({n}):",
        "            out[k, i] = x[i]",
        "        if status[0] > total or status[0] - since > window:",
        f"            return {_STALLED}, k + 1",
        "        since = status[0]",
        "    return 0, timepts.size",
    ]
    return lines


@dataclass
class CvodeRun:
    """What one CVODE integration gave.

    Attributes
    ----------
    t : ndarray
        The output points reached (all of them if `success`).
    Y : ndarray, shape (nstates, len(t))
    success : bool
    message : str or None
        CVODE's flag and the time reached, if it failed.
    t_reached : float
    nfev, njev, nsteps : int
        Right-hand sides (with those of difference-quotient Jacobians),
        Jacobians, steps.
    nonfinite : tuple or None
        ``(t, x)`` of the first non-finite state derivative met (CVODE then
        retried a smaller step), or of the evaluation that raised (the run
        then stops: a C callback cannot raise), for the error message.
    """

    t: np.ndarray
    Y: np.ndarray
    success: bool
    message: Optional[str]
    t_reached: float
    nfev: int
    njev: int
    nsteps: int
    nonfinite: Optional[tuple]


class CvodeLoop:
    """A continuous-time loop program integrated by CVODE in machine code.

    Parameters
    ----------
    program : LoopProgram
        Every block that depends on states or inputs has a compiled form,
        and no block of time alone is evaluated in Python.
    exact : bool, optional
        Trace the exact Jacobian (default True; needs CasADi). False, or a
        loop that cannot be traced, leaves the Jacobian to CVODE's
        difference quotients.

    Attributes
    ----------
    jacobian : str
        ``'exact'`` or ``'difference quotients'``.
    jacobian_note : str or None
        Why the Jacobian is not exact.
    constants : ndarray
        The packed numbers of the blocks (as :class:`~tceas_ctrl.jit_loop.JitLoop`).
    source : str
        The generated module.

    Raises
    ------
    JitUnsupportedError
        For a block without a compiled form, or a block of time alone that
        only Python evaluates.
    tceas_ctrl.sundials.SundialsUnavailableError
        Without the SUNDIALS libraries.
    """

    def __init__(self, program, exact=True):
        if not jit.available():
            raise jit.JitUnavailableError("the CVODE solver needs numba: pip install "
                                          "'tceas-ctrl[fast]'")
        self.library = sundials.library()
        if program.discrete:
            raise ValueError(f"{program.name!r} is discrete-time: CVODE integrates "
                             "continuous-time loops")
        # no table: a block of time alone that only Python evaluates cannot be called back
        missing = [program.blocks[b].name for b in _time_alone_in_python(program)] or (
            _uncompilable(program, ()))
        large = [n for n in _too_large(program) if n not in missing]
        if missing or large:
            raise JitUnsupportedError(missing, program.name, large)
        self.program, self.nstates = program, program.nstates
        lines = None
        self.jacobian_note = ("exact=False" if not exact else None if symbolic.available()
                              else "CasADi is not installed")
        module = NumbaModule(f"CVODE on a loop {' -> '.join(program.order)}")
        self.constants = np.array(module.add_function(program, "rhs", cached=True),
                                  dtype=float)
        if exact and symbolic.available():
            lines, self.jacobian_note = _jacobian_source(program, module.source())
        self.jacobian = "exact" if lines is not None else "difference quotients"
        self._cache_size = module.cache_size
        if lines is not None:
            module.add_helpers(symbolic.HELPERS)
            module.add_jacobian(program, "jac", lines)
        sizes = (self.constants.size, len(program.input_labels), self._cache_size)
        module.add_source(_callbacks(self.nstates, sizes, lines is not None))
        self.source = module.source()
        generated = module.load()
        self._rhs_address = generated.cvode_rhs.address
        self._jac_address = generated.cvode_jac.address if lines is not None else None
        self._drive = generated.drive

    def integrate(self, timepts, X0, u=None, *, rtol, atol, max_step=None,
                  max_steps=20_000, budget=None):
        """Integrate from ``X0`` at ``timepts[0]`` over the output grid `timepts`.

        Parameters
        ----------
        timepts : ndarray
            Increasing output times.
        X0 : ndarray
        u : ndarray, optional
            Constant inputs of the diagram (zeros if omitted).
        rtol : float
        atol : ndarray
            Per state.
        max_step : float, optional
            Bound on CVODE's step, s.
        max_steps : int, optional
            Steps allowed between two output points.
        budget : tceas_ctrl.integrators.Budget, optional
            The run counts as stalled once its right-hand-side evaluations pass
            ``budget.total``, or once one interval between output points takes
            more than ``budget.window`` of them; no limit if omitted.

        Returns
        -------
        CvodeRun
        """
        lib, n = self.library, self.nstates
        timepts = np.ascontiguousarray(timepts, dtype=float)
        P = np.ascontiguousarray(self.constants)
        u = np.zeros(len(self.program.input_labels)) if u is None else np.ascontiguousarray(
            u, dtype=float)
        cache = np.full(self._cache_size, np.nan)
        status = np.zeros(STATUS_SLOTS + n)
        out = np.empty((timepts.size, n))
        out[0] = X0
        tret = np.zeros(1)
        addresses = lib.addresses
        header = np.array([addresses["N_VGetArrayPointer_Serial"],
                           addresses["SUNDenseMatrix_Data"], P.ctypes.data, u.ctypes.data,
                           cache.ctypes.data, status.ctypes.data], dtype=np.uint64)
        total, window = (1e300, 1e300) if budget is None else (float(budget.total),
                                                               float(budget.window))
        with _Memory(lib, n) as memory:
            memory.values(memory.y)[:] = X0
            memory.values(memory.atol)[:] = atol
            mem = memory.mem
            checks = [
                ("CVodeInit", lib.CVodeInit(mem, self._rhs_address, float(timepts[0]),
                                            memory.y)),
                ("CVodeSVtolerances", lib.CVodeSVtolerances(mem, float(rtol), memory.atol)),
                ("CVodeSetLinearSolver", lib.CVodeSetLinearSolver(mem, memory.solver,
                                                                  memory.matrix)),
                ("CVodeSetUserData", lib.CVodeSetUserData(mem, header.ctypes.data)),
                ("CVodeSetMaxNumSteps", lib.CVodeSetMaxNumSteps(mem, int(max_steps))),
                # never a step past the end (where a table of time may end)
                ("CVodeSetStopTime", lib.CVodeSetStopTime(mem, float(timepts[-1]))),
            ]
            if self._jac_address is not None:
                checks.append(("CVodeSetJacFn", lib.CVodeSetJacFn(mem, self._jac_address)))
            if max_step is not None:
                checks.append(("CVodeSetMaxStep", lib.CVodeSetMaxStep(mem, float(max_step))))
            for name, flag in checks:
                if flag != 0:
                    raise RuntimeError(f"{name} returned {lib.flag_name(flag)}")
            flag, reached = self._drive(addresses["CVode"],
                                        addresses["N_VGetArrayPointer_Serial"], mem,
                                        memory.y, tret.ctypes.data, timepts, out, status,
                                        total, window)
            stats = memory.statistics()
            t_now = memory.current_time()
        flag, reached = int(flag), int(reached)
        nonfinite = (float(status[3]), status[STATUS_SLOTS:].copy()) if status[2] else None
        raised = status[2] == 2.0
        if flag == 0:
            return CvodeRun(timepts, out.T, True, None, float(timepts[-1]), *stats, nonfinite)
        t_failed = t_now if flag != _STALLED else float(timepts[reached - 1])
        if raised:
            what = (f"the right-hand side raised at t = {status[3]:.6g} s (a C callback "
                    "cannot pass the error on; the next method's evaluation shows it)")
        elif flag == _STALLED:
            what = (f"stalled: {int(status[0])} right-hand-side evaluations by t = "
                    f"{t_failed:.6g} s ({budget.per_point} per output point, at most "
                    f"{window:.0f} between two)")
        else:
            what = f"{lib.flag_name(flag)} at t = {t_failed:.6g} s"
        return CvodeRun(timepts[:reached], out[:reached].T, False, "CVODE failed: " + what,
                        t_failed, *stats, nonfinite)


_TRACED = {}
_TRACED_LOCK = threading.Lock()


def _flags(value):
    """The booleans among a block's numbers (they select the code that is traced)."""
    if isinstance(value, tuple):
        return tuple(flag for item in value for flag in _flags(item))
    return (value,) if isinstance(value, bool) else ()


def _jacobian_source(program, rhs_source):
    """``(lines, note)``: the traced Jacobian's source, or None and why not.

    Kept per process for each right-hand side (its source fixes the blocks,
    their kernels and the sizes of their numbers) and set of flags: a
    campaign traces once, not once per draw.
    """
    flags = tuple(_flags(block.kernel.jit.constants) for block in program.blocks
                  if block.kernel.jit is not None)
    functions = [f for block in program.blocks if block.kernel.jit is not None
                 for f in (block.kernel.jit.output, block.kernel.jit.update) if f is not None]
    key = cache_key(f"{rhs_source}\n# flags {flags!r}\n# traced by "
                    f"{symbolic._fingerprint()}", functions)
    with _TRACED_LOCK:
        if key not in _TRACED:
            _TRACED[key] = _traced_on_disk(key, program)
        return _TRACED[key]


def _traced_on_disk(key, program):
    """The traced Jacobian from the cache directory, traced and written there once.

    So that a process whose cache is warm does not import CasADi (about
    0.2 s) nor trace (about 20 ms per loop).
    """
    path = os.path.join(jit.cache_dir(), f"tceas_jacobian_{key}.json")
    try:
        with open(path) as handle:
            saved = json.load(handle)
        return saved["lines"], saved["note"]
    except FileNotFoundError:
        pass
    except (OSError, ValueError, KeyError, TypeError) as exc:    # damaged: traced again
        warnings.warn(f"the machine-code cache in {jit.cache_dir()} held a damaged entry "
                      f"({os.path.basename(path)}: {type(exc).__name__}): discarded, and "
                      "rebuilt", RuntimeWarning, stacklevel=2)
    try:
        lines, note = symbolic.loop_jacobian(program).source(), None
    except symbolic.SymbolicTraceError as exc:
        lines, note = None, str(exc)
    tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
    with open(tmp, "w") as handle:
        json.dump({"lines": lines, "note": note}, handle)
    os.replace(tmp, path)
    return lines, note


class _Memory:
    """CVODE's memory, vectors, matrix and linear solver for one run (freed on exit)."""

    def __init__(self, lib, n):
        self.lib, self.n = lib, n

    def __enter__(self):
        lib, n = self.lib, self.n
        self._box = np.zeros(1, dtype=np.uint64)
        if lib.SUNContext_Create(0, self._box.ctypes.data) != 0:
            raise RuntimeError("SUNContext_Create failed")
        self.context = int(self._box[0])
        lib.SUNContext_ClearErrHandlers(self.context)     # failures are reported by flag
        self.y = lib.N_VNew_Serial(n, self.context)
        self.atol = lib.N_VNew_Serial(n, self.context)
        self.matrix = lib.SUNDenseMatrix(n, n, self.context)
        self.solver = lib.SUNLinSol_Dense(self.y, self.matrix, self.context)
        self.mem = lib.CVodeCreate(sundials.CV_BDF, self.context)
        if not all((self.y, self.atol, self.matrix, self.solver, self.mem)):
            self.__exit__(None, None, None)
            raise MemoryError("SUNDIALS could not allocate the solver")
        return self

    def values(self, vector):
        return np.ctypeslib.as_array(self.lib.N_VGetArrayPointer_Serial(vector), (self.n,))

    def statistics(self):
        lib, mem, count = self.lib, self.mem, ctypes.c_long()

        def read(function):
            function(mem, ctypes.addressof(count))
            return int(count.value)
        nfev = read(lib.CVodeGetNumRhsEvals) + read(lib.CVodeGetNumLinRhsEvals)
        return nfev, read(lib.CVodeGetNumJacEvals), read(lib.CVodeGetNumSteps)

    def current_time(self):
        value = ctypes.c_double()
        self.lib.CVodeGetCurrentTime(self.mem, ctypes.addressof(value))
        return float(value.value)

    def __exit__(self, *exc):
        lib = self.lib
        if getattr(self, "mem", None):
            box = np.array([self.mem], dtype=np.uint64)
            lib.CVodeFree(box.ctypes.data)
        if getattr(self, "solver", None):
            lib.SUNLinSolFree(self.solver)
        if getattr(self, "matrix", None):
            lib.SUNMatDestroy(self.matrix)
        for vector in (getattr(self, "y", None), getattr(self, "atol", None)):
            if vector:
                lib.N_VDestroy(vector)
        lib.SUNContext_Free(self._box.ctypes.data)
        return False
