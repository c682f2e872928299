"""Reference trajectories ``x1d(t)`` with their first two derivatives (spec section 9).

A reference gives, at time ``t``, the six numbers
``(xdh, xda, vdh, vda, adh, ada)``: angle, speed and acceleration of each
axis. The controller needs all three, so every class here provides them
analytically:

* :class:`PositioningReference`: ``A (1 - exp(-t^2))`` (paper section 4.1);
* :class:`ServoReference`: the same, plus after ``t = 3 s`` a growing sine
  ``B sin(w (t-3)) (1 - exp(-(t-3)))`` (section 4.2);
* :class:`SampledReference`: samples of the angle interpolated by a quintic
  spline, so speed and acceleration are the spline's exact derivatives;
* :class:`CallableReference`: user functions for the angle, speed and
  acceleration.

The servo signal is C1 but not C2 at ``t = 3 s``: its acceleration jumps
by ``2 w B`` (0.064 and 0.128 rad/s^2 with the paper's values). That is the
paper's deliberate "extreme transition" and it violates the paper's own
assumption 1 (``x1d`` in C3); the controller sees a step in ``x1d''`` there.
"""


from typing import NamedTuple

import numpy as np

from .._validation import as_array, as_vector, check_range
from ..backend import ARRAY, SCALAR

__all__ = [
    "ReferenceSignal",
    "PositioningReference",
    "ServoReference",
    "SampledReference",
    "CallableReference",
    "as_reference",
]


class PositioningConstants(NamedTuple):
    """Numbers of the positioning command, for the kernels (rad)."""

    Ah: float
    Aa: float


class ServoConstants(NamedTuple):
    """Numbers of the servo command, for the kernels (rad, rad/s, s)."""

    Ah: float
    Aa: float
    Bh: float
    Ba: float
    omega: float
    t_switch: float


def positioning_command(t, k, xp):
    """Kernel: ``(xdh, xda, vdh, vda, adh, ada)`` of ``A (1 - exp(-t^2))``, `k` with ``Ah, Aa``."""
    e = xp.exp(-t * t)
    shape = 1.0 - e
    speed = 2.0 * t * e
    accel = (2.0 - 4.0 * t * t) * e
    return k.Ah * shape, k.Aa * shape, k.Ah * speed, k.Aa * speed, k.Ah * accel, k.Aa * accel


def sine_added(r, tau, k, xp):
    """Kernel: the servo's sine ``B sin(w tau) (1 - exp(-tau))`` added to the command `r`."""
    w = k.omega
    e = xp.exp(-tau)
    sn, cs = xp.sin(w * tau), xp.cos(w * tau)
    shape = sn * (1.0 - e)
    speed = w * cs * (1.0 - e) + sn * e
    accel = -w * w * sn * (1.0 - e) + 2.0 * w * cs * e - sn * e
    return (r[0] + k.Bh * shape, r[1] + k.Ba * shape, r[2] + k.Bh * speed, r[3] + k.Ba * speed,
            r[4] + k.Bh * accel, r[5] + k.Ba * accel)


def servo_command(t, k, xp):
    """Kernel: the servo command at a float `t` (ServoConstants `k`)."""
    r = positioning_command(t, k, xp)
    tau = t - k.t_switch
    if tau <= 0.0:
        return r
    return sine_added(r, tau, k, xp)


def positioning_outputs(t, x, u, k, xp):
    """Compiled kernel of a reference block with the positioning command."""
    return positioning_command(t, k, xp)


def servo_outputs(t, x, u, k, xp):
    """Compiled kernel of a reference block with the servo command."""
    return servo_command(t, k, xp)


