"""Parameter objects of the TCEAS model, its friction, the controllers and the adaptation.

Every object is a frozen :mod:`dataclasses` dataclass whose defaults are the
values of the paper (Yuan et al., *Actuators* 2025, 14(8), 396, section 4;
restated in the project's ``docs/spec/MODEL.md`` sections 1, 7 and 8). They are checked
when created, so a block built from them never meets a NaN or a negative mass.

Vary a value with :func:`dataclasses.replace` (or the ``replace`` method),
and convert to and from plain dictionaries with ``to_dict`` / ``from_dict``::

    >>> import dataclasses
    >>> from tceas_ctrl.params import PlantParams
    >>> heavy = dataclasses.replace(PlantParams(), mh=2500.0)
    >>> PlantParams.from_dict(heavy.to_dict()) == heavy
    True
"""

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from ._validation import as_array, as_vector, check_range

__all__ = [
    "PlantParams",
    "AxisFriction",
    "FrictionParams",
    "ControllerGains",
    "AdaptationParams",
    "DigitalParams",
    "SPEED_ESTIMATORS",
    "THETA_NAMES",
]

#: Speed estimators of the digital controller (see :mod:`tceas_ctrl.laws.sensing`).
SPEED_ESTIMATORS = ("exact", "difference", "filtered", "observer")

#: Order of the unknown friction amplitudes ``theta`` (spec section 5).
THETA_NAMES = ("fs1h", "fc1h", "fb1h", "fs1a", "fc1a", "fb1a")


class _Params:
    """Shared conversions of the parameter dataclasses."""

    def replace(self, **changes):
        """Return a copy with the given fields changed (checked again).

        A field that holds parameters of its own takes a dict of changes:
        ``FrictionParams().replace(h={"fc1": 40.0})``.

        Raises
        ------
        TypeError
            For a name that is not a field (the message lists the fields).
        """
        names = [f.name for f in dataclasses.fields(self)]
        unknown = sorted(set(changes) - set(names))
        if unknown:
            raise TypeError(f"{type(self).__name__}.replace: {unknown} are not fields; the "
                            f"fields are {names}")
        for name, value in changes.items():
            current = getattr(self, name)
            if isinstance(current, _Params) and isinstance(value, dict):
                changes[name] = current.replace(**value)
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        """Return the parameters as a plain, JSON-friendly dictionary."""
        def plain(value):
            return (value.to_dict() if isinstance(value, _Params) else
                    list(value) if isinstance(value, tuple) else value)
        return {f.name: plain(getattr(self, f.name)) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data):
        """Build the object from a dictionary such as the one ``to_dict`` gives.

        Missing keys take their defaults; an unknown key raises
        :class:`ValueError` naming it.
        """
        if not isinstance(data, dict):
            raise TypeError(f"{cls.__name__}.from_dict needs a dict, got {type(data).__name__}")
        names = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"{cls.__name__}.from_dict: unknown key(s) {unknown}; "
                             f"allowed keys are {sorted(names)}")
        return cls(**data)


