"""Run only the newest request: the lab's answer to a slider that moves faster than the loop runs.

A :class:`LatestOnly` computes on one worker thread of its own. Each
:meth:`~LatestOnly.submit` makes every older request stale: a stale request
that has not started is skipped, and the result of one that was running
when a newer came in is dropped, not delivered. So the page shows the
newest setting's result, never an older one after it, and a burst of
changes costs at most one computation beyond the last.
"""

import threading
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

__all__ = ["LatestOnly"]


class LatestOnly:
    """Compute the newest request on a worker thread and deliver its result.

    Parameters
    ----------
    compute : callable
        ``compute(request) -> result``, run on the worker thread. An
        exception it raises is delivered as the result.
    deliver : callable
        ``deliver(generation, result)``, called on the worker thread for
        the newest request only.
    name : str, optional
        Name of the worker thread.

    Attributes
    ----------
    counts : collections.Counter
        ``'submitted'``, ``'skipped'`` (stale before it started),
        ``'dropped'`` (stale when it finished) and ``'delivered'``.

    Examples
    --------
    >>> import threading
    >>> done = threading.Event(); seen = []
    >>> runner = LatestOnly(lambda x: x * x, lambda g, r: (seen.append(r), done.set()))
    >>> _ = runner.submit(3); _ = done.wait(5); seen
    [9]
    >>> runner.close()
    """

    def __init__(self, compute, deliver, name="tceas-lab"):
        self._compute, self._deliver = compute, deliver
        self._executor = ThreadPoolExecutor(1, thread_name_prefix=name)
        self._lock = threading.Lock()
        self._latest = 0
        self.counts = Counter()

    @property
    def latest(self):
        """The generation of the newest request."""
        return self._latest

    def is_current(self, generation):
        """True if no request came in after `generation`."""
        return generation == self._latest

    def submit(self, request):
        """Make `request` the newest; return its generation (1, 2, ...)."""
        with self._lock:
            self._latest += 1
            generation = self._latest
            self.counts["submitted"] += 1
        self._executor.submit(self._work, generation, request)
        return generation

    def _work(self, generation, request):
        if not self.is_current(generation):
            self._count("skipped")
            return
        try:
            result = self._compute(request)
        except Exception as exc:       # the page shows it; the lab goes on
            result = exc
        if not self.is_current(generation):
            self._count("dropped")
            return
        self._count("delivered")
        self._deliver(generation, result)

    def _count(self, what):
        with self._lock:
            self.counts[what] += 1

    def wait(self, timeout=None):
        """Block until every request submitted so far has been handled (for tests)."""
        done = threading.Event()
        self._executor.submit(done.set)
        return done.wait(timeout)

    def close(self):
        """Stop the worker: requests not started are cancelled."""
        self._executor.shutdown(wait=False, cancel_futures=True)
