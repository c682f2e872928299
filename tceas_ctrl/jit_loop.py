"""The numba engine: a loop program emitted as one machine-code function.

:meth:`CompiledLoop.jitted() <tceas_ctrl.engine.CompiledLoop.jitted>` emits
the loop's :class:`~tceas_ctrl.program.LoopProgram` (the same steps that the
Python back end of :mod:`tceas_ctrl.engine` emits) as Python source that
numba compiles: each block through the compiled form of its own kernel (its
:class:`~tceas_ctrl.blocks.JitForm`), every signal a local variable. This
module reads only the public program. The blocks' numbers are packed into
one float array and unpacked into their named tuples inside the compiled
function, so one compilation serves every parameter value.

Blocks that numba cannot compile but that are functions of time alone (a
user's disturbance callable, say) are evaluated in Python before each call
and passed in; any other block without a compiled form keeps the loop on
the Python engine (:class:`JitUnsupportedError` names it).

The generated module is written to :func:`tceas_ctrl.jit.cache_dir` under a
name that hashes its source, the source of every kernel it compiles and the
fields of the named tuples it rebuilds, and nothing else (no address, no
hash seed, no marshalled bytecode, whose reference flags vary between
processes): a second process finds every module the first wrote, and numba
loads its machine code instead of compiling. A changed kernel gives a new
name, so a stale compilation is never loaded.
"""

import hashlib
import importlib.util
import inspect
import os
import pickletools
import sys
import threading
import warnings

import numpy as np

from . import jit

from .program import OutputCall, StateOutputs, TableRead, UpdateCall

__all__ = ["JitLoop", "JitSampledRun", "JitUnsupportedError", "MAX_JIT_SIGNALS", "NumbaModule",
           "cache_key",
           "packed_blocks", "packed_constants"]


class JitUnsupportedError(ValueError):
    """The diagram has a block that the numba engine cannot compile.

    Attributes
    ----------
    blocks : list of str
        The blocks without a compiled form that are not functions of time alone.
    """

    def __init__(self, blocks, loop_name, too_large=()):
        self.blocks = list(blocks) + list(too_large)
        reasons = []
        if blocks:
            reasons.append(
                f"{list(blocks)} have no compiled form and depend on states or inputs; write "
                "them with tceas_ctrl.blocks.user_block (block.tceas.extra['jit_note'] says why "
                "one of its blocks is not compiled)")
        if too_large:
            reasons.append(
                f"{list(too_large)} have more than {MAX_JIT_SIGNALS} states, inputs or outputs, "
                "which numba passes as tuples: it compiles them slowly or not at all (a delay "
                "line of many samples), and the Python loop is faster")
        super().__init__(
            f"the numba engine cannot compile {self.blocks} of {loop_name!r}: "
            + "; ".join(reasons) + "; use engine='compiled' (the same loop in Python)")


#: A block with more states, inputs or outputs than this stays in Python (see
#: :class:`JitUnsupportedError`): measured, a 500-sample delay line took 58 s to compile.
MAX_JIT_SIGNALS = 128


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


def packed_blocks(program):
    """Indices of the blocks whose numbers are packed into ``P``, in packing order.

    Every block with a compiled form, but those read from a table.
    """
    read = {s.block for s in program.steps if isinstance(s, TableRead)}
    return [b for b, block in enumerate(program.blocks)
            if block.kernel.jit is not None and b not in read]


def packed_constants(program):
    """The numbers of `program`'s blocks packed into one float array: the ``P`` of its code."""
    values = []
    for b in packed_blocks(program):
        _flatten(program.blocks[b].kernel.jit.constants, values)
    return np.array(values, dtype=float)


def _dependencies(func, seen=None):
    """`func` and every function it calls that jit_function compiles with it, transitively."""
    seen = {} if seen is None else seen
    if func in seen:
        return seen
    seen[func] = None
    for name in func.__code__.co_names:
        value = func.__globals__.get(name)
        if jit.compiled_callee(value, func):
            _dependencies(value, seen)
    return seen