def _set(obj, name, value):
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class PlantParams(_Params):
    """Physical parameters of the two-axis plant (spec section 1).

    Attributes
    ----------
    mh : float
        Mass of the vertical (elevating) part, kg. Modelled as a uniform rod
        of length `Lh` pivoted at the trunnion.
    Lh : float
        Trunnion centre to muzzle, m (centre of mass at ``Lh / 2``).
    g : float
        Gravitational acceleration, m/s^2.
    ma : float
        Mass of the horizontal (traversing) part, kg.
    La : float
        Azimuth axis to trunnion centre, m.
    Jc, Jcd : float
        Inertia of the cylinder motor and of its driver, kg m^2.
    Bc, Bcd : float
        Viscous damping of the cylinder motor and of its driver, N m s/rad.
    Kc : float
        Cylinder motor torque constant over resistance, N m/V.
    Nc : float
        Cylinder gear ratio, dimensionless.
    Lc : float
        Ball-screw lead, m per revolution.
    Ra, Rd : float
        Trunnion to upper and to lower cylinder hinge, m.
    R0 : float
        Hinge distance at zero rod extension, m.
    eta : float
        Transmission efficiency of the cylinder, in (0, 1].
    alpha0 : float
        Hinge angle at ``qh = 0``, rad (the paper's ``asin(0.65)``).
    Js : float
        Azimuth motor inertia, kg m^2.
    Bs : float
        Azimuth motor viscous damping, N m s/rad.
    Ns : float
        Azimuth gear ratio, dimensionless.
    Ks : float
        Azimuth motor torque constant over resistance, N m/V.
    Kse : float
        Azimuth back-EMF constant times torque constant over resistance,
        N m s/rad (the paper prints A s/rad; the term enters as a damping).
    """

    mh: float = 2100.0
    Lh: float = 5.15
    g: float = 9.80
    ma: float = 5200.0
    La: float = 1.15
    Jc: float = 0.0505
    Jcd: float = 0.0131
    Bc: float = 0.0176
    Bcd: float = 0.0066
    Kc: float = 3.75
    Nc: float = 3.0
    Lc: float = 0.02
    Ra: float = 0.55
    Rd: float = 0.44
    R0: float = 0.33
    eta: float = 0.8
    alpha0: float = math.asin(0.65)
    Js: float = 0.022
    Bs: float = 0.0088
    Ns: float = 16.0
    Ks: float = 3.35
    Kse: float = 1.81

    _UNITS = {
        "mh": "kg", "Lh": "m", "g": "m/s^2", "ma": "kg", "La": "m", "Jc": "kg m^2",
        "Jcd": "kg m^2", "Bc": "N m s/rad", "Bcd": "N m s/rad", "Kc": "N m/V", "Nc": "-",
        "Lc": "m", "Ra": "m", "Rd": "m", "R0": "m", "eta": "-", "alpha0": "rad",
        "Js": "kg m^2", "Bs": "N m s/rad", "Ns": "-", "Ks": "N m/V", "Kse": "N m s/rad",
    }

    def __post_init__(self):
        strictly_positive = ("mh", "Lh", "ma", "Jc", "Kc", "Nc", "Lc", "Ra", "Rd", "Ns", "Ks")
        # (high, low open, high open) of each field, all >= 0: g, La, Jcd, Bc, Bcd, R0, Js,
        # Bs, Kse may be zero
        bounds = {"eta": (1.0, True, False), "alpha0": (math.pi, True, True)}
        for f in dataclasses.fields(self):
            high, low_open, high_open = bounds.get(f.name, (None, f.name in strictly_positive,
                                                            False))
            _set(self, f.name, check_range(f"PlantParams.{f.name}", getattr(self, f.name), 0.0,
                                           high, low_open, high_open, unit=self._UNITS[f.name]))


@dataclass(frozen=True)
class AxisFriction(_Params):
    """Friction of one axis, the smooth tanh model of spec section 5.

    ``Tf(v) = fs1 (tanh(fs2 v) - tanh(fs3 v)) + fc1 tanh(fc2 v) + fb1 v``

    Attributes
    ----------
    fs1 : float
        Stribeck (static excess) amplitude, N m.
    fs2, fs3 : float
        Rise and decay rates of the Stribeck hump, s/rad; ``fs2 >= fs3``
        so that the hump has the sign of the velocity.
    fc1 : float
        Coulomb amplitude, N m.
    fc2 : float
        Coulomb smoothing rate, s/rad.
    fb1 : float
        Viscous coefficient, N m s/rad.

    The amplitudes ``fs1, fc1, fb1`` are the unknowns the adaptive law
    estimates; the rates ``fs2, fs3, fc2`` are known to the controller.
    """

    fs1: float = 42.0
    fs2: float = 110.0
    fs3: float = 0.5
    fc1: float = 23.0
    fc2: float = 30.0
    fb1: float = 12.0

    def __post_init__(self):
        for f in dataclasses.fields(self):
            low_open = f.name in ("fs2", "fc2")
            _set(self, f.name, check_range(f"AxisFriction.{f.name}", getattr(self, f.name),
                                           0.0, low_open=low_open))
        if self.fs3 > self.fs2:
            raise ValueError(f"AxisFriction.fs3 = {self.fs3!r} is not allowed: must be "
                             f"<= fs2 = {self.fs2!r} (the Stribeck hump would change sign)")

    @property
    def amplitudes(self):
        """The adapted amplitudes ``(fs1, fc1, fb1)``."""
        return (self.fs1, self.fc1, self.fb1)


