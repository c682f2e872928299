"""Argument checks shared by the parameter objects, blocks and functions.

Every check raises :class:`ValueError` (or :class:`TypeError` for a wrong
kind of object) with a message that names the parameter, shows the value
and says what is allowed, so that a user never has to guess.
"""

import math
import numbers

import numpy as np

__all__ = []  # private helpers


def as_real(name, value):
    """Return `value` as a finite Python float, or raise naming `name`."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, np.floating, np.integer)):
        if isinstance(value, np.ndarray) and value.ndim == 0:
            value = value.item()
        else:
            raise TypeError(f"{name} = {value!r} is not allowed: must be a real number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r} is not allowed: must be a finite real number")
    return value


def check_range(name, value, low=None, high=None, low_open=False, high_open=False, unit=""):
    """Check ``low <= value <= high`` (open ends where asked) and return the float."""
    value = as_real(name, value)
    bad = (low is not None and (value <= low if low_open else value < low)) or (
        high is not None and (value >= high if high_open else value > high))
    if bad:
        lo = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
        hi = "" if high is None else f"{'<' if high_open else '<='} {high:g}"
        allowed = " and ".join(part for part in (lo, hi) if part)
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"{name} = {value!r} is not allowed: must be {allowed}{suffix}")
    return value


def as_vector(name, value, length):
    """Return `value` as a tuple of `length` finite floats, or raise naming `name`."""
    return tuple(float(v) for v in as_array(name, value, (length,)))


def _holds_text_or_bool(value):
    """Whether nested lists or tuples hold a string or a boolean anywhere."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)):
        return any(_holds_text_or_bool(v) for v in value)
    return isinstance(value, np.ndarray) and value.dtype.kind in "USb"


def as_array(name, value, shape):
    """Return `value` as a finite float array of `shape`, or raise naming `name`.

    Strings and booleans are refused even where NumPy would convert them.
    """
    if isinstance(value, (str, bytes, bool)) or (
            isinstance(value, (list, tuple)) and any(isinstance(v, (str, bytes, bool))
                                                     for v in value)):
        raise TypeError(f"{name} = {value!r} is not allowed: must be real numbers, not "
                        "strings or booleans")
    if isinstance(value, np.ndarray) and value.dtype.kind in "USb":
        raise TypeError(f"{name} has dtype {value.dtype}: must be real numbers")
    if isinstance(value, (list, tuple)) and _holds_text_or_bool(value):
        raise TypeError(f"{name} = {value!r} is not allowed: must be real numbers, not "
                        "strings or booleans")
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} = {value!r} is not allowed: must be a real array of "
                        f"shape {shape}") from None
    if array.shape != tuple(shape):
        raise ValueError(f"{name} has shape {array.shape}: must have shape {tuple(shape)}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} = {value!r} is not allowed: every entry must be finite")
    return array


def check_choice(name, value, choices):
    """Return `value` if it is one of `choices` (case-insensitive for strings)."""
    if isinstance(value, str):
        for choice in choices:
            if value.upper() == choice.upper():
                return choice
    raise ValueError(f"{name} = {value!r} is not allowed: must be one of "
                     + ", ".join(repr(c) for c in choices))


def instance_or_default(name, value, cls):
    """Return ``cls()`` for None, `value` if it is a `cls`, else raise naming `name`."""
    if value is None:
        return cls()
    if not isinstance(value, cls):
        raise TypeError(f"{name} = {value!r} is not allowed: must be a {cls.__name__} or None")
    return value


#: Largest output grid of a simulation: every output and state is kept on it
#: (a closed loop has about 40 signals, so 2e6 points are about 0.7 GB).
MAX_GRID_POINTS = 2_000_001


def uniform_grid(t0, T, dt):
    """The output grid ``t0, t0 + dt, ..., T``, checked: ``(t0, T, grid)``.

    ``T > t0``, ``T - t0`` a whole multiple of ``dt > 0``, and at most
    :data:`MAX_GRID_POINTS` points, or ValueError naming the parameter.
    """
    t0, T = as_real("t0", t0), as_real("T", T)
    if T <= t0:
        raise ValueError(f"T = {T!r} is not allowed: must be > t0 = {t0!r} (s)")
    dt = check_range("dt", dt, 0.0, low_open=True, unit="s")
    steps = (T - t0) / dt
    n = int(round(steps))
    if n < 1 or abs(steps - n) > 1e-9 * max(1.0, steps):
        raise ValueError(f"dt = {dt!r} is not allowed: T - t0 = {T - t0!r} s must be a whole "
                         "multiple of dt")
    if n + 1 > MAX_GRID_POINTS:
        raise ValueError(f"dt = {dt!r} and T - t0 = {T - t0!r} s give {n + 1} grid points, "
                         f"above the {MAX_GRID_POINTS} allowed (every signal is kept on the "
                         "grid): use a larger dt (the solver's steps do not depend on it) or "
                         "split the run")
    return t0, T, np.linspace(t0, T, n + 1)
