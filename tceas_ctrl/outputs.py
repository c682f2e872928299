"""Output directories: checked before the first run, and marked complete only at the end.

Every command that writes a directory (``reproduce``, ``linear-report``,
``digital``, ``campaign``) calls :func:`prepare` first, which creates the
directory, checks that it can be written, and writes ``MANIFEST.json`` with
``"complete": false``; :func:`finish` rewrites it last with the files and
``"complete": true`` (through a temporary file and a rename, so the manifest
itself is never half written). A directory whose manifest says
``"complete": false`` (or has none) holds an interrupted or failed run: its
files may mix two runs.
"""

import json
import os
import time
from pathlib import Path

__all__ = ["prepare", "directory", "finish", "read_manifest", "MANIFEST"]

#: Name of the manifest file.
MANIFEST = "MANIFEST.json"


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
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{name} = {str(out)!r} cannot be written: {exc.strerror}") from None
    return out


def prepare(out, command, name="out"):
    """Create `out`, check it is writable, mark it incomplete; return it as a Path.

    Raises
    ------
    ValueError
        If `out` is empty, names an existing file, or cannot be written.
    """
    out = directory(out, name)
    try:
        _write(out / MANIFEST, {"complete": False, "command": command,
                                "started": time.strftime("%Y-%m-%dT%H:%M:%S")})
    except OSError as exc:
        raise ValueError(f"{name} = {str(out)!r} cannot be written: {exc.strerror}") from None
    return out


def finish(out, files, **facts):
    """Mark `out` complete, listing `files` (and any `facts`)."""
    out = Path(out)
    manifest = read_manifest(out) or {}
    manifest.update(complete=True, files=sorted(set(files)),
                    finished=time.strftime("%Y-%m-%dT%H:%M:%S"), **facts)
    _write(out / MANIFEST, manifest)


def read_manifest(out):
    """The manifest of `out` as a dict, or None if it has none."""
    path = Path(out) / MANIFEST
    return json.loads(path.read_text()) if path.is_file() else None