_CODE_TEXTS = {}


def _code_text(func):
    """The source of `func`, or (without one) its bytecode and constants, as text.

    Kept per code object: reading a source costs about 1 ms (it tokenizes
    the file), and every simulation hashes the same kernels; an edited and
    reloaded kernel has a new code object.
    """
    code = func.__code__
    text = _CODE_TEXTS.get(code)
    if text is None:
        try:
            text = inspect.getsource(func)
        except (OSError, TypeError):
            text = f"{code.co_code.hex()} {code.co_consts!r} {code.co_names!r}"
        _CODE_TEXTS[code] = text
    return text


def _fingerprint(functions):
    """Hash of the code of `functions` and of every tceas-ctrl function they call."""
    seen = {}
    for func in functions:
        _dependencies(func, seen)
    digest = hashlib.sha256()
    for func in sorted(seen, key=lambda f: (f.__module__, f.__qualname__)):
        digest.update(f"{func.__module__}.{func.__qualname__}\n{_code_text(func)}".encode())
    return digest.hexdigest()


def cache_key(source, functions, classes=()):
    """The cache name of a generated module: a function of its code alone.

    Parameters
    ----------
    source : str
        The emitted module.
    functions : iterable of function
        The kernels it compiles (their code and their callees' is hashed).
    classes : iterable of type
        The named tuples it rebuilds (their fields' order is hashed).

    Returns
    -------
    str
        24 hex digits; the same in every process for the same code.
    """
    import numba
    digest = hashlib.sha256(source.encode())
    digest.update(_fingerprint(functions).encode())
    for cls in classes:
        digest.update(f"{cls.__module__}.{cls.__qualname__}{cls._fields}".encode())
    digest.update(f"format 2 numba {numba.__version__} numpy {np.__version__}".encode())
    return digest.hexdigest()[:24]


_modules = {}
_modules_lock = threading.Lock()


def _damaged(path, why):
    warnings.warn(f"the machine-code cache in {os.path.dirname(path)} held a damaged entry "
                  f"({os.path.basename(path)}: {why}): discarded, and rebuilt",
                  RuntimeWarning, stacklevel=3)
    try:
        os.remove(path)
    except FileNotFoundError:
        pass


def _pickle_ok(data):
    """Whether `data` is one whole pickle stream (its opcodes walked, nothing built)."""
    try:
        for _ in pickletools.genops(data):
            pass
        return True
    except Exception:        # any malformed stream: a bad opcode, a truncation
        return False


def check_cache_entry(directory, stem):
    """Discard the damaged files of the cached module `stem` in `directory`, with a warning.

    The generated module itself is checked by :func:`_load` against its source;
    here numba's own files of it (``__pycache__/<stem>.*.nbi`` index and
    ``.nbc`` data, two pickles and one): a file that is not whole is removed
    with its function's other files, so numba compiles that function again
    instead of failing with an ``UnpicklingError``. Walking the pickles'
    opcodes costs about 4 ms for a loop's files.

    Returns
    -------
    list of str
        The files removed.
    """
    pycache = os.path.join(directory, "__pycache__")
    try:
        names = sorted(n for n in os.listdir(pycache) if n.startswith(stem + "."))
    except FileNotFoundError:
        return []
    bad = set()
    for name in names:
        path = os.path.join(pycache, name)
        try:
            with open(path, "rb") as handle:
                data = handle.read()
        except OSError:
            continue
        if name.endswith(".nbi"):
            # the index: a pickled version stamp, then the pickled overloads
            try:
                first = pickletools.genops(data)
                end = next(pos for op, _, pos in first if op.name == "STOP")
                whole = _pickle_ok(data[end + 1:])
            except Exception:
                whole = False
        elif name.endswith(".nbc"):
            whole = _pickle_ok(data)
        else:
            continue
        if not whole:
            bad.add(name.split(".py", 1)[0])       # '<stem>.<function>-<line>'
    removed = []
    for function in sorted(bad):
        for name in names:
            if name.startswith(function + ".py"):
                _damaged(os.path.join(pycache, name), "not a whole pickle")
                removed.append(name)
    return removed


