"""Running many simulations: a progress bar, a worker pool, and a map over it.

Shared by the reproduction (``tceas-ctrl reproduce``), the digital study
(``tceas-ctrl digital``) and the campaign's local pool (``tceas-ctrl campaign``).
"""

import contextlib
import multiprocessing
import os
import signal
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

__all__ = ["Progress", "worker_pool", "available_cores", "run_many", "imap_unordered",
           "stop_workers", "Interrupted", "terminate_as_interrupt", "check_interrupted"]


def available_cores():
    """Cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class Progress:
    """A one-line text progress bar with the time left, on a stream (stderr by default).

    Parameters
    ----------
    total : int
        Number of steps.
    stream : file, optional
    enabled : bool, optional
        False draws nothing.
    unit : str, optional
        What a step is ("runs").
    """

    #: Whether a bar holds the current line of its stream (the line is not ended yet):
    #: a message printed then goes on a line of its own (:func:`end_line`).
    open_line = False

    def __init__(self, total, stream=None, enabled=True, unit="runs"):
        self.total, self.done, self.start = total, 0, time.perf_counter()
        self.stream, self.enabled, self.unit = stream or sys.stderr, enabled, unit
        self._draw("")

    def step(self, label=""):
        """One step done; `label` says which."""
        self.done += 1
        self._draw(label)

    def finish(self):
        """End the bar's line when it stops before its total (work cut short on purpose)."""
        if self.enabled and self.total and 0 < self.done < self.total:
            self.stream.write("\n")
            self.stream.flush()
            Progress.open_line = False

    def _draw(self, label):
        if not self.enabled or not self.total:
            return
        width = 30
        filled = int(width * self.done / self.total)
        bar = "#" * filled + "-" * (width - filled)
        elapsed = time.perf_counter() - self.start
        left = (f" ~{elapsed / self.done * (self.total - self.done):5.0f} s left"
                if 0 < self.done < self.total else "")
        end = "\n" if self.done == self.total else ""
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} {self.unit} {elapsed:6.1f} s"
                          f"{left}  {label:<32s}{end}")
        self.stream.flush()
        Progress.open_line = not end


def end_line(stream=None):
    """End a progress bar's line, if one holds it, so that a message gets its own line."""
    if Progress.open_line:
        (stream or sys.stderr).write("\n")
        Progress.open_line = False


def _die_with_parent(parent=None):
    """Ask Linux to send SIGTERM to this worker when its parent dies, however it dies.

    SIGKILL or SIGHUP to the command alone would otherwise leave its workers
    running, reparented to PID 1. Elsewhere (no ``prctl``) nothing is done.
    `parent`: the PID the worker was forked from, checked after the request
    (it may have died before); None where workers are not forked from it.
    """
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)        # PR_SET_PDEATHSIG
    except (OSError, AttributeError):                     # pragma: no cover - no prctl
        return
    if parent is not None and os.getppid() != parent:   # it died before the request: go
        os._exit(1)


def _init_worker(parent=None):
    # first of all (a signal may come while the rest runs): Ctrl-C is the parent's to
    # handle, it stops the workers itself; SIGTERM (from the parent's stop_workers, or
    # from Linux when the parent dies) ends a worker quietly, whatever handler it inherited
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent)
    # workers draw figures without pyplot, but must never reach for the
    # parent's (possibly interactive) backend
    import matplotlib
    matplotlib.use("Agg")
    # one BLAS thread per worker: the workers already fill the cores, and OpenBLAS's
    # idle threads spin (measured: two workers, each with numpy's default pool, ran a
    # campaign's road runs 2.7 times slower, 0.33 s against 0.12 s a run)
    from threadpoolctl import threadpool_limits
    threadpool_limits(limits=1)


#: Seconds between two looks at a pending interruption while waiting on workers.
WAKE = 0.2

#: Seconds the workers have, together, to end after SIGTERM before they are killed.
STOP_GRACE = 0.5


def stop_workers():
    """Terminate every child process of this process (after an interruption).

    SIGTERM first; whatever is still alive after :data:`STOP_GRACE` seconds in
    all (a worker deep in compiled code, or one just forked that has not yet
    reset its signal handlers) is killed, so an interruption never waits on
    a worker.
    """
    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    deadline = time.monotonic() + STOP_GRACE
    for child in children:
        child.join(timeout=max(0.0, deadline - time.monotonic()))
    for child in children:
        if child.is_alive():
            child.kill()
            child.join(timeout=1.0)