@dataclass(frozen=True)
class FrictionParams(_Params):
    """Friction of both axes (spec section 1, "true plant values").

    Attributes
    ----------
    h : AxisFriction
        Vertical (elevation) axis.
    a : AxisFriction
        Horizontal (azimuth) axis.
    """

    h: AxisFriction = field(default_factory=AxisFriction)
    a: AxisFriction = field(default_factory=lambda: AxisFriction(
        fs1=90.0, fs2=300.0, fs3=85.0, fc1=20.0, fc2=160.0, fb1=20.0))

    def __post_init__(self):
        for name in ("h", "a"):
            value = getattr(self, name)
            if isinstance(value, dict):
                value = AxisFriction.from_dict(value)
            if not isinstance(value, AxisFriction):
                raise TypeError(f"FrictionParams.{name} = {value!r} is not allowed: must be "
                                "an AxisFriction or a dict of its fields")
            _set(self, name, value)

    @property
    def theta(self):
        """The six amplitudes in the order of :data:`THETA_NAMES`, as an array."""
        return np.array(self.h.amplitudes + self.a.amplitudes)

    def with_theta(self, theta):
        """Return a copy whose amplitudes are `theta` (order :data:`THETA_NAMES`)."""
        t = as_vector("theta", theta, 6)
        return FrictionParams(
            h=dataclasses.replace(self.h, fs1=t[0], fc1=t[1], fb1=t[2]),
            a=dataclasses.replace(self.a, fs1=t[3], fc1=t[4], fb1=t[5]))


def _pair(name, value, low_open=True, unit="1/s"):
    """`value` as a pair of floats ``(h, a)``, each > 0 (>= 0 without `low_open`)."""
    values = as_vector(name, value, 2)
    for i, (axis, v) in enumerate(zip("ha", values)):
        check_range(f"{name}[{i}] ({axis} axis)", v, 0.0, low_open=low_open, unit=unit)
    return values


@dataclass(frozen=True)
class ControllerGains(_Params):
    """Gains of ARSTC, ARSC and ARC (spec section 7); each a pair ``(h, a)``.

    Attributes
    ----------
    k1 : tuple of float
        Position error gain ``diag(k1h, k1a)``, 1/s. Default (5000, 8500).
    k2 : tuple of float
        Linear robust gain ``diag(k2h, k2a)``, 1/s. Default (1000, 1600).
    k2s : tuple of float
        Gain of the linear form of the nonlinear robust term
        ``us2 = -k2s z2``, ``diag(k2sh, k2sa)``, 1/s. Default (1200, 2000).
        ARC drops ``us2`` entirely (``k2s = 0``).
    robust : {'linear', 'smooth', 'both'}
        Form of the nonlinear robust term ``us2``:

        * ``'linear'`` (default, the paper's runs): ``us2 = -k2s z2``;
        * ``'smooth'`` (the textbook form of spec section 7):
          ``us2 = -(h^2 / (4 eps)) z2`` with
          ``h = ||M^-1 phi||_2 ||theta_tilde||_max + delta_d``, which
          guarantees ``z2^T (us2 + M^-1 phi theta_tilde + D) <= eps`` for
          every ``theta_tilde`` the box allows and ``||D|| <= delta_d``;
          `k2s` is not used;
        * ``'both'``: the sum of the two, as printed in the paper's eq. (42).
    eps : float or None
        The smooth form's ``eps``, rad^2/s^3; required for ``'smooth'`` and
        ``'both'``, not allowed otherwise.
    delta_d : float or None
        Bound on ``||D(t)||`` in rad/s^2 (paper assumption 3); required
        with `eps`.
    """

    k1: tuple = (5000.0, 8500.0)
    k2: tuple = (1000.0, 1600.0)
    k2s: tuple = (1200.0, 2000.0)
    robust: str = "linear"
    eps: Optional[float] = None
    delta_d: Optional[float] = None

    def __post_init__(self):
        _set(self, "k1", _pair("ControllerGains.k1", self.k1))
        _set(self, "k2", _pair("ControllerGains.k2", self.k2))
        _set(self, "k2s", _pair("ControllerGains.k2s", self.k2s, low_open=False))
        if self.robust not in ("linear", "smooth", "both"):
            raise ValueError(f"ControllerGains.robust = {self.robust!r} is not allowed: must "
                             "be 'linear', 'smooth' or 'both'")
        if self.robust == "linear":
            for name in ("eps", "delta_d"):
                if getattr(self, name) is not None:
                    raise ValueError(f"ControllerGains.{name} = {getattr(self, name)!r} is "
                                     "given but robust = 'linear' does not use it: set "
                                     "robust='smooth' or 'both'")
            return
        if self.eps is None or self.delta_d is None:
            raise ValueError(f"ControllerGains.robust = {self.robust!r} needs eps "
                             f"(got {self.eps!r}) and delta_d (got {self.delta_d!r})")
        _set(self, "eps", check_range("ControllerGains.eps", self.eps, 0.0, low_open=True,
                                      unit="rad^2/s^3"))
        _set(self, "delta_d", check_range("ControllerGains.delta_d", self.delta_d, 0.0,
                                          unit="rad/s^2"))

    def scaled(self, factor):
        """The gains with ``k1``, ``k2`` and ``k2s`` all multiplied by `factor` (> 0).

        Scaling every gain by ``S`` scales the loop's crossover frequency by
        about ``S`` (spec section 12), which is how a slower sample rate is
        accommodated.

        Examples
        --------
        >>> ControllerGains().scaled(0.1).k1
        (500.0, 850.0)
        """
        factor = check_range("factor", factor, 0.0, low_open=True)
        return self.replace(**{n: tuple(factor * k for k in getattr(self, n))
                               for n in ("k1", "k2", "k2s")})

    def theorem1_rate(self):
        """Return ``lambda1 = 2 * min eig(Lambda1)`` of the paper's theorem 1.

        ``Lambda1 = [[k1, -I/2], [-I/2, k2]]`` per axis; a positive value means
        the gains satisfy the theorem's condition, and ``V1`` decays at least
        as ``exp(-lambda1 t)``.
        """
        return 2.0 * float(min(min(np.linalg.eigvalsh([[k1, -0.5], [-0.5, k2]]))
                               for k1, k2 in zip(self.k1, self.k2)))