class ReferenceSignal:
    """Base class: subclasses implement :meth:`evaluate`.

    ``evaluate(t)`` must be a pure, deterministic function of `t`
    (python-control evaluates output functions several times per step).
    """

    def evaluate(self, t):
        """Return ``(xdh, xda, vdh, vda, adh, ada)`` at time `t` as floats."""
        raise NotImplementedError

    def evaluate_many(self, t):
        """:meth:`evaluate` on an array of times: an array of shape ``(6, len(t))``.

        Subclasses override it with a vectorized form; this default calls
        :meth:`evaluate` once per time.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        return np.array([self.evaluate(float(ti)) for ti in t], dtype=float).reshape(-1, 6).T

    def compiled_form(self):
        """``(kernel, constants)`` for the numba engine, or None (evaluated in Python)."""
        return None

    def _vectorized_for(self, cls):
        """Whether `cls`'s vectorized form applies: the subclass has not replaced `evaluate`."""
        return type(self).evaluate is cls.evaluate

    def __call__(self, t):
        """Evaluate at a time or an array of times.

        Returns
        -------
        xd, vd, ad : ndarray
            Each of shape (2,) for a scalar `t`, or (2, len(t)) for an array.
        """
        t_arr = np.asarray(t, dtype=float)
        if t_arr.ndim == 0:
            r = self.evaluate(float(t_arr))
            return np.array(r[0:2]), np.array(r[2:4]), np.array(r[4:6])
        values = self.evaluate_many(t_arr.ravel())
        return values[0:2], values[2:4], values[4:6]


class PositioningReference(ReferenceSignal):
    """Positioning command ``x1d = A (1 - exp(-t^2))`` (paper section 4.1).

    Parameters
    ----------
    amplitude : pair of float
        Final angles ``(A_h, A_a)``, rad. Default (0.1, 0.6).

    Examples
    --------
    >>> xd, vd, ad = PositioningReference()(0.0)
    >>> ad.tolist()
    [0.2, 1.2]
    """

    def __init__(self, amplitude=(0.1, 0.6)):
        self.amplitude = as_vector("amplitude", amplitude, 2)
        self._k = PositioningConstants(*self.amplitude)

    def evaluate(self, t, xp=SCALAR):
        return positioning_command(t, self._k, xp)

    def compiled_form(self):
        vectorized = self._vectorized_for(PositioningReference)
        return (positioning_outputs, self._k) if vectorized else None

    def evaluate_many(self, t):
        if not self._vectorized_for(PositioningReference):
            return ReferenceSignal.evaluate_many(self, t)
        return np.array(PositioningReference.evaluate(self, np.asarray(t, dtype=float), ARRAY))

    def __repr__(self):
        return f"PositioningReference(amplitude={self.amplitude})"


class ServoReference(PositioningReference):
    """Servo command: positioning, plus a growing sine after `t_switch` (section 4.2).

    ``x1d = A (1 - exp(-t^2)) + B sin(w tau) (1 - exp(-tau))`` for
    ``tau = t - t_switch > 0``.

    Parameters
    ----------
    amplitude : pair of float
        Positioning amplitudes ``A``, rad. Default (0.1, 0.6).
    servo_amplitude : pair of float
        Sine amplitudes ``B``, rad. Default (0.04, 0.08).
    omega : float
        Sine frequency ``w``, rad/s. Default 0.8.
    t_switch : float
        Start of the sine, s. Default 3.0.
    """

    def __init__(self, amplitude=(0.1, 0.6), servo_amplitude=(0.04, 0.08), omega=0.8,
                 t_switch=3.0):
        super().__init__(amplitude)
        self.servo_amplitude = as_vector("servo_amplitude", servo_amplitude, 2)
        self.omega = check_range("omega", omega, 0.0, unit="rad/s")
        self.t_switch = check_range("t_switch", t_switch, 0.0, unit="s")
        self._k = ServoConstants(*self.amplitude, *self.servo_amplitude, self.omega,
                                 self.t_switch)

    def evaluate(self, t):
        return servo_command(t, self._k, SCALAR)

    def compiled_form(self):
        return (servo_outputs, self._k) if self._vectorized_for(ServoReference) else None

    def evaluate_many(self, t):
        if not self._vectorized_for(ServoReference):
            return ReferenceSignal.evaluate_many(self, t)
        t = np.asarray(t, dtype=float).reshape(-1)
        r = PositioningReference.evaluate(self, t, ARRAY)
        tau = t - self.t_switch
        on = tau > 0.0
        with_sine = sine_added(r, np.where(on, tau, 0.0), self._k, ARRAY)
        return np.array([np.where(on, a, b) for a, b in zip(with_sine, r)])

    def __repr__(self):
        return (f"ServoReference(amplitude={self.amplitude}, servo_amplitude="
                f"{self.servo_amplitude}, omega={self.omega}, t_switch={self.t_switch})")


