"""The numba engine: a compiled loop's right-hand side as one machine-code function.

:meth:`CompiledLoop.jitted() <tceas_ctrl.engine.CompiledLoop.jitted>` turns
the signal-ordered evaluation of :mod:`tceas_ctrl.engine` into Python source
that numba compiles: the same blocks in the same order, each through the
compiled form of its own kernel (its :class:`~tceas_ctrl.blocks.JitForm`),
every signal a local variable. The blocks' numbers are packed into one float
array and unpacked into their named tuples inside the compiled function, so
one compilation serves every parameter value.

Blocks that numba cannot compile but that are functions of time alone (a
user's disturbance callable, say) are evaluated in Python before each call
and passed in; any other block without a compiled form keeps the loop on
the Python engine (:class:`JitUnsupportedError` names it).

The generated module is written to :func:`tceas_ctrl.jit.cache_dir` under a
name that hashes its source and the bytecode of every kernel it compiles,
and numba caches its machine code there: a second process loads it instead
of compiling (measured in ``benchmarks/bench_rhs.py``). A changed kernel
gives a new name, so a stale compilation is never loaded.
"""

import hashlib
import importlib.util
import marshal
import os
import sys
import threading
import types

import numpy as np

from . import jit

__all__ = ["JitLoop", "JitSampledRun", "JitUnsupportedError", "select"]


class JitUnsupportedError(ValueError):
    """The diagram has a block that the numba engine cannot compile.

    Attributes
    ----------
    blocks : list of str
        The blocks without a compiled form that are not functions of time alone.
    """

    def __init__(self, blocks, loop_name):
        self.blocks = list(blocks)
        super().__init__(
            f"the numba engine cannot compile {self.blocks} of {loop_name!r}: these blocks have "
            "no compiled form (tceas_ctrl.blocks.JitForm) and depend on states or inputs; use "
            "engine='compiled' (the same loop in Python)")


def _flatten(value, out):
    """Append the floats of `value` to `out`; return the expression that rebuilds it from P.

    `value` is a float, a 1-D float array, or a (named) tuple of such.
    Returns ``(expression template, classes)``: the template holds ``{P}``
    slots filled by :func:`_rebuild`.
    """
    if isinstance(value, tuple):
        parts = [_flatten(item, out) for item in value]
        if hasattr(type(value), "_fields"):           # a named tuple: rebuild its class
            cls = type(value)
            return ("nt", cls, parts)
        return ("tuple", None, parts)
    if isinstance(value, np.ndarray):
        values = np.asarray(value, dtype=float).reshape(-1)
        start = len(out)
        out.extend(values.tolist())
        return ("array", start, len(out))
    if isinstance(value, (bool, int, float, np.floating, np.integer)):
        out.append(float(value))
        return ("float", len(out) - 1, None)
    raise TypeError(f"constant {value!r} of type {type(value).__name__} cannot be compiled: "
                    "JitForm constants are floats, 1-D float arrays and (named) tuples of them")


def _rebuild(node, classes):
    """Source of the expression that rebuilds a flattened constant from the array ``P``."""
    kind, a, b = node
    if kind == "float":
        return f"P[{a}]"
    if kind == "array":
        return f"P[{a}:{b}]"
    items = [_rebuild(item, classes) for item in b]
    if kind == "tuple":
        return "(" + "".join(f"{item}, " for item in items) + ")"
    if a not in classes:
        classes[a] = f"_T{len(classes)}"
    return f"{classes[a]}(" + ", ".join(items) + ")"


def _dependencies(func, seen=None):
    """`func` and every tceas-ctrl function it calls, transitively (what jit_function compiles)."""
    seen = {} if seen is None else seen
    if func in seen:
        return seen
    seen[func] = None
    for name in func.__code__.co_names:
        value = func.__globals__.get(name)
        if isinstance(value, types.FunctionType) and value.__module__.startswith("tceas_ctrl."):
            _dependencies(value, seen)
    return seen