def _load(source, functions, classes=()):
    """Import the generated `source` from the cache directory (once per process).

    A cached module that differs from `source`, or numba files of it that are
    not whole (:func:`check_cache_entry`), are discarded with a
    ``RuntimeWarning`` that names the cache directory, and rebuilt.
    """
    key = cache_key(source, functions, classes)
    with _modules_lock:
        if key in _modules:
            return _modules[key]
        path = os.path.join(jit.cache_dir(), f"tceas_loop_{key}.py")
        if os.path.exists(path):
            try:
                with open(path, encoding="utf-8") as handle:
                    same = handle.read() == source
            except (OSError, UnicodeDecodeError):
                same = False
            if not same:
                _damaged(path, "not the module its name stands for")
        check_cache_entry(jit.cache_dir(), f"tceas_loop_{key}")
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


def _uncompilable(program, tabulated):
    """Blocks of `program` that need a compiled form and have none.

    Blocks in `tabulated` (functions of time alone, evaluated outside) do
    not need one; nor does a block without states whose outputs are its states.
    """
    return [block.name for b, block in enumerate(program.blocks)
            if b not in tabulated and block.kernel.jit is None
            and (block.states or (block.outputs and block.kernel.output is not None))]


def _too_large(program):
    """Blocks of `program` whose signals numba's tuples do not take well."""
    return [block.name for block in program.blocks
            if max(len(block.states), len(block.inputs), len(block.outputs))
            > MAX_JIT_SIGNALS]


def _check_compilable(programs, tabulated, name):
    missing = [n for p, t in zip(programs, tabulated) for n in _uncompilable(p, t)]
    large = [n for p in programs for n in _too_large(p) if n not in missing]
    if missing or large:
        raise JitUnsupportedError(missing, name, large)


def _states(block):
    if not block.states:
        return "()"
    return "(" + "".join(f"x[{i}], " for i in block.states) + ")"


def _target(ys):
    return ", ".join(ys) + ("," if len(ys) == 1 else "")


def _assign(ys, values):
    return f"    {_target(ys)} = " + ", ".join(values) + ("," if len(values) == 1 else "")