@contextlib.contextmanager
def worker_pool(jobs):
    """A process pool of `jobs` workers (None for one job: run in-process).

    On an exception in the ``with`` block (``KeyboardInterrupt`` from
    Ctrl-C, :class:`Interrupted` from SIGTERM, an error), the queued tasks
    are cancelled and the workers terminated, so no child process survives.
    """
    if jobs <= 1:
        yield None
        return
    # the worker checks that its parent is still this process only when it is forked from
    # it (under forkserver or spawn its parent is another process)
    forked = multiprocessing.get_start_method() == "fork"
    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker,
                               initargs=(os.getpid() if forked else None,))
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        stop_workers()
        # then let the pool's manager thread see its workers gone and end (bounded: the
        # caller is stopping): see tceas_ctrl._compat.join_pool_manager
        from ._compat import join_pool_manager
        join_pool_manager(pool, STOP_GRACE)
        raise
    else:
        pool.shutdown(wait=True)


class Interrupted(BaseException):
    """SIGTERM received: raised in the main thread so that pools and files are cleaned up.

    A :class:`BaseException`, as :class:`KeyboardInterrupt` is: code that
    records a run's failure (``except Exception``) must not take a request to
    stop for one (a campaign with one job once recorded the signal as the
    run's failure and went on).
    """


#: The signals received inside :func:`terminate_as_interrupt`, in order.
_REQUESTED = []


def _interruption(signum):
    return KeyboardInterrupt() if signum == signal.SIGINT else Interrupted(
        "terminated (SIGTERM)")


# code where an exception raised by a signal is printed and dropped, or breaks the
# library's state: numba's compiler and llvmlite (ctypes callbacks, finalizers), weak
# references' callbacks, and imports (inside a C extension's initialization it turned
# into an ImportError traceback, or aborted the interpreter: both seen)
_FOREIGN_PATHS = (f"{os.sep}numba{os.sep}", f"{os.sep}llvmlite{os.sep}",
                  f"{os.sep}weakref.py", f"{os.sep}_weakrefset.py")
_IMPORTLIB = "<frozen importlib"


def _in_foreign_code(frame, depth=60):
    """Whether the signal came while Python ran such code, or a finalizer.

    There the handler only records the signal: the loops that wait on runs,
    and :func:`tceas_ctrl.outputs.finish`, honour it next
    (:func:`check_interrupted`). Raised there it printed "Exception ignored
    in ... KeyboardInterrupt" tracebacks (seen while numba compiled).
    """
    while frame is not None and depth:
        code = frame.f_code
        if code.co_name == "__del__" or code.co_filename.startswith(_IMPORTLIB) or any(
                part in code.co_filename for part in _FOREIGN_PATHS):
            return True
        frame, depth = frame.f_back, depth - 1
    return False


def check_interrupted():
    """Raise the interruption a signal asked for, if one came (and was swallowed).

    A signal's exception raised while Python runs a finalizer or a ``__del__``
    is printed and dropped ("Exception ignored in ..."), and the command would
    run to its end. The loops that wait on workers call this between waits,
    so the request is honoured all the same.
    """
    if _REQUESTED:
        raise _interruption(_REQUESTED[-1])


@contextlib.contextmanager
def terminate_as_interrupt():
    """Within the block, SIGTERM raises :class:`Interrupted` and Ctrl-C KeyboardInterrupt.

    Both are also recorded, for :func:`check_interrupted`. A SIGINT that the
    process ignores (a shell's background job) stays ignored.
    """
    def handler(signum, frame):
        _REQUESTED.append(signum)
        if not _in_foreign_code(frame):
            raise _interruption(signum)
    try:
        previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, handler)}
        if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
            previous[signal.SIGINT] = signal.signal(signal.SIGINT, handler)
    except ValueError:          # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
        _REQUESTED.clear()


def imap_unordered(function, items, pool=None, jobs=1):
    """Yield ``(index, function(item))`` as each finishes; in-process if `pool` is None.

    At most ``2 * jobs`` tasks are queued at once, so an interruption leaves
    little to cancel.
    """
    items = list(items)
    if pool is None:
        for i, item in enumerate(items):
            result = function(item)
            check_interrupted()     # one that compiled code's callback swallowed (numba's)
            yield i, result
        return
    queue, running = list(enumerate(items))[::-1], {}
    while queue or running:
        while queue and len(running) < 2 * jobs:      # a short backlog per worker
            i, item = queue.pop()
            running[pool.submit(function, item)] = i
        done, _ = wait(running, timeout=WAKE, return_when=FIRST_COMPLETED)
        check_interrupted()
        for future in done:
            yield running.pop(future), future.result()


def run_many(function, items, pool=None, jobs=1, progress=None, label=str):
    """``[function(item) for item in items]``, in `pool` if given, in the order of `items`.

    Longest first is the caller's business (order `items` so). `progress`
    (a :class:`Progress`) steps once per item, labelled ``label(item)``.
    """
    items = list(items)
    results = [None] * len(items)
    for i, result in imap_unordered(function, items, pool, jobs):
        results[i] = result
        if progress is not None:
            progress.step(label(items[i]))
    return results