def _fingerprint(functions):
    """Hash of the bytecode and constants of `functions` and what they call."""
    seen = {}
    for func in functions:
        _dependencies(func, seen)
    digest = hashlib.sha256()
    for func in sorted(seen, key=lambda f: (f.__module__, f.__qualname__)):
        digest.update(f"{func.__module__}.{func.__qualname__}".encode())
        digest.update(marshal.dumps(func.__code__))
    return digest.hexdigest()


_modules = {}
_modules_lock = threading.Lock()


def _load(source, functions, classes=()):
    """Import the generated `source` from the cache directory (once per process).

    Its name hashes the source, the bytecode of `functions` and what they
    call, and the fields of the named-tuple `classes` (whose order the
    compiled code fixes).
    """
    import numba
    digest = hashlib.sha256(source.encode())
    digest.update(_fingerprint(functions).encode())
    for cls in classes:
        digest.update(f"{cls.__module__}.{cls.__qualname__}{cls._fields}".encode())
    digest.update(f"format 1 numba {numba.__version__} numpy {np.__version__}".encode())
    key = digest.hexdigest()[:24]
    with _modules_lock:
        if key in _modules:
            return _modules[key]
        path = os.path.join(jit.cache_dir(), f"tceas_loop_{key}.py")
        if not os.path.exists(path):
            tmp = f"{path}.{os.getpid()}.{threading.get_ident()}.tmp"
            with open(tmp, "w") as handle:
                handle.write(source)
            os.replace(tmp, path)            # atomic: concurrent processes agree
        name = f"tceas_ctrl_jit_loop_{key}"
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        # numba finds a cached function's module by name when it loads it
        sys.modules[name] = module
        spec.loader.exec_module(module)
        _modules[key] = module
        return module


def _require_numba():
    if not jit.available():
        raise jit.JitUnavailableError(
            "numba is not installed (pip install 'tceas-ctrl[fast]') or is disabled by "
            f"{jit.DISABLE_VARIABLE}=1")


def _uncompilable(c, from_python):
    """Blocks of the CompiledLoop `c` that need a compiled form and have none.

    Blocks in `from_python` (functions of time alone) are evaluated outside
    and do not need one; nor does a block without states whose outputs are
    its states.
    """
    return [block.name for b, block in enumerate(c._blocks)
            if b not in from_python and block.kernel.jit is None
            and (block.states or (block.outputs and block.kernel.output is not None))]


def select(engine, make):
    """The numba form ``make()`` for `engine` ``'numba'`` (or raise), ``'auto'`` (or None).

    ``'compiled'`` gives None: the caller runs its Python form. Under
    ``'auto'`` a missing numba, or a block without a compiled form, gives
    None as well; under ``'numba'`` they raise :class:`JitUnavailableError`
    or :class:`JitUnsupportedError`.
    """
    if engine == "compiled" or (engine == "auto" and not jit.available()):
        return None
    try:
        return make()
    except (jit.JitUnavailableError, JitUnsupportedError):
        if engine == "numba":
            raise
        return None


def _states(block):
    if not block.states:
        return "()"
    return "(" + "".join(f"x[{i}], " for i in block.states) + ")"


def _target(ys):
    return ", ".join(ys) + ("," if len(ys) == 1 else "")


def _assign(ys, values):
    return f"    {_target(ys)} = " + ", ".join(values) + ("," if len(values) == 1 else "")


