"""Output directories: checked before the first run, and marked complete only at the end.

Every command that writes a directory (``reproduce``, ``linear-report``,
``digital``, ``requirements``, ``codegen``, ``campaign``) calls
:func:`prepare` first, which creates the directory, checks that it can be
written, refuses one that another command's manifest claims, and writes
``MANIFEST.json`` with
``"complete": false``; :func:`finish` rewrites it last with the files and
``"complete": true`` (through a temporary file and a rename, so the manifest
itself is never half written). A directory whose manifest says
``"complete": false`` (or has none) holds an interrupted or failed run: its
files may mix two runs.

One command writes a directory at a time: :func:`prepare` takes an exclusive
lock on ``out/.lock`` (``flock``; the file names the command and its PID)
before it writes anything, and refuses a directory another process holds.
The lock is released by :func:`finish`, or when the process ends, however it
ends; the commands are decorated with :func:`writer`, which also releases it
when they raise, and undoes :func:`prepare` when they are refused before
writing a file. Within one process a directory is held once (a second call
holds it again without a wait).
"""

import functools
import json
import os
import time
from pathlib import Path

__all__ = ["prepare", "directory", "finish", "finished", "hold", "writer", "read_manifest",
           "MANIFEST", "LOCK"]

#: Name of the manifest file.
MANIFEST = "MANIFEST.json"
#: Name of the lock file a writing command holds.
LOCK = ".lock"

# directories this process holds: resolved path -> the open lock file
_HELD = {}
# what prepare found there: resolved path -> (created it, old manifest bytes, listing)
_BEFORE = {}
# directories this process made (directory())
_CREATED = set()
# directories this process marked complete (finish())
_FINISHED = set()


def _write(path, data):
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(json.dumps(data, indent=2))
    os.replace(temporary, path)


def directory(out, name="out"):
    """Create `out` if needed (nothing else is written); return it as a Path.

    Raises
    ------
    ValueError
        If `out` is empty, names an existing file, or cannot be created.
    """
    if out is None or str(out).strip() == "":
        raise ValueError(f"{name} = {out!r} is not allowed: give a directory")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{name} = {str(out)!r} is not allowed: it is an existing file, "
                         "not a directory")
    try:
        out.mkdir(parents=True)
        _CREATED.add(out.resolve())
    except FileExistsError:
        pass
    except OSError as exc:
        raise ValueError(f"{name} = {str(out)!r} cannot be written: {exc.strerror}") from None
    return out


def hold(out, command, name="out"):
    """Take the exclusive lock on `out` (an existing directory) for `command`.

    Nothing else is written but the lock file. A directory this process
    holds already (an earlier command of this process that failed, or a
    caller that took it first) is held again without a wait.

    Raises
    ------
    ValueError
        If another process holds it, naming that process's command and PID.
    """
    import fcntl
    out = Path(out)
    key = out.resolve()
    if key in _HELD:
        return
    try:
        handle = open(out / LOCK, "a+")
    except OSError as exc:
        raise ValueError(f"{name} = {str(out)!r} cannot be written: {exc.strerror}") from None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        holder = handle.read().strip() or "another command"
        handle.close()
        raise ValueError(f"{name} = {str(out)!r} is being written by another command "
                         f"({holder}): wait for it to end, or use another directory") from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"{command}, pid {os.getpid()}")
    handle.flush()
    _HELD[key] = handle


def _release(out):
    key = Path(out).resolve()
    _BEFORE.pop(key, None)
    _CREATED.discard(key)
    handle = _HELD.pop(key, None)
    if handle is not None:
        handle.close()


def _undo(key):
    """Put `key` back as :func:`prepare` found it, if nothing but the manifest was written."""
    created, manifest, listing = _BEFORE.get(key, (False, None, None))
    try:
        if listing is None or _listing(key) != listing:
            return                       # the command wrote files: its manifest says so
        if manifest is not None:
            temporary = key / (MANIFEST + ".tmp")
            temporary.write_bytes(manifest)
            os.replace(temporary, key / MANIFEST)
        else:
            (key / MANIFEST).unlink(missing_ok=True)
        if created:
            (key / LOCK).unlink(missing_ok=True)
            key.rmdir()
    except OSError:
        pass                             # left as it is: marked incomplete