@dataclass(frozen=True)
class AdaptationParams(_Params):
    """Adaptive law with discontinuous projection (spec section 8).

    Attributes
    ----------
    gamma : tuple of float
        Diagonal of the adaptation gain ``Gamma``, order :data:`THETA_NAMES`.
        Default ``diag(60, 0.5, 1.5, 110, 6.6, 4)``. A full 6x6 matrix is
        accepted if it is diagonal and positive definite (the element-wise
        projection keeps property P2 only for a diagonal ``Gamma``).
    theta_min, theta_max : tuple of float
        The box of assumption 2. Defaults: six zeros (the paper prints seven)
        and ``(500, 200, 200, 1000, 500, 500)``.
    theta_hat0 : tuple of float or None
        Initial estimate ``theta_hat(0)``; must lie in the box. The paper
        does not give it. None (the default) means ``theta_min``, i.e. zero
        friction: the controller starts with no friction knowledge beyond
        the box, so whatever ARSTC compensates it has learned, and ARSTC
        starts as ARSC does. See :attr:`initial_estimate`.
    """

    gamma: tuple = (60.0, 0.5, 1.5, 110.0, 6.6, 4.0)
    theta_min: tuple = (0.0,) * 6
    theta_max: tuple = (500.0, 200.0, 200.0, 1000.0, 500.0, 500.0)
    theta_hat0: Optional[tuple] = None

    def __post_init__(self):
        gamma = self.gamma
        if not isinstance(gamma, (str, bytes)) and np.shape(gamma) == (6, 6):
            gamma = as_array("AdaptationParams.gamma", gamma, (6, 6))
            if np.any(gamma - np.diag(np.diag(gamma))):
                raise ValueError("AdaptationParams.gamma is not diagonal: the element-wise "
                                 "projection needs a diagonal positive-definite Gamma")
            gamma = np.diag(gamma)
        diag = as_vector("AdaptationParams.gamma", gamma, 6)
        for i, g in enumerate(diag):
            if g <= 0.0:
                raise ValueError(f"AdaptationParams.gamma[{i}] ({THETA_NAMES[i]}) = {g!r} is "
                                 "not allowed: Gamma must be positive definite (every "
                                 "diagonal entry > 0)")
        _set(self, "gamma", diag)
        lo = as_vector("AdaptationParams.theta_min", self.theta_min, 6)
        hi = as_vector("AdaptationParams.theta_max", self.theta_max, 6)
        for i in range(6):
            if lo[i] > hi[i]:
                raise ValueError(f"AdaptationParams.theta_min[{i}] ({THETA_NAMES[i]}) = {lo[i]!r}"
                                 f" is not allowed: must be <= theta_max[{i}] = {hi[i]!r}")
        _set(self, "theta_min", lo)
        _set(self, "theta_max", hi)
        if self.theta_hat0 is not None:
            th0 = as_vector("AdaptationParams.theta_hat0", self.theta_hat0, 6)
            for i in range(6):
                if not lo[i] <= th0[i] <= hi[i]:
                    raise ValueError(
                        f"AdaptationParams.theta_hat0[{i}] ({THETA_NAMES[i]}) = {th0[i]!r} is "
                        f"not allowed: must be in [theta_min, theta_max] = [{lo[i]!r}, {hi[i]!r}]")
            _set(self, "theta_hat0", th0)

    @property
    def initial_estimate(self):
        """``theta_hat(0)`` as an array: `theta_hat0`, or `theta_min` if that is None."""
        return np.array(self.theta_min if self.theta_hat0 is None else self.theta_hat0)