class _Module:
    """Source of a generated module: compiled functions of loops, sharing their imports."""

    def __init__(self, what):
        self.what = what
        self.imports, self.classes, self.functions, self.bodies = {}, {}, [], []
        self.cache_size = 1

    def _function(self, func):
        if func not in self.imports:
            self.imports[func] = f"_f{len(self.imports)}"
            self.functions.append(func)
        return self.imports[func]

    def add_function(self, c, name, from_table, outputs=False, cached=False):
        """Add ``name(t, x, u, s, P)`` evaluating the CompiledLoop `c`; return its constants.

        Blocks in `from_table` read their outputs from ``s``, in the order of
        ``c``'s evaluation. The function returns the state derivatives (the
        next state, for a discrete-time loop) as an array, and with `outputs`
        also the loop's outputs: ``(next, y)``. With `cached` it takes a
        seventh argument ``cache``, an array that keeps the outputs of the
        compiled blocks of time alone at the last ``t`` (``cache[0]``):
        implicit solvers evaluate several times at one time (Newton
        iterations, finite-difference Jacobians), and a road's harmonic sum
        is most of a right-hand side.
        """
        blocks = c._blocks
        values, body, column = [], ["    xp = SCALAR"], 0
        timed = [b for b in c._order if cached and b in c._sources and b not in from_table]
        if timed:
            slots, n = {}, 1
            for b in timed:
                slots[b] = range(n, n + len(blocks[b].outputs))
                n += len(blocks[b].outputs)
            self.cache_size = n
            body.append("    # blocks of time alone: computed once per time")
            body.append("    if t != cache[0]:")
            for b in timed:
                ys = [f"y{k}" for k in blocks[b].outputs]
                body.append(f"        {_target(ys)} = {self._function(blocks[b].kernel.jit.output)}"
                            f"(t, (), (), k{b}, xp)")
                body += [f"        cache[{i}] = {y}" for i, y in zip(slots[b], ys)]
            body.append("        cache[0] = t")
            body.append("    else:")
            for b in timed:
                ys = [f"y{k}" for k in blocks[b].outputs]
                body.append("    " + _assign(ys, [f"cache[{i}]" for i in slots[b]]))
        for b in c._order:
            block = blocks[b]
            if b in timed:
                continue
            body.append(f"    # {block.name!r}: outputs"
                        + ("" if block.feedthrough else " (no feedthrough)"))
            ys = [f"y{k}" for k in block.outputs]
            if not ys:
                continue
            if b in from_table:
                body.append(_assign(ys, [f"s[{column + j}]" for j in range(len(ys))]))
                column += len(ys)
            elif block.kernel.output is None:            # outputs are the first states
                body.append(_assign(ys, [f"x[{block.states.start + j}]"
                                         for j in range(len(ys))]))
            else:
                inputs = c._inputs_tuple(block) if block.feedthrough else (
                    "(" + "0.0, " * len(block.inputs) + ")")
                body.append(f"    {_target(ys)} = "
                            f"{self._function(block.kernel.jit.output)}(t, {_states(block)}, "
                            f"{inputs}, k{b}, xp)")
        parts = []
        for b, block in enumerate(blocks):
            if not block.states:
                continue
            body.append(f"    # {block.name!r}: " + ("next state" if c.discrete
                                                      else "state derivatives"))
            body.append(f"    d{b} = {self._function(block.kernel.jit.update)}(t, "
                        f"{_states(block)}, {c._inputs_tuple(block)}, k{b}, xp)")
            parts += [f"d{b}[{j}]" for j in range(len(block.states))]
        body.append(f"    out = np.empty({len(parts)})")
        body += [f"    out[{i}] = {part}" for i, part in enumerate(parts)]
        if outputs:
            body.append(f"    y = np.empty({c.noutputs})")
            body += [f"    y[{j}] = {c._output_expression(j)}" for j in range(c.noutputs)]
            body.append("    return out, y")
        else:
            body.append("    return out")
        unpack = []
        for b, block in enumerate(blocks):
            if block.kernel.jit is None or b in from_table:
                continue
            node = _flatten(block.kernel.jit.constants, values)
            unpack.append(f"    k{b} = {_rebuild(node, self.classes)}       # {block.name!r}")
        arguments = "t, x, u, s, P, cache" if cached else "t, x, u, s, P"
        self.bodies.append(["", "", "@numba.njit(cache=True)", f"def {name}({arguments}):"]
                           + unpack + body)
        return values

    def add_source(self, text):
        """Add hand-written source (a function using the generated ones)."""
        self.bodies.append(["", ""] + text.strip("\n").splitlines())

    def source(self):
        head = [f"# generated by tceas_ctrl.jit_loop for {self.what}",
                "import numba", "import numpy as np", "from tceas_ctrl.backend import SCALAR",
                "from tceas_ctrl.jit import jit_function", ""]
        for func, alias in self.imports.items():
            head.append(f"from {func.__module__} import {func.__qualname__} as _py{alias}")
            head.append(f"{alias} = jit_function(_py{alias})")
        for cls, alias in self.classes.items():
            head.append(f"from {cls.__module__} import {cls.__qualname__} as {alias}")
        return "\n".join(head + [line for body in self.bodies for line in body]) + "\n"