class NumbaModule:
    """Source of a generated module: loop programs emitted for numba, sharing their imports."""

    def __init__(self, what):
        self.what = what
        self.imports, self.classes, self.functions, self.bodies = {}, {}, [], []
        self.helpers = {}
        self.cache_size = 1

    def _kernel(self, func):
        if func not in self.imports:
            self.imports[func] = f"_f{len(self.imports)}"
            self.functions.append(func)
        return self.imports[func]

    def _call(self, program, b, inputs):
        block = program.blocks[b]
        kernel = block.kernel.jit.update if inputs is None else block.kernel.jit.output
        inputs = program.block_inputs(block) if inputs is None else inputs
        return f"{self._kernel(kernel)}(t, {_states(block)}, {inputs}, k{b}, xp)"

    def _once_per_time(self, program, timed):
        """Lines that compute the blocks `timed` once per time, kept in ``cache``."""
        body, slots, n = ["    # blocks of time alone: computed once per time",
                          "    if t != cache[0]:"], {}, 1
        for b in timed:
            slots[b] = range(n, n + len(program.blocks[b].outputs))
            n += len(slots[b])
        for b in timed:
            ys = [f"y{k}" for k in program.blocks[b].outputs]
            body.append(f"        {_target(ys)} = {self._call(program, b, '()')}")
            body += [f"        cache[{i}] = {y}" for i, y in zip(slots[b], ys)]
        body += ["        cache[0] = t", "    else:"]
        for b in timed:
            ys = [f"y{k}" for k in program.blocks[b].outputs]
            body.append("    " + _assign(ys, [f"cache[{i}]" for i in slots[b]]))
        self.cache_size = n
        return body

    def _step(self, program, step):
        block = program.blocks[step.block]
        ys = [f"y{k}" for k in block.outputs]
        if isinstance(step, TableRead):
            return _assign(ys, [f"s[{step.column + j}]" for j in range(len(ys))])
        if isinstance(step, StateOutputs):
            return _assign(ys, [f"x[{block.states.start + j}]" for j in range(len(ys))])
        inputs = program.block_inputs(block) if block.feedthrough else (
            "(" + "0.0, " * len(block.inputs) + ")")
        return f"    {_target(ys)} = {self._call(program, step.block, inputs)}"

    def _unpack(self, program, only=None):
        """``(P's values, lines that rebuild the blocks' numbers k<b> from P)``.

        `only`: the blocks whose numbers the function reads (default: all).
        """
        values, unpack = [], []
        for b in packed_blocks(program):
            block = program.blocks[b]
            node = _flatten(block.kernel.jit.constants, values)
            if only is None or b in only:
                unpack.append(f"    k{b} = {_rebuild(node, self.classes)}       # {block.name!r}")
        return values, unpack

    def add_function(self, program, name, outputs=False, cached=False):
        """Add ``name(t, x, u, s, P)`` evaluating `program`; return its constants.

        :class:`~tceas_ctrl.program.TableRead` steps read from ``s``. The
        function returns the state derivatives (the next state, for a
        discrete-time program) as an array, and with `outputs` also the
        diagram's outputs: ``(next, y)``. With `cached` it takes a seventh
        argument ``cache``, an array that keeps the outputs of the blocks of
        time alone at the last ``t`` (``cache[0]``): implicit solvers
        evaluate several times at one time (Newton iterations,
        finite-difference Jacobians), and a road's harmonic sum is most of a
        right-hand side.
        """
        timed = [s.block for s in program.steps if cached and isinstance(s, OutputCall)
                 and program.blocks[s.block].of_time_alone]
        body = ["    xp = SCALAR"] + (self._once_per_time(program, timed) if timed else [])
        parts = []
        for step in program.steps:
            block = program.blocks[step.block]
            if isinstance(step, UpdateCall):
                body.append(f"    # {block.name!r}: "
                            + ("next state" if program.discrete else "state derivatives"))
                body.append(f"    d{step.block} = {self._call(program, step.block, None)}")
                parts += [f"d{step.block}[{j}]" for j in range(len(block.states))]
            elif step.block not in timed:
                body.append(f"    # {block.name!r}: outputs"
                            + ("" if block.feedthrough else " (no feedthrough)"))
                body.append(self._step(program, step))
        body.append(f"    out = np.empty({len(parts)})")
        body += [f"    out[{i}] = {part}" for i, part in enumerate(parts)]
        if outputs:
            body.append(f"    y = np.empty({len(program.outputs)})")
            body += [f"    y[{j}] = {program.output_expression(j)}"
                     for j in range(len(program.outputs))]
        body.append("    return out, y" if outputs else "    return out")
        values, unpack = self._unpack(program)
        arguments = "t, x, u, s, P, cache" if cached else "t, x, u, s, P"
        self.bodies.append(["", "", "@numba.njit(cache=True)", f"def {name}({arguments}):"]
                           + unpack + body)
        return values

    def add_outputs(self, program, name):
        """Add ``name(T, X, u, S, P, Y)``: the diagram's outputs at the times `T`, into `Y`.

        `X` has shape ``(len(T), nstates)``, `S` (the table of the
        :class:`~tceas_ctrl.program.TableRead` steps) ``(len(T), columns)``
        (a row per time, so that each is contiguous), `Y` ``(noutputs,
        len(T))``; the inputs `u` are constant. The blocks' outputs are
        evaluated as :meth:`add_function` evaluates them (their state
        derivatives are not). Returns the numbers ``P`` it reads.
        """
        values, unpack = self._unpack(program)
        body = ["    xp = SCALAR", "    for i in range(T.size):", "        t = T[i]",
                "        x = X[i]", "        s = S[i]"]
        for step in program.steps:
            if not isinstance(step, UpdateCall):
                body.append("    " + self._step(program, step))
        body += [f"        Y[{j}, i] = {program.output_expression(j)}"
                 for j in range(len(program.outputs))]
        self.bodies.append(["", "", "@numba.njit(cache=True)",
                            f"def {name}(T, X, u, S, P, Y):"] + unpack + body + ["    return Y"])
        return values

    def add_jacobian(self, program, name, lines):
        """Add ``name(t, x, u, s, P, cache, J)``: the blocks of time alone, then `lines`.

        `lines` (from :meth:`tceas_ctrl.symbolic.LoopJacobian.source`) read
        ``t, x, u, P`` and those outputs ``y<k>``, and write ``J``. The
        blocks of time alone are computed as the right-hand side of
        :meth:`add_function` computes them, through the same ``cache``
        (a Jacobian is asked for at a time the solver has just evaluated).
        """
        timed = [s.block for s in program.steps if isinstance(s, OutputCall)
                 and program.blocks[s.block].of_time_alone]
        _, unpack = self._unpack(program, set(timed))
        body = ["    xp = SCALAR"] + (self._once_per_time(program, timed) if timed else [])
        body += [self._step(program, s) for s in program.steps
                 if isinstance(s, TableRead)]
        self.bodies.append(["", "", "@numba.njit(cache=True)",
                            f"def {name}(t, x, u, s, P, cache, J):"] + unpack + body
                           + list(lines) + ["    return 0"])

    def add_helpers(self, helpers):
        """Compile the tceas-ctrl functions `helpers` (``{name: function}``) under their names."""
        for name, func in helpers.items():
            if name not in self.helpers:
                self.helpers[name] = func
                self.functions.append(func)

    def add_source(self, lines):
        """Add source lines (a function using the generated ones)."""
        self.bodies.append(["", ""] + list(lines))

    def source(self):
        head = [f"# generated by tceas_ctrl.jit_loop for {self.what}",
                "import math", "import numba", "import numpy as np",
                "from tceas_ctrl.backend import SCALAR",
                "from tceas_ctrl.jit import jit_function", ""]
        for func, alias in self.imports.items():
            head.append(f"from {func.__module__} import {func.__qualname__} as _py{alias}")
            head.append(f"{alias} = jit_function(_py{alias})")
        for cls, alias in self.classes.items():
            head.append(f"from {cls.__module__} import {cls.__qualname__} as {alias}")
        for name, func in self.helpers.items():
            head.append(f"from {func.__module__} import {func.__qualname__} as _py_{name}")
            head.append(f"{name} = jit_function(_py_{name})")
        return "\n".join(head + [line for body in self.bodies for line in body]) + "\n"

    def load(self):
        """Import the module from the cache directory (written there once)."""
        return _load(self.source(), self.functions, tuple(self.classes))


