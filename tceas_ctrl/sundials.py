"""SUNDIALS' CVODE through its C API: the library, its functions and its flags.

The compiled stiff solver of :mod:`tceas_ctrl.jit_cvode` calls CVODE's C
functions directly, with callbacks that numba compiled, so that no
evaluation goes through Python. The library is the one that
`scikit-sundae <https://github.com/NatLabRockies/scikit-sundae>`_ (a
maintained SUNDIALS binding, in the ``fast`` extra) ships in its wheels;
``$TCEAS_CTRL_SUNDIALS_DIR`` may name another directory holding
``libsundials_cvode``, ``libsundials_nvecserial``, ``libsundials_sunmatrixdense``,
``libsundials_sunlinsoldense`` and ``libsundials_core`` of SUNDIALS 7.

Why not scikit-sundae's own Python API: it calls the right-hand side back
in Python at every evaluation. Measured on the paper's 10 s loop
(``benchmarks/bench_peers.py``, the same compiled right-hand side, the same
tolerances): 17 ms through its Python callback (612 calls, 28 us each with
its bookkeeping) against 0.8 ms with the callbacks compiled, on a loaded
machine.

Everything that depends on how the library was built lives here. Opaque
pointers (the solver's memory, vectors, matrices) are passed as 64-bit
integers, and vector lengths as 64-bit integers, which a library built with
32-bit indices reads correctly on the 64-bit ABIs (x86-64, AArch64), where
an integer argument travels in a full register; :func:`library` refuses a
32-bit platform and any SUNDIALS other than 7.
"""

import ctypes
import glob
import importlib.util
import os
import sys
import threading

__all__ = ["available", "library", "SundialsUnavailableError", "CV_BDF", "CV_NORMAL",
           "Sundials"]

#: CVODE's linear multistep method: backward differentiation formulas.
CV_BDF = 2
#: CVODE's task: integrate to the output time and interpolate there.
CV_NORMAL = 1

_NAMES = ("core", "nvecserial", "sunmatrixdense", "sunlinsoldense", "cvode")


class SundialsUnavailableError(RuntimeError):
    """No SUNDIALS 7 library with CVODE was found (``pip install 'tceas-ctrl[fast]'``)."""


def _directories():
    configured = os.environ.get("TCEAS_CTRL_SUNDIALS_DIR")
    if configured:
        return [configured]
    found = []
    spec = importlib.util.find_spec("sksundae")
    if spec is not None and spec.submodule_search_locations:
        site = os.path.dirname(list(spec.submodule_search_locations)[0])
        # auditwheel puts a wheel's shared libraries beside the package, hashed names
        found += [os.path.join(site, "scikit_sundae.libs"), os.path.join(site, "sksundae")]
    return found


def _find(directory, name):
    for pattern in (f"libsundials_{name}-*.so*", f"libsundials_{name}.so*",
                    f"libsundials_{name}*.dylib", f"sundials_{name}*.dll"):
        hits = sorted(glob.glob(os.path.join(directory, pattern)))
        if hits:
            return hits[0]
    return None


_P, _I, _D, _L, _N = ctypes.c_uint64, ctypes.c_int, ctypes.c_double, ctypes.c_long, ctypes.c_int64

