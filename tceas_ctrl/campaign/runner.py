"""Run a campaign: locally in a process pool, or on a Dask cluster; resumable.

Every (draw, controller) is one task. Rows are appended to ``runs.csv`` as
the tasks finish (flushed, so an interrupted campaign keeps what it did);
running the same command again reads ``runs.csv``, skips what is there, and
runs the rest. When all are done ``runs.csv`` is rewritten sorted by draw
and controller (through a temporary file, renamed), so the final table is
the same whatever the executor, the number of workers, and the
interruptions. ``spec.json`` records the spec; a directory holding another
campaign is refused.
"""

import contextlib
import csv
import io
import json
import logging
import os
import signal
import threading
import time
from pathlib import Path

from ..outcomes import OUTCOMES
from ..outputs import directory, finish, hold, prepare, read_manifest, writer
from ..parallel import Progress, available_cores, imap_unordered, worker_pool
from .runs import draw_values, execute_task, row_columns
from .spec import SpecError

__all__ = ["run_campaign", "read_runs", "executor"]

#: The columns of ``runs.csv`` that hold text, and those that hold whole numbers.
_TEXT, _WHOLE = ("controller", "status", "cause", "road.class"), ("draw", "road.seed")


def _cell(value):
    if isinstance(value, float):
        return repr(value)      # exact round trip
    return value


def read_runs(path, spec):
    """Rows of an existing ``runs.csv`` as dicts with typed values (``{}`` if none)."""
    path = Path(path)
    if not path.is_file():
        return {}
    columns = row_columns(spec)
    rows = {}
    try:
        with open(path, encoding="utf-8", newline="") as f:
            content = f.read()
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path} is not text (byte {exc.object[exc.start]:#04x} at offset "
                        f"{exc.start}): it is damaged, not written by a campaign; move it away "
                        "to run the campaign again there, or use another --out") from None
    if not content.strip():
        return {}               # empty (a kill before its header, by an older version): no rows
    reader = csv.DictReader(io.StringIO(content, newline=""))
    if tuple(reader.fieldnames or ()) != columns:
        raise SpecError(f"{path} has columns {reader.fieldnames}, not those of this spec: "
                        "use another --out")
    for raw in reader:
        try:
            row = {key: text if key in _TEXT else int(text) if key in _WHOLE else float(text)
                   for key, text in raw.items()}
        except (TypeError, ValueError):
            continue        # a line cut by an interruption: that task runs again
        if row["status"] not in OUTCOMES:
            continue        # cut inside its last fields: run again, not kept half
        if row["controller"] in spec.controllers and 0 <= row["draw"] < spec.draws:
            rows[(row["draw"], row["controller"])] = row
    return rows


def _write_sorted(path, spec, rows):
    columns = row_columns(spec)
    temporary = path.with_name(path.name + ".tmp")
    with open(temporary, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns)
        writer.writeheader()
        order = {c: i for i, c in enumerate(spec.controllers)}
        for key in sorted(rows, key=lambda k: (k[0], order[k[1]])):
            writer.writerow({c: _cell(rows[key][c]) for c in columns})
    os.replace(temporary, path)


def executor(jobs, scheduler=None):
    """Where tasks run: ``with executor(jobs, scheduler) as map_unordered: ...``.

    ``map_unordered(function, tasks)`` yields ``function(task)`` for every
    task as they finish: in a local process pool of `jobs` workers (in this
    process for one), or on the Dask cluster at `scheduler` (``'local'``
    for a local Dask cluster). The campaign and the requirements search
    (:mod:`tceas_ctrl.digital.requirements`) run through it.
    """
    return _local(jobs) if scheduler is None else _dask(scheduler, jobs)


@contextlib.contextmanager
def _local(jobs):
    """concurrent.futures in worker processes (or in this process for one job)."""
    with worker_pool(jobs) as pool:
        yield lambda function, tasks: (r for _, r in imap_unordered(function, tasks, pool, jobs))


#: Seconds to reach a Dask scheduler before the campaign is refused (Dask's default: 30).
SCHEDULER_TIMEOUT = 5.0


def _local_cluster(LocalCluster, jobs):
    """A Dask LocalCluster whose workers ignore Ctrl-C: the campaign stops them itself.

    A terminal's Ctrl-C reaches the whole process group: each Dask worker
    process printed its KeyboardInterrupt traceback (106 lines for two
    workers) before the campaign's one-line message. An ignored SIGINT is
    inherited by the worker processes and kept by Python in them; the main
    process ignores it only while the cluster starts (a Ctrl-C in those
    seconds is lost).
    """
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else None
    if main and previous is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        return LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                            dashboard_address=None, silence_logs=logging.CRITICAL)
    finally:
        if main and previous is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, previous)