def _whole(name, value, low, high=None):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise TypeError(f"{name} = {value!r} is not allowed: must be a whole number")
    value = int(value)
    if value < low or (high is not None and value > high):
        allowed = f">= {low}" + ("" if high is None else f" and <= {high}")
        raise ValueError(f"{name} = {value!r} is not allowed: must be {allowed}")
    return value


@dataclass(frozen=True)
class DigitalParams(_Params):
    """How the controller runs on hardware: sampling, sensors, delay, voltage limits.

    The defaults are an ideal digital controller: 10 kHz, exact sampled
    angles and speeds, no delay, no limit.

    Attributes
    ----------
    rate : float
        Sample rate ``1 / Ts``, Hz. Default 10 000.
    delay_samples : int
        Computation delay in whole samples: 0 applies the voltage computed
        from the samples at ``k Ts`` at ``k Ts``; 1 at ``(k + 1) Ts``.
    encoder_bits : int or None
        Resolution of the absolute encoder on each axis, bits per revolution
        (1 to 32); each angle is rounded to the nearest multiple of
        ``2 pi / 2**bits`` rad. None: exact angles.
    encoder_noise : float
        Standard deviation of a seeded Gaussian noise added to each measured
        angle before quantization, rad. Default 0.
    speed_estimator : {'exact', 'difference', 'filtered', 'observer'}
        How the controller gets the speeds: the exact sampled speed
        (reference case), the backward difference of measured angles, that
        difference through a first-order low-pass, or a tracking observer
        of the kinematic model (see :mod:`tceas_ctrl.laws.sensing`).
    estimator_bandwidth : float or None
        Cut-off of ``'filtered'`` and bandwidth of ``'observer'``, Hz; below
        the Nyquist frequency ``rate / 2``. None: ``rate / 10``.
    voltage_limit : tuple of float or None
        ``(VH, VA)``: the applied voltage is clipped to ``[-V, V]`` per axis,
        V. None: unlimited.
    slew_limit : tuple of float or None
        ``(SH, SA)``: largest change of the applied voltage per second,
        V/s. None: unlimited.
    seed : int
        Seed of the encoder noise (>= 0).
    """

    rate: float = 10000.0
    delay_samples: int = 0
    encoder_bits: Optional[int] = None
    encoder_noise: float = 0.0
    speed_estimator: str = "exact"
    estimator_bandwidth: Optional[float] = None
    voltage_limit: Optional[tuple] = None
    slew_limit: Optional[tuple] = None
    seed: int = 0

    def __post_init__(self):
        _set(self, "rate", check_range("DigitalParams.rate", self.rate, 1e-3, unit="Hz"))
        _set(self, "delay_samples", _whole("DigitalParams.delay_samples", self.delay_samples,
                                           0, 1000))
        if self.encoder_bits is not None:
            _set(self, "encoder_bits", _whole("DigitalParams.encoder_bits", self.encoder_bits,
                                              1, 32))
        _set(self, "encoder_noise", check_range("DigitalParams.encoder_noise",
                                                self.encoder_noise, 0.0, unit="rad"))
        if self.speed_estimator not in SPEED_ESTIMATORS:
            raise ValueError(f"DigitalParams.speed_estimator = {self.speed_estimator!r} is not "
                             "allowed: must be one of " + ", ".join(map(repr, SPEED_ESTIMATORS)))
        if self.estimator_bandwidth is not None:
            if self.speed_estimator in ("exact", "difference"):
                raise ValueError(f"DigitalParams.estimator_bandwidth = "
                                 f"{self.estimator_bandwidth!r} is given but speed_estimator = "
                                 f"{self.speed_estimator!r} has no bandwidth: use 'filtered' "
                                 "or 'observer', or leave it out")
            _set(self, "estimator_bandwidth", check_range(
                "DigitalParams.estimator_bandwidth", self.estimator_bandwidth, 0.0,
                self.rate / 2.0, low_open=True, high_open=True, unit="Hz, below rate / 2"))
        for name, unit in (("voltage_limit", "V"), ("slew_limit", "V/s")):
            if getattr(self, name) is not None:
                _set(self, name, _pair(f"DigitalParams.{name}", getattr(self, name), unit=unit))
        _set(self, "seed", _whole("DigitalParams.seed", self.seed, 0, 2**63 - 1))

    @property
    def Ts(self):
        """Sample time ``1 / rate``, s."""
        return 1.0 / self.rate

    @property
    def bandwidth(self):
        """The estimator's cut-off or bandwidth in use, Hz (``rate / 10`` by default)."""
        return self.rate / 10.0 if self.estimator_bandwidth is None else self.estimator_bandwidth