class SampledReference(ReferenceSignal):
    """Reference from sampled angles, interpolated by a quintic spline.

    The spline (:func:`scipy.interpolate.make_interp_spline`, degree 5) is C4,
    so speed and acceleration are exact derivatives of a smooth curve and
    the paper's assumption 1 (C3) holds. Outside the sampled interval the
    first or last angle is held with zero speed and acceleration.

    Parameters
    ----------
    t : array_like, shape (n,)
        Strictly increasing sample times, s; ``n >= 6``.
    x : array_like, shape (n, 2) or (2, n)
        Angles of both axes at those times, rad.
    """

    def __init__(self, t, x):
        from scipy.interpolate import make_interp_spline

        t = np.asarray(t, dtype=float)
        if t.ndim != 1 or t.size < 6:
            raise ValueError(f"t has shape {t.shape}: must be one-dimensional with at least "
                             "6 samples (quintic spline)")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError("t must be finite and strictly increasing")
        x = np.asarray(x, dtype=float)
        if x.shape == (2, t.size):
            x = x.T
        x = as_array("x", x, (t.size, 2))
        self._t0, self._t1 = float(t[0]), float(t[-1])
        self._first, self._last = tuple(x[0]), tuple(x[-1])
        spline = make_interp_spline(t, x, k=5)
        self._splines = (spline, spline.derivative(1), spline.derivative(2))

    def evaluate(self, t):
        if t < self._t0:
            return self._first + (0.0, 0.0, 0.0, 0.0)
        if t >= self._t1:
            return self._last + (0.0, 0.0, 0.0, 0.0)
        x, v, a = (s(t) for s in self._splines)
        return float(x[0]), float(x[1]), float(v[0]), float(v[1]), float(a[0]), float(a[1])

    def evaluate_many(self, t):
        if not self._vectorized_for(SampledReference):
            return ReferenceSignal.evaluate_many(self, t)
        t = np.asarray(t, dtype=float).reshape(-1)
        inside = (t >= self._t0) & (t < self._t1)
        held = np.where(t < self._t0, 0, 1)
        values = np.zeros((6, t.size))
        values[0:2] = np.array([self._first, self._last]).T[:, held]
        if inside.any():
            for k, spline in enumerate(self._splines):
                values[2 * k:2 * k + 2, inside] = spline(t[inside]).T
        return values


class CallableReference(ReferenceSignal):
    """Reference from user functions.

    Parameters
    ----------
    function : callable
        ``function(t) -> (xd, vd, ad)``, each a pair ``(h, a)`` of floats:
        angle (rad), speed (rad/s) and acceleration (rad/s^2). It must be a
        deterministic function of `t` and its derivatives must be the true
        derivatives of the angle (the controller uses them as such).

    Raises
    ------
    TypeError, ValueError
        If `function` is not callable or does not return three finite pairs
        at ``t = 0``.
    """

    def __init__(self, function):
        if not callable(function):
            raise TypeError(f"function = {function!r} is not allowed: must be callable "
                            "t -> (xd, vd, ad)")
        self.function = function
        self.evaluate(0.0)   # fail early with a clear message

    def evaluate(self, t):
        try:
            xd, vd, ad = self.function(t)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"reference function({t!r}) must return three pairs "
                             f"(xd, vd, ad): {exc}") from exc
        return (as_vector("reference xd", xd, 2) + as_vector("reference vd", vd, 2)
                + as_vector("reference ad", ad, 2))


def as_reference(reference):
    """Turn ``'positioning'``, ``'servo'``, a ReferenceSignal or a callable into a signal."""
    if isinstance(reference, ReferenceSignal):
        return reference
    if callable(reference):
        return CallableReference(reference)
    signal = {"positioning": PositioningReference, "servo": ServoReference}.get(
        reference.lower() if isinstance(reference, str) else None)
    if signal is not None:
        return signal()
    raise (ValueError if isinstance(reference, str) else TypeError)(
        f"reference = {reference!r} is not allowed: must be 'positioning', 'servo', a "
        "ReferenceSignal, a reference block or a callable t -> (xd, vd, ad)")