def _time_alone_in_python(program):
    """Blocks of time alone without a compiled form: evaluated in Python, passed in ``s``."""
    return tuple(b for b in program.of_time_alone if program.blocks[b].kernel.jit is None)


class JitLoop:
    """A continuous-time :class:`~tceas_ctrl.program.LoopProgram` compiled by numba.

    Made by :meth:`CompiledLoop.jitted() <tceas_ctrl.engine.CompiledLoop.jitted>`.
    Stateless between calls, so one object may serve several threads.

    Attributes
    ----------
    program : LoopProgram
        What it compiled.
    source : str
        The generated module that numba compiles.
    python_sources : tuple of str
        Blocks of time alone that have no compiled form, evaluated in Python
        before each call.
    constants : ndarray
        Every block's numbers, packed (the ``P`` of the generated function).
    dispatcher : numba dispatcher
        The generated ``rhs(t, x, u, s, P, cache)``.
    """

    def __init__(self, program):
        _require_numba()
        if program.discrete:
            raise ValueError(f"{program.name!r} is discrete-time: the numba engine compiles "
                             "continuous-time loops")
        self.program = program
        in_python = _time_alone_in_python(program)
        _check_compilable([program], [in_python], program.name)
        self.python_sources = tuple(program.blocks[b].name for b in in_python)
        # the block order only, not the loop's name: loops of one structure share a module
        module = NumbaModule(f"a loop {' -> '.join(program.order)}")
        self.constants = np.array(module.add_function(
            program.tabulated(set(in_python)), "rhs", cached=True), dtype=float)
        self._cache_size = module.cache_size
        # the outputs on a grid: the blocks of time alone that have a vectorized form
        # tabulated in one pass (a road's harmonic sum: 20 ms for 10 001 times, against
        # 5 us per time in the loop), the rest in machine code
        self._tabulated = tuple(b for b in program.of_time_alone
                                if program.blocks[b].kernel.output_many is not None)
        grid = program.tabulated(set(self._tabulated))
        self._grid_constants = None if in_python else np.array(
            module.add_outputs(grid, "outputs"), dtype=float)
        self._grid_order = tuple(s.block for s in grid.steps if isinstance(s, TableRead))
        self.source = module.source()
        generated = module.load()
        self.dispatcher = generated.rhs
        self._outputs_on_grid = None if in_python else generated.outputs
        self._outputs = [program.blocks[b].kernel.output for b in in_python]

    def _source_values(self, t):
        values = []
        for output in self._outputs:
            values.extend(output(t, (), ()))
        return np.array(values, dtype=float)

    def outputs(self, t, X, u=None):
        """The diagram's outputs along a trajectory, shape (noutputs, len(t)), in machine code.

        Constant inputs `u`. None if a block of time alone is evaluated in
        Python (then :meth:`CompiledLoop.outputs
        <tceas_ctrl.engine.CompiledLoop.outputs>` does it, vectorized).
        """
        if self._outputs_on_grid is None:
            return None
        n = len(self.program.input_labels)
        inputs = np.zeros(n) if u is None else np.asarray(u, dtype=float).reshape(n)
        t = np.ascontiguousarray(t, dtype=float)
        rows = [np.broadcast_to(np.asarray(row, dtype=float), t.shape)   # a constant, too
                for b in self._grid_order
                for row in self.program.blocks[b].kernel.output_many(t, (), ())]
        S = np.array(rows).T.copy() if rows else np.zeros((t.size, 0))
        Y = np.empty((len(self.program.outputs), t.size))
        return self._outputs_on_grid(t, np.ascontiguousarray(np.asarray(X, dtype=float).T),
                                     inputs, S, self._grid_constants, Y)

    def function(self, u=None):
        """``f(t, x)``: the compiled right-hand side with constant inputs `u`, for a solver."""
        rhs, P = self.dispatcher, self.constants
        n = len(self.program.input_labels)
        inputs = np.zeros(n) if u is None else np.asarray(u, dtype=float).reshape(n)
        # this function's own cache of the blocks of time alone (so one per run and thread)
        cache = np.full(self._cache_size, np.nan)
        if not self._outputs:
            return lambda t, x: rhs(t, x, inputs, _EMPTY, P, cache)
        sources = self._source_values
        return lambda t, x: rhs(t, x, inputs, sources(t), P, cache)

    def __repr__(self):
        return f"<JitLoop {self.program.name!r}: {' -> '.join(self.program.order)}>"