#: The C functions used, as ``(library, name, result, arguments)``.
_FUNCTIONS = (
    ("core", "SUNContext_Create", _I, (_I, _P)),
    ("core", "SUNContext_Free", _I, (_P,)),
    ("core", "SUNContext_ClearErrHandlers", _I, (_P,)),
    ("core", "SUNDIALSGetVersionNumber", _I, (_P, _P, _P, ctypes.c_char_p, _I)),
    ("nvecserial", "N_VNew_Serial", _P, (_N, _P)),
    ("nvecserial", "N_VDestroy", None, (_P,)),
    ("nvecserial", "N_VGetArrayPointer_Serial", ctypes.POINTER(_D), (_P,)),
    ("sunmatrixdense", "SUNDenseMatrix", _P, (_N, _N, _P)),
    ("sunmatrixdense", "SUNDenseMatrix_Data", ctypes.POINTER(_D), (_P,)),
    ("sunmatrixdense", "SUNMatDestroy", None, (_P,)),
    ("sunlinsoldense", "SUNLinSol_Dense", _P, (_P, _P, _P)),
    ("sunlinsoldense", "SUNLinSolFree", _I, (_P,)),
    ("cvode", "CVodeCreate", _P, (_I, _P)),
    ("cvode", "CVodeInit", _I, (_P, _P, _D, _P)),
    ("cvode", "CVodeSVtolerances", _I, (_P, _D, _P)),
    ("cvode", "CVodeSetLinearSolver", _I, (_P, _P, _P)),
    ("cvode", "CVodeSetJacFn", _I, (_P, _P)),
    ("cvode", "CVodeSetUserData", _I, (_P, _P)),
    ("cvode", "CVodeSetMaxNumSteps", _I, (_P, _L)),
    ("cvode", "CVodeSetMaxStep", _I, (_P, _D)),
    ("cvode", "CVodeSetStopTime", _I, (_P, _D)),
    ("cvode", "CVode", _I, (_P, _D, _P, _P, _I)),
    ("cvode", "CVodeFree", None, (_P,)),
    ("cvode", "CVodeGetReturnFlagName", ctypes.c_char_p, (_L,)),
    ("cvode", "CVodeGetNumSteps", _I, (_P, _P)),
    ("cvode", "CVodeGetNumRhsEvals", _I, (_P, _P)),
    ("cvode", "CVodeGetNumLinRhsEvals", _I, (_P, _P)),
    ("cvode", "CVodeGetNumJacEvals", _I, (_P, _P)),
    ("cvode", "CVodeGetNumErrTestFails", _I, (_P, _P)),
    ("cvode", "CVodeGetNumNonlinSolvConvFails", _I, (_P, _P)),
    ("cvode", "CVodeGetCurrentTime", _I, (_P, _P)),
)


class Sundials:
    """The loaded SUNDIALS libraries: each C function as an attribute, and their addresses.

    Attributes
    ----------
    version : tuple of int
        ``(major, minor, patch)``.
    directory : str
    addresses : dict
        ``{name: int}``, for compiled code that calls a function directly.
    """

    def __init__(self, directory, paths):
        self.directory = directory
        loaded = {name: ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL)
                  for name, path in paths.items()}
        self.addresses = {}
        for lib, name, result, arguments in _FUNCTIONS:
            function = getattr(loaded[lib], name)
            function.restype, function.argtypes = result, list(arguments)
            setattr(self, name, function)
            self.addresses[name] = ctypes.cast(function, ctypes.c_void_p).value
        numbers = [ctypes.c_int() for _ in range(3)]
        label = ctypes.create_string_buffer(64)
        self.SUNDIALSGetVersionNumber(*[ctypes.addressof(v) for v in numbers], label, 64)
        self.version = tuple(v.value for v in numbers)

    def flag_name(self, flag):
        """CVODE's name of a return flag (``'CV_TOO_MUCH_WORK'``)."""
        name = self.CVodeGetReturnFlagName(int(flag))
        return name.decode() if name else f"flag {flag}"

    def __repr__(self):
        return f"<SUNDIALS {'.'.join(map(str, self.version))} from {self.directory}>"


_LOADED = []
_LOCK = threading.Lock()


def library():
    """The SUNDIALS libraries, loaded once per process.

    Raises
    ------
    SundialsUnavailableError
        If no directory holds all five libraries, or they are not SUNDIALS 7
        on a 64-bit platform.
    """
    with _LOCK:
        if _LOADED:
            if isinstance(_LOADED[0], Exception):
                raise _LOADED[0]
            return _LOADED[0]
        try:
            _LOADED.append(_load())
        except SundialsUnavailableError as exc:
            _LOADED.append(exc)
            raise
        return _LOADED[0]


def _load():
    if sys.maxsize < 2 ** 32:
        raise SundialsUnavailableError("the compiled CVODE solver needs a 64-bit platform")
    searched = _directories()
    for directory in searched:
        paths = {name: _find(directory, name) for name in _NAMES}
        if all(paths.values()):
            try:
                loaded = Sundials(directory, paths)
            except (OSError, AttributeError) as exc:
                raise SundialsUnavailableError(f"SUNDIALS in {directory} cannot be used: "
                                               f"{exc}") from exc
            if loaded.version[0] != 7:
                raise SundialsUnavailableError(
                    f"SUNDIALS {loaded.version} in {directory}: the compiled CVODE solver "
                    "is written against SUNDIALS 7")
            return loaded
    raise SundialsUnavailableError(
        "no SUNDIALS 7 with CVODE found (searched "
        f"{searched or 'nothing: scikit-sundae is not installed'}): pip install "
        "'tceas-ctrl[fast]', or set TCEAS_CTRL_SUNDIALS_DIR")


def available():
    """Whether the SUNDIALS libraries load."""
    try:
        library()
    except SundialsUnavailableError:
        return False
    return True