def _dask(address, jobs):
    """The same tasks on a Dask distributed cluster (``--scheduler``), as :func:`_local`."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:     # said before runs.csv is touched
        raise SpecError("--scheduler needs Dask: pip install 'tceas-ctrl[dask]'") from None

    @contextlib.contextmanager
    def connected():
        cluster = None if address != "local" else _local_cluster(LocalCluster, jobs)
        try:
            client = Client(address if cluster is None else cluster,
                            timeout=SCHEDULER_TIMEOUT)
        except Exception as exc:      # noqa: BLE001  a peer that is not Dask fails anyhow
            if cluster is not None:
                cluster.close()
            raise SpecError(f"--scheduler {address!r} cannot be reached within "
                            f"{SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}: {exc}); give "
                            "the address of a running Dask scheduler (tcp://host:8786), or "
                            "'local'") from None
        try:
            yield lambda function, tasks: (future.result() for future in as_completed(
                [client.submit(function, task, pure=False) for task in tasks]))
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return connected()


@writer
def run_campaign(spec, out, jobs=None, scheduler=None, progress=True,
                 command="tceas-ctrl campaign"):
    """Run every (draw, controller) of `spec` not yet in ``out/runs.csv``, then summarize.

    Parameters
    ----------
    spec : CampaignSpec
    out : str or path
        Output directory: ``spec.json``, ``runs.csv``, the summary files.
    jobs : int, optional
        Local worker processes (default: the available cores); workers of a
        ``--scheduler local`` cluster.
    scheduler : str, optional
        None: local process pool. ``'local'``: a Dask ``LocalCluster``; any
        other string: the address of a Dask scheduler.
    progress : bool, optional
        Progress bar with the time left, on stderr.
    command : str, optional
        Command line recorded in ``MANIFEST.json`` (see :mod:`tceas_ctrl.outputs`).

    Returns
    -------
    dict
        ``rows`` (``{(draw, controller): row}``), ``ran`` (tasks run now),
        ``files``, ``wall`` (s).
    """
    from .summary import write_summary

    start = time.perf_counter()
    out = Path(out) if out is not None and str(out).strip() else out
    _refuse_foreign(out, spec)          # before anything is written: a refusal changes nothing
    try:
        out = directory(out, name="out")
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    try:
        hold(out, command, name="out")
    except ValueError as exc:
        raise SpecError(str(exc)) from None
    # again, now that no other command can write it; then the manifest, under the lock
    _refuse_foreign(out, spec)
    out = prepare(out, command, name="out")
    return _run_held(spec, out, jobs, scheduler, progress, start, write_summary)


def _refuse_foreign(out, spec):
    """Refuse a directory that holds another spec's campaign, or another command's output."""
    if out is None or not Path(out).is_dir():
        return
    out = Path(out)
    runs = out / "runs.csv"
    if runs.exists() and not runs.is_file():
        raise SpecError(f"{runs} is not a file: a campaign's rows cannot be kept there; use "
                        "another --out")
    try:
        manifest = read_manifest(out)
    except ValueError:
        manifest = None             # a damaged marker: spec.json and runs.csv decide
    recorded = out / "spec.json"
    if recorded.is_file():
        try:
            theirs = json.loads(recorded.read_text())
        except ValueError:
            raise SpecError(f"{recorded} cannot be read: the directory's campaign is "
                            "unknown; use another --out") from None
        if theirs != json.loads(json.dumps(spec.to_dict())):
            raise SpecError(f"{out} holds a campaign of another spec (see its spec.json): use "
                            "another --out, or the same spec and options to resume it")
        read_runs(out / "runs.csv", spec)       # a file it cannot read: refused here, untouched
        return
    if (out / "runs.csv").exists():
        raise SpecError(f"{out} holds a runs.csv without its spec.json: which spec made its "
                        "rows cannot be told; use another --out")
    if manifest and "campaign" not in str(manifest.get("command", "campaign")):
        raise SpecError(f"{out} holds the output of another command "
                        f"({manifest.get('command')!r}): use another --out")


def _run_held(spec, out, jobs, scheduler, progress, start, write_summary):
    path = out / "runs.csv"
    columns = row_columns(spec)
    resumed = path.is_file() and bool(path.read_bytes().strip())
    rows = read_runs(path, spec) if resumed else {}
    draws = draw_values(spec)
    tasks = [(spec, i, draws[i], c) for i in range(spec.draws) for c in spec.controllers
             if (i, c) not in rows]
    # never more workers than cores (more only run slower) or tasks
    jobs = max(1, min(jobs or available_cores(), available_cores(), len(tasks) or 1))
    with contextlib.ExitStack() as stack:
        # the workers first: a scheduler that cannot be reached is refused before
        # spec.json and runs.csv are written
        map_unordered = stack.enter_context(executor(jobs, scheduler))
        recorded = out / "spec.json"
        if not recorded.is_file():
            temporary = recorded.with_name("spec.json.tmp")
            temporary.write_text(json.dumps(spec.to_dict(), indent=2))
            os.replace(temporary, recorded)
        if not resumed:
            # the header first, in one rename: runs.csv never exists without it (an empty
            # one, left by an older version killed before its header, gets it too)
            temporary = path.with_name("runs.csv.tmp")
            with open(temporary, "w", newline="") as f:
                csv.DictWriter(f, fieldnames=columns).writeheader()
            os.replace(temporary, path)
        elif rows:        # drop a line an interruption may have cut, before appending
            _write_sorted(path, spec, rows)
        bar = Progress(len(tasks), enabled=progress and bool(tasks))
        with open(path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            for row in map_unordered(execute_task, tasks):
                writer.writerow({c: _cell(row[c]) for c in columns})
                f.flush()
                rows[(row["draw"], row["controller"])] = row
                bar.step(f"draw {row['draw']} {row['controller']} {row['status']}")
    _write_sorted(path, spec, read_runs(path, spec))
    rows = read_runs(path, spec)
    files = ["spec.json", "runs.csv"] + write_summary(spec, rows, out)
    finish(out, files, runs=len(rows))
    return {"rows": rows, "ran": len(tasks), "files": files,
            "wall": time.perf_counter() - start}