_EMPTY = np.zeros(0)


def _sampled_run_source(tableau):
    """The fixed-step sample loop, its Runge-Kutta step emitted from `tableau`.

    The same arithmetic, in the same order, as the Python loop of
    :mod:`tceas_ctrl.evaluators` (a test compares them bit for bit).
    ``progress[0]`` and ``XD`` keep the sample under way and its digital
    state, so that a failure can be explained from there.
    """
    names = list(tableau.scaled(1.0))
    points = tableau.points
    stage = tableau.stage_source(
        "array", "crhs({t}, {x}, uc, tab_c[i + {s}], Pc)", t="tj", indent=" " * 12)
    return [
        "@numba.njit(cache=True)",
        "def run(xc, xd, t0, Ts, h, substeps, C, tab_c, tab_d, Pc, Pd, plant_index, iu, "
        "angles, bound, X, R, XD, progress):",
        "    " + ", ".join(names) + ", = " + ", ".join(f"C[{i}]" for i in range(len(names))),
        "    n = R.shape[0]", "    ud = np.empty(plant_index.size)", "    uc = np.empty(2)",
        "    X[0] = xc",
        "    for k in range(n):",
        "        progress[0] = k", "        XD[:] = xd", "        t = t0 + k * Ts",
        "        for i in range(plant_index.size):", "            ud[i] = xc[plant_index[i]]",
        "        xd_next, yd = dstep(t, xd, ud, tab_d[k], Pd)", "        R[k] = yd",
        "        uc[0] = yd[iu[0]]", "        uc[1] = yd[iu[1]]", "        x = xc",
        "        for j in range(substeps):",
        f"            i = (k * substeps + j) * {points}", "            tj = t + j * h",
        *stage,
        "        xc, xd = x, xd_next", "        X[k + 1] = xc",
        "        for a in range(angles.size):", "            value = xc[angles[a]]",
        "            if value != value:", "                return 1, k, a",
        "            if not -bound < value < bound:", "                return 2, k, a",
        "    return 0, n, 0"]