class JitLoop:
    """A continuous-time :class:`~tceas_ctrl.engine.CompiledLoop` compiled by numba.

    Made by :meth:`CompiledLoop.jitted() <tceas_ctrl.engine.CompiledLoop.jitted>`.
    Stateless between calls, so one object may serve several threads.

    Attributes
    ----------
    compiled : CompiledLoop
        The Python form of the same loop (outputs, diagnosis, error messages).
    source : str
        The generated module that numba compiles.
    python_sources : tuple of str
        Blocks of time alone that have no compiled form, evaluated in Python
        before each call.
    constants : ndarray
        Every block's numbers, packed (the ``P`` of the generated function).
    """

    def __init__(self, compiled):
        _require_numba()
        if compiled.discrete:
            raise ValueError(f"{compiled.name!r} is discrete-time: the numba engine compiles "
                             "continuous-time loops")
        self.compiled = compiled
        blocks = compiled._blocks
        self._python_sources = [b for b in compiled._order if b in compiled._sources
                                and blocks[b].kernel.jit is None]
        missing = _uncompilable(compiled, self._python_sources)
        if missing:
            raise JitUnsupportedError(missing, compiled.name)
        self.python_sources = tuple(blocks[b].name for b in self._python_sources)
        self.source, functions, constants = self._generate()
        self.constants = np.array(constants, dtype=float)
        module = _load(self.source, functions, self._classes)
        self._rhs = module.rhs
        self._outputs = [blocks[b].kernel.output for b in self._python_sources]
        self._n_source_outputs = sum(len(blocks[b].outputs) for b in self._python_sources)

    # --- generation --------------------------------------------------------------------

    def _generate(self):
        # the block order only, not the loop's name: loops of one structure share a module
        module = _Module(f"a loop {' -> '.join(self.compiled.order)}")
        values = module.add_function(self.compiled, "rhs", set(self._python_sources),
                                     cached=True)
        self._classes = tuple(module.classes)
        self._cache_size = module.cache_size
        return module.source(), module.functions, values

    # --- evaluation --------------------------------------------------------------------

    def _source_values(self, t):
        if not self._outputs:
            return _EMPTY
        values = []
        for output in self._outputs:
            values.extend(output(t, (), ()))
        return np.array(values, dtype=float)

    def function(self, u=None):
        """``f(t, x)``: the compiled right-hand side with constant inputs `u`, for a solver.

        A failure inside compiled code is evaluated again by the Python
        engine at the same ``(t, x)``, so the error has its message.
        """
        rhs, P = self._rhs, self.constants
        inputs = np.asarray(self.compiled._inputs(u), dtype=float)
        # this function's own cache of the blocks of time alone (so one per run and thread)
        cache = np.full(self._cache_size, np.nan)
        python = self.compiled.function(u)
        sources = self._source_values
        if not self._outputs:
            def f(t, x):
                try:
                    return rhs(t, x, inputs, _EMPTY, P, cache)
                except Exception:
                    python(t, np.asarray(x, dtype=float))    # raises with the Python message
                    raise
            return f

        def f(t, x):
            try:
                return rhs(t, x, inputs, sources(t), P, cache)
            except Exception:
                python(t, np.asarray(x, dtype=float))    # raises with the Python message
                raise
        return f

    def rhs(self, t, x, u=None):
        """State derivative at ``(t, x)`` with inputs `u` (zero if omitted), shape (nstates,)."""
        x = np.ascontiguousarray(x, dtype=float).reshape(-1)
        if x.size != self.compiled.nstates:
            raise ValueError(f"x has {x.size} values: {self.compiled.name!r} has "
                             f"{self.compiled.nstates} states")
        return self.function(u)(float(t), x)

    def __repr__(self):
        return f"<JitLoop {self.compiled.name!r}: {' -> '.join(self.compiled.order)}>"


_EMPTY = np.zeros(0)