def writer(command):
    """Decorate a command that writes a directory: what a refusal or a failure leaves.

    :func:`finish` releases the lock of a command that succeeds; this
    releases it also when the command raises, so that a long-lived process
    (a notebook) does not keep a directory it failed to write. A command
    refused (``ValueError`` or ``TypeError``) after :func:`prepare` but
    before it wrote any file leaves the directory as it found it: its old
    manifest back (a complete directory stays complete), or no directory at
    all if it made it.
    """
    @functools.wraps(command)
    def run(*args, **kwargs):
        before = set(_HELD)
        try:
            return command(*args, **kwargs)
        except (ValueError, TypeError):
            for key in set(_HELD) - before:
                _undo(key)
            raise
        finally:
            for key in set(_HELD) - before:
                _release(key)
    return run


def prepare(out, command, name="out"):
    """Create `out`, hold it, check it is writable, mark it incomplete; return it as a Path.

    Raises
    ------
    ValueError
        If `out` is empty, names an existing file, cannot be written, or is
        being written by another process (see :func:`hold`).
    """
    out = directory(out, name)
    hold(out, command, name)
    _refuse_another_command(out, command, name)
    key = out.resolve()
    if key not in _BEFORE:
        path = out / MANIFEST
        _BEFORE[key] = (key in _CREATED, path.read_bytes() if path.is_file() else None,
                        _listing(out))
    try:
        _write(out / MANIFEST, {"complete": False, "command": command,
                                "started": time.strftime("%Y-%m-%dT%H:%M:%S")})
    except OSError as exc:
        raise ValueError(f"{name} = {str(out)!r} cannot be written: {exc.strerror}") from None
    return out


def finish(out, files, **facts):
    """Mark `out` complete, listing `files` (and any `facts`); release its lock.

    Raises
    ------
    KeyboardInterrupt, tceas_ctrl.parallel.Interrupted
        If a stop was asked for and not yet honoured (a signal whose exception
        a callback dropped): the directory stays marked incomplete.
    """
    from .parallel import check_interrupted
    check_interrupted()
    out = Path(out)
    manifest = read_manifest(out) or {}
    manifest.update(complete=True, files=sorted(set(files)),
                    finished=time.strftime("%Y-%m-%dT%H:%M:%S"), **facts)
    _write(out / MANIFEST, manifest)
    _FINISHED.add(out.resolve())
    _release(out)


def finished(out):
    """Whether this process marked `out` complete (:func:`finish`)."""
    return out is not None and str(out).strip() != "" and Path(out).resolve() in _FINISHED


def read_manifest(out):
    """The manifest of `out` as a dict, or None if it has none.

    Raises
    ------
    ValueError
        If the file is not a JSON object (truncated, emptied, garbled),
        naming it.
    """
    path = Path(out) / MANIFEST
    if not path.is_file():
        return None
    try:
        manifest = json.loads(path.read_bytes())
    except ValueError as exc:
        raise ValueError(f"{path} is not valid JSON ({exc})") from None
    if not isinstance(manifest, dict):
        raise ValueError(f"{path} is not a JSON object")
    return manifest


def _command_name(command):
    """``'reproduce'`` of ``'tceas-ctrl reproduce --T 2'``; None if it names no command."""
    words = str(command).split()
    return words[1] if len(words) > 1 and words[0] == "tceas-ctrl" else None


#: Files by which a directory is a campaign's, whatever its manifest says.
_CAMPAIGN_FILES = ("spec.json", "runs.csv")


def _refuse_another_command(out, command, name):
    """Refuse `out` if another command wrote it: its manifest says so, or, when the
    manifest is missing or damaged, a campaign's files do; or if the manifest is
    damaged and the directory holds files of an unknown command."""
    ours = _command_name(command)
    if ours is None:
        return
    campaign = all((Path(out) / f).exists() for f in _CAMPAIGN_FILES)
    try:
        manifest = read_manifest(out)
    except ValueError as exc:
        if ours == "campaign" and campaign:
            return                       # its spec.json says whose it is: it checks that
        if campaign:
            theirs = "campaign"
        elif _listing(out):
            raise ValueError(f"{name} = {str(out)!r} is not allowed: {exc}, so which "
                             "command wrote its files cannot be told; use another directory "
                             "(or remove the file)") from None
        else:
            return
    else:
        theirs = _command_name((manifest or {}).get("command", ""))
        if manifest is None and campaign:
            theirs = "campaign"
    if theirs is not None and theirs != ours:
        raise ValueError(f"{name} = {str(out)!r} holds the output of another command "
                         f"(tceas-ctrl {theirs}): use another directory")


def _listing(out):
    """What `out` holds beside its manifest and lock: name -> (size, mtime)."""
    found = {}
    for entry in os.scandir(out):
        if entry.name not in (MANIFEST, LOCK):
            info = entry.stat(follow_symlinks=False)
            found[entry.name] = (info.st_size, info.st_mtime_ns)
    return found