class JitSampledRun:
    """The sample loop of :func:`tceas_ctrl.simulate_sampled`, compiled by numba.

    The digital program's step, the continuous program's right-hand side
    (every block of time alone read from a table, as the Python loop does)
    and the fixed-step integration across each period (its stages emitted
    from a :class:`~tceas_ctrl.tableaux.Tableau`), in one machine-code
    function.
    """

    def __init__(self, continuous, digital, tableau):
        _require_numba()
        c_table, d_table = set(continuous.of_time_alone), set(digital.of_time_alone)
        _check_compilable([continuous, digital], [c_table, d_table], continuous.name)
        module = NumbaModule(f"a sampled loop {' -> '.join(continuous.order)} + "
                             f"{' -> '.join(digital.order)} ({tableau.name})")
        self.continuous_constants = np.array(
            module.add_function(continuous.tabulated(c_table), "crhs"), dtype=float)
        self.digital_constants = np.array(
            module.add_function(digital.tabulated(d_table), "dstep", outputs=True),
            dtype=float)
        module.add_source(_sampled_run_source(tableau))
        self.tableau = tableau
        self.source = module.source()
        self._run = module.load().run

    def run(self, schedule, xc0, xd0, progress):
        """Integrate the samples of `schedule`; return ``(X, R, status, k, angle)``.

        `X` holds the continuous state at every sample (and the end), `R`
        the digital outputs at every sample. ``status`` is 0 (finished), 1
        (angle ``angles[angle]`` not finite after sample `k`) or 2 (it left
        ``+-bound``). `progress` is an object whose attributes ``k``, ``X``
        and ``xd`` say, after a failure, the sample under way, the states
        reached and its digital state.
        """
        n, d = schedule.n_samples, np.ascontiguousarray(xd0, dtype=float)
        X, R = np.empty((n + 1, len(xc0))), np.empty((n, schedule.n_digital_outputs))
        progress.X, progress.xd, progress.k = X, np.empty(d.size), np.zeros(1, dtype=np.int64)
        coefficients = np.array(list(self.tableau.scaled(schedule.h).values()))
        status, k, a = self._run(
            np.ascontiguousarray(xc0, dtype=float), d, float(schedule.t0), float(schedule.Ts),
            float(schedule.h), int(schedule.substeps), coefficients,
            np.ascontiguousarray(schedule.table_c.T), np.ascontiguousarray(schedule.table_d.T),
            self.continuous_constants, self.digital_constants,
            np.asarray(schedule.plant_index, dtype=np.int64),
            np.asarray(schedule.iu, dtype=np.int64), np.asarray(schedule.angles, dtype=np.int64),
            float(schedule.bound), X, R, progress.xd, progress.k)
        return X[:k + 2] if status else X, R, int(status), int(k), int(a)
