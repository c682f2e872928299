"""The one place that relies on what python-control and SciPy do not promise.

Three kinds of reliance live here and nowhere else:

* SciPy's ``OdeSolver`` step protocol and BDF's ``lu``/``solve_lu``
  attributes, which :data:`SOLVE_IVP_METHODS` extends (the end-of-interval
  fix of :class:`FinishAtBound`, the direct LAPACK calls of
  :class:`DirectLU`); ``tests/test_compat.py`` checks that the installed
  SciPy still has them.
* How python-control lays out an interconnected system:

:mod:`tceas_ctrl.engine` compiles a diagram from the attributes that
:class:`control.InterconnectedSystem` documents (``syslist``,
``connect_map``, ``input_map``, ``output_map``, ``params``) and from each
block's public ``dynamics``/``output`` methods. No private python-control
name is called anywhere in tceas-ctrl. What python-control does not promise
is the meaning of those matrices' layout (subsystem inputs stacked in
``syslist`` order, outputs then inputs in ``output_map``);
:func:`interconnect_layout` reads them and checks their shapes, and
``tests/test_compat.py`` checks their meaning against python-control's own
evaluation, so a python-control release that changes them fails loudly.

* The manager thread of :class:`concurrent.futures.ProcessPoolExecutor`
  (``_executor_manager_thread``), which :func:`join_pool_manager` waits for,
  a bounded time, after an interrupted pool: CPython 3.11's exit handler can
  otherwise write to the wake-up pipe that thread is closing.
"""

from dataclasses import dataclass

import control as ct
import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.sparse

__all__ = []   # private to the package

#: The python-control series this layout was checked against (pyproject pins it).
SUPPORTED_CONTROL = (0, 10)


@dataclass(frozen=True)
class InterconnectLayout:
    """The blocks of a diagram and its connection matrices.

    Attributes
    ----------
    blocks : tuple of control.NonlinearIOSystem
    connect_map : ndarray, shape (sum of block inputs, sum of block outputs)
        Block input ``i`` receives ``connect_map[i] @ y`` from the stacked
        block outputs ``y`` ...
    input_map : ndarray, shape (sum of block inputs, system inputs)
        ... plus ``input_map[i] @ u`` from the system's inputs.
    output_map : ndarray, shape (system outputs, sum of block outputs + inputs)
        System outputs from the stacked block outputs, then block inputs.
    params : dict
        Parameters that python-control passes to every block (merged).
    """

    blocks: tuple
    connect_map: np.ndarray
    input_map: np.ndarray
    output_map: np.ndarray
    params: dict


def interconnect_layout(sys):
    """Read the layout of `sys` (an interconnected system, or one block as a diagram).

    Raises
    ------
    TypeError
        If the installed python-control lays out `sys` differently from what
        this module knows (the message names the attribute).
    """
    if isinstance(sys, ct.InterconnectedSystem):
        blocks = tuple(sys.syslist)
        n_in = sum(b.ninputs for b in blocks)
        n_out = sum(b.noutputs for b in blocks)
        maps = {"connect_map": (n_in, n_out), "input_map": (n_in, sys.ninputs),
                "output_map": (sys.noutputs, n_out + n_in)}
        found = {}
        for attr, shape in maps.items():
            value = getattr(sys, attr, None)
            if not isinstance(value, np.ndarray) or value.shape != shape:
                raise TypeError(
                    f"python-control {ct.__version__}: InterconnectedSystem.{attr} is "
                    f"{type(value).__name__} of shape {getattr(value, 'shape', None)}, expected "
                    f"an array of shape {shape}; tceas-ctrl supports control "
                    f"{'.'.join(map(str, SUPPORTED_CONTROL))}.x")
            found[attr] = np.array(value, dtype=float)
        return InterconnectLayout(blocks, found["connect_map"], found["input_map"],
                                  found["output_map"], dict(sys.params))
    # a lone block: its inputs are the system's, its outputs the system's
    n_in, n_out = sys.ninputs, sys.noutputs
    return InterconnectLayout((sys,), np.zeros((n_in, n_out)), np.eye(n_in),
                              np.hstack([np.eye(n_out), np.zeros((n_out, n_in))]), {})