#: The fixed-step loop of :func:`tceas_ctrl.simulate_sampled`, compiled: the same
#: arithmetic as :func:`tceas_ctrl.hybrid._stepper`, in the same order, so both engines
#: give the same numbers (a test compares them bit for bit).
_SAMPLED_RUN = '''
@numba.njit(cache=True)
def run(xc, xd, t0, Ts, h, substeps, rk4, tab_c, tab_d, Pc, Pd, plant_index, iu, angles,
        bound, X, R):
    n = R.shape[0]
    stages = 2 * substeps
    half = 0.5 * h
    sixth = h / 6.0
    ud = np.empty(plant_index.size)
    uc = np.empty(2)
    X[0] = xc
    for k in range(n):
        t = t0 + k * Ts
        for i in range(plant_index.size):
            ud[i] = xc[plant_index[i]]
        xd_next, yd = dstep(t, xd, ud, tab_d[k], Pd)
        R[k] = yd
        uc[0] = yd[iu[0]]
        uc[1] = yd[iu[1]]
        x = xc
        for j in range(substeps):
            i = k * stages + 2 * j
            tj = t + j * h
            k1 = crhs(tj, x, uc, tab_c[i], Pc)
            if rk4:
                k2 = crhs(tj + half, x + half * k1, uc, tab_c[i + 1], Pc)
                k3 = crhs(tj + half, x + half * k2, uc, tab_c[i + 1], Pc)
                k4 = crhs(tj + h, x + h * k3, uc, tab_c[i + 2], Pc)
                x = x + sixth * (k1 + 2.0 * (k2 + k3) + k4)
            else:
                k2 = crhs(tj + half, x + half * k1, uc, tab_c[i + 1], Pc)
                x = x + h * k2
        xc, xd = x, xd_next
        X[k + 1] = xc
        for a in range(angles.size):
            value = xc[angles[a]]
            if value != value:
                return 1, k, a
            if not -bound < value < bound:
                return 2, k, a
    return 0, n, 0
'''


class JitSampledRun:
    """The sample loop of :func:`tceas_ctrl.simulate_sampled`, compiled by numba.

    The digital diagram's step, the continuous diagram's right-hand side
    (every block of time alone read from a table, as the Python loop does)
    and the fixed-step integration across each period, in one machine-code
    function.
    """

    def __init__(self, continuous, digital):
        _require_numba()
        missing = (_uncompilable(continuous, continuous._sources)
                   + _uncompilable(digital, digital._sources))
        if missing:
            raise JitUnsupportedError(missing, continuous.name)
        module = _Module(f"a sampled loop {' -> '.join(continuous.order)} + "
                         f"{' -> '.join(digital.order)}")
        self.continuous_constants = np.array(
            module.add_function(continuous, "crhs", set(continuous._sources)), dtype=float)
        self.digital_constants = np.array(
            module.add_function(digital, "dstep", set(digital._sources), outputs=True),
            dtype=float)
        module.add_source(_SAMPLED_RUN)
        self.source = module.source()
        self._run = _load(self.source, module.functions, tuple(module.classes)).run

    def run(self, xc0, xd0, t0, Ts, h, substeps, rk4, table_c, table_d, plant_index, iu,
            angles, bound, n_samples, n_outputs):
        """Integrate `n_samples` periods; return ``(X, R, status, k, angle)``.

        `X` holds the continuous state at every sample (and the end), `R`
        the digital outputs at every sample. ``status`` is 0 (finished), 1
        (angle ``angles[angle]`` not finite after sample `k`) or 2 (it left
        ``+-bound``).
        """
        X = np.empty((n_samples + 1, xc0.size))
        R = np.empty((n_samples, n_outputs))
        status, k, a = self._run(
            np.ascontiguousarray(xc0, dtype=float), np.ascontiguousarray(xd0, dtype=float),
            float(t0), float(Ts), float(h), int(substeps), bool(rk4),
            np.ascontiguousarray(table_c, dtype=float), np.ascontiguousarray(table_d, dtype=float),
            self.continuous_constants, self.digital_constants,
            np.asarray(plant_index, dtype=np.int64), np.asarray(iu, dtype=np.int64),
            np.asarray(angles, dtype=np.int64), float(bound), X, R)
        return X, R, int(status), int(k), int(a)