def block_functions(block, params):
    """``(update, output)`` of a block from its python-control functions.

    They take and return float sequences, as kernels do. They call the
    block's ``updfcn`` and ``outfcn`` (public attributes of
    :class:`control.NonlinearIOSystem`) with `params`, the values
    python-control would pass inside the interconnect (the block's own,
    updated with the diagram's), so both engines evaluate the same, and the
    block itself is not touched. `output` is None when the block has no
    output function (its outputs are its states).
    """
    updfcn, outfcn = block.updfcn, block.outfcn
    update = output = None

    def checked(values, t, what, labels):
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.size != len(labels):    # numpy would broadcast or cut it, far from here
            raise ValueError(f"block {block.name!r}: its {what} function returned "
                             f"{values.size} values at t = {float(t):g} s, for "
                             f"{len(labels)} {'states' if what == 'update' else 'outputs'} "
                             f"({', '.join(labels)})")
        return values.tolist()

    if updfcn is not None:
        def update(t, x, u):
            return checked(updfcn(t, np.asarray(x, dtype=float), np.asarray(u, dtype=float),
                                  params), t, "update", block.state_labels)
    if outfcn is not None:
        def output(t, x, u):
            return checked(outfcn(t, np.asarray(x, dtype=float), np.asarray(u, dtype=float),
                                  params), t, "output", block.output_labels)
    return update, output


class FinishAtBound:
    """Finish a step that lands a few ulps short of ``t_bound``.

    SciPy's step-size logic can end a step at ``t_bound - 1 ulp`` (for
    example when halving the last step); the next step would be shorter than
    the solver's minimum and it reports "Required step size is less than
    spacing between numbers" although it has reached the end. Measured here
    with Radau on a 1 s ARSTC run. Relies on ``OdeSolver.step``, ``status``,
    ``t``, ``t_bound`` and ``direction``.
    """

    def step(self):
        message = super().step()
        if self.status == "running":
            gap = (self.t_bound - self.t) * self.direction
            if 0 < gap <= 8 * np.spacing(abs(self.t_bound)):
                self.t = self.t_bound
                self.status = "finished"
        return message


_GETRF, _GETRS = scipy.linalg.lapack.dgetrf, scipy.linalg.lapack.dgetrs


class DirectLU:
    """BDF's dense LU through LAPACK directly: the same factorization, less overhead.

    SciPy's BDF factors and solves through its attributes ``lu`` and
    ``solve_lu`` (:func:`scipy.linalg.lu_factor` and
    :func:`scipy.linalg.lu_solve`), whose argument checks cost more than the
    10x10 solves themselves (measured: a disturbance-free ARSTC run takes
    0.22 s with these, 0.27 s without). These call the same LAPACK routines
    (``dgetrf``, ``dgetrs``), so the numbers are identical.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if scipy.sparse.issparse(self.J) or self.y.dtype != np.float64:
            return

        def lu(A):
            self.nlu += 1
            factor, pivots, info = _GETRF(A, overwrite_a=True)
            if info < 0:
                raise ValueError(f"LAPACK dgetrf: illegal argument {-info}")
            return factor, pivots

        def solve_lu(LU, b):
            x, info = _GETRS(LU[0], LU[1], b, overwrite_b=True)
            if info < 0:
                raise ValueError(f"LAPACK dgetrs: illegal argument {-info}")
            return x

        self.lu, self.solve_lu = lu, solve_lu


#: solve_ivp's methods by name, as :func:`tceas_ctrl.simulate` runs them (``'LSODA'``
#: is passed to solve_ivp by name).
SOLVE_IVP_METHODS = {name: type(name, (FinishAtBound, getattr(scipy.integrate, name)), {})
                     for name in ("RK23", "RK45", "DOP853", "Radau")}
SOLVE_IVP_METHODS["BDF"] = type("BDF", (FinishAtBound, DirectLU, scipy.integrate.BDF), {})


def join_pool_manager(pool, timeout):
    """Wait at most `timeout` s for the manager thread of a shut-down process pool to end.

    After :meth:`~concurrent.futures.Executor.shutdown` with ``wait=False``
    and the workers killed, the thread notices and ends; if it is still
    closing its wake-up pipe when the interpreter exits, CPython 3.11's
    ``concurrent.futures.process._python_exit`` writes to the closed pipe and
    prints "OSError: Bad file descriptor" (seen in CI, about one interrupted
    run in ten under load). A pool without the attribute is left alone.
    """
    thread = getattr(pool, "_executor_manager_thread", None)
    if thread is not None:
        thread.join(timeout)
