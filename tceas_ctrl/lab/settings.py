"""What the lab's user can move: one frozen, validated :class:`LabSettings`.

Every number has its :class:`Bound` in :data:`BOUNDS` and every choice its
options in :data:`CHOICES`; the app builds its widgets from these tables, so
a widget cannot hold a value the settings (and the toolbox behind them)
would refuse. The bounds keep every run short enough to follow a slider on
a 2-core machine: gains and Gamma of 1e9 are accepted by the toolbox but run
for minutes at time steps of 1e-13 s (issue 24), so the lab stops at 10x the
paper's gains and 1e6 x its Gamma.

:meth:`LabSettings.loop_options` turns the settings into the options of
:func:`tceas_ctrl.closed_loop` / :func:`tceas_ctrl.sampled_loop`.
"""

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

from .._validation import check_choice, check_range

__all__ = ["Bound", "BOUNDS", "CHOICES", "PAPER_CONTROLLERS", "LabSettings", "PULSES"]

#: The paper's controllers; a user's is ``"module:function"`` (:mod:`tceas_ctrl.controllers`).
PAPER_CONTROLLERS = ("ARSTC", "ARSC", "ARC")


@dataclass(frozen=True)
class Bound:
    """The allowed range of one number: ``low <= value <= high``.

    ``step`` is the widget's step (``None``: continuous), ``log`` says the
    widget moves in decades, ``integer`` that the value is a whole number.
    """

    low: float
    high: float
    step: Optional[float] = None
    unit: str = ""
    log: bool = False
    integer: bool = False
    label: str = ""


# The paper's gains (spec section 7), for the per-axis bounds.
_K1, _K2, _K2S = (5000.0, 8500.0), (1000.0, 1600.0), (1200.0, 2000.0)


def _gain_bound(paper, label):
    return Bound(paper / 10.0, paper * 10.0, unit="1/s", log=True, label=label)


#: Allowed range of every number of :class:`LabSettings`.
BOUNDS = {
    "T": Bound(0.5, 20.0, 0.5, "s", label="horizon"),
    "gain_scale": Bound(0.1, 10.0, unit="x paper", log=True, label="gain scale"),
    "k1h": _gain_bound(_K1[0], "k1 elevation"), "k1a": _gain_bound(_K1[1], "k1 azimuth"),
    "k2h": _gain_bound(_K2[0], "k2 elevation"), "k2a": _gain_bound(_K2[1], "k2 azimuth"),
    "k2sh": _gain_bound(_K2S[0], "k2s elevation"), "k2sa": _gain_bound(_K2S[1], "k2s azimuth"),
    "gamma_scale": Bound(1e-2, 1e6, unit="x paper", log=True, label="Gamma scale"),
    "friction_scale": Bound(0.0, 4.0, 0.05, "x paper", label="true friction amplitudes"),
    "friction_rate_scale": Bound(0.5, 2.0, 0.05, "x paper", label="true friction rates"),
    "estimate_share": Bound(0.0, 2.0, 0.05, "x paper",
                            label="initial estimate theta_hat(0)"),
    "pulse_torque": Bound(-5000.0, 5000.0, 50.0, "N m", label="pulse torque"),
    "road_speed": Bound(5.0, 80.0, 1.0, "km/h", label="vehicle speed"),
    "road_seed": Bound(0, 999, 1, integer=True, label="road seed"),
    "rate": Bound(1000.0, 40000.0, unit="Hz", log=True, label="sample rate"),
    "delay_samples": Bound(0, 5, 1, "samples", integer=True, label="delay"),
    "encoder_bits": Bound(8, 32, 1, "bits", integer=True, label="encoder"),
    "voltage_limit": Bound(20.0, 2000.0, 10.0, "V", label="voltage limit"),
}

#: Allowed options of every choice of :class:`LabSettings` (``controller`` and
#: ``compare`` also take a user's ``"module:function"``).
CHOICES = {
    "controller": PAPER_CONTROLLERS,
    "compare": ("none",) + PAPER_CONTROLLERS,
    "command": ("positioning", "servo"),
    "gain_mode": ("scale", "per axis"),
    "disturbance": ("none", "pulses", "road"),
    "road_class": tuple("ABCDEFGH"),
    "implementation": ("continuous", "digital"),
    "speed_estimator": ("exact", "difference", "filtered", "observer"),
}

#: The teaching pulses: (start, width) s of the load-torque pulse on ``dh`` and on ``da``.
PULSES = {"dh": (1.0, 0.3), "da": (2.0, 0.3)}


def _check_controller(name, value, allow_none):
    from ..controllers import is_user_controller
    if allow_none and value == "none":
        return value
    if isinstance(value, str) and is_user_controller(value):
        return value
    return check_choice(name, value, CHOICES[name] if allow_none else PAPER_CONTROLLERS)


@dataclass(frozen=True)
class LabSettings:
    """One setting of the lab: controller, command, gains, friction, disturbance, implementation.

    Attributes
    ----------
    controller : str
        'ARSTC', 'ARSC', 'ARC' or a controller of yours, ``"module:function"``
        (see :mod:`tceas_ctrl.controllers`; its gains are its own: the gain and
        Gamma settings apply to the paper's controllers).
    compare : str
        A second controller overlaid on the first, or 'none'.
    command : {'positioning', 'servo'}
    T : float
        Horizon, s.
    gain_mode : {'scale', 'per axis'}
        One scale of all the paper's gains, or ``k1 k2 k2s`` per axis.
    gain_scale : float
        Multiplies ``k1, k2, k2s`` of both axes (``gain_mode='scale'``).
    k1h, k1a, k2h, k2a, k2sh, k2sa : float
        The gains per axis (``gain_mode='per axis'``), 1/s; the paper's by default.
    gamma_scale : float
        Multiplies the paper's ``Gamma``.
    friction_scale : float
        The true friction amplitudes ``fs1, fc1, fb1`` of both axes, as a
        multiple of the paper's; the controller's model keeps the paper's rates.
    friction_rate_scale : float
        The true friction rates ``fs2, fs3, fc2`` as a multiple of the paper's
        (the controller's regressor keeps the paper's: a shape mismatch).
    estimate_share : float
        The initial estimate ``theta_hat(0)`` as a multiple of the paper's
        friction amplitudes (0: no friction knowledge, the paper's default;
        1: the paper's friction).
    disturbance : {'none', 'pulses', 'road'}
        No disturbance; a load-torque pulse of `pulse_torque` on each axis
        (:data:`PULSES`); or the ISO 8608 road of class `road_class` with seed
        `road_seed` driven at `road_speed`.
    pulse_torque, road_class, road_speed, road_seed
        See `disturbance`.
    implementation : {'continuous', 'digital'}
        The continuous loop, or the digital controller (sampled at `rate`,
        `delay_samples` of delay, an encoder of `encoder_bits` (None: exact
        angles), a `speed_estimator`, a `voltage_limit` on both axes (None:
        none)).
    rate, delay_samples, encoder_bits, speed_estimator, voltage_limit
        See `implementation`.

    Raises
    ------
    ValueError
        For a value outside :data:`BOUNDS` or :data:`CHOICES`, naming it.

    Examples
    --------
    >>> s = LabSettings(gain_scale=2.0, implementation="digital", rate=5000)
    >>> s.gains().k1
    (10000.0, 17000.0)
    >>> LabSettings(T=100.0)
    Traceback (most recent call last):
        ...
    ValueError: T = 100.0 is not allowed: must be >= 0.5 and <= 20 (s)
    """

    controller: str = "ARSTC"
    compare: str = "none"
    command: str = "servo"
    T: float = 6.0
    gain_mode: str = "scale"
    gain_scale: float = 1.0
    k1h: float = _K1[0]
    k1a: float = _K1[1]
    k2h: float = _K2[0]
    k2a: float = _K2[1]
    k2sh: float = _K2S[0]
    k2sa: float = _K2S[1]
    gamma_scale: float = 1.0
    friction_scale: float = 1.0
    friction_rate_scale: float = 1.0
    estimate_share: float = 0.0
    disturbance: str = "none"
    pulse_torque: float = 1000.0
    road_class: str = "E"
    road_speed: float = 30.0
    road_seed: int = 0
    implementation: str = "continuous"
    rate: float = 10000.0
    delay_samples: int = 0
    encoder_bits: Optional[int] = None
    speed_estimator: str = "exact"
    voltage_limit: Optional[float] = None

    def __post_init__(self):
        object.__setattr__(self, "controller",
                           _check_controller("controller", self.controller, False))
        object.__setattr__(self, "compare", _check_controller("compare", self.compare, True))
        for name, choices in CHOICES.items():
            if name not in ("controller", "compare"):
                object.__setattr__(self, name, check_choice(name, getattr(self, name), choices))
        for name, bound in BOUNDS.items():
            value = getattr(self, name)
            if value is None and name in ("encoder_bits", "voltage_limit"):
                continue
            value = check_range(name, value, bound.low, bound.high, unit=bound.unit)
            if bound.integer:
                if value != math.floor(value):
                    raise ValueError(f"{name} = {getattr(self, name)!r} is not allowed: must "
                                     "be a whole number")
                value = int(value)
            object.__setattr__(self, name, value)

    def replace(self, **changes):
        """A copy with `changes` (validated)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        return dataclasses.asdict(self)

    @property
    def digital(self):
        """True for the digital implementation."""
        return self.implementation == "digital"

    def gains(self):
        """The paper's controllers' :class:`~tceas_ctrl.ControllerGains` of this setting."""
        from ..params import ControllerGains
        if self.gain_mode == "scale":
            return ControllerGains().scaled(self.gain_scale)
        return ControllerGains(k1=(self.k1h, self.k1a), k2=(self.k2h, self.k2a),
                               k2s=(self.k2sh, self.k2sa))

    def friction(self):
        """The true plant friction: the paper's, amplitudes and rates scaled."""
        from ..params import AxisFriction, FrictionParams
        nominal = FrictionParams()
        axes = {}
        for axis in ("h", "a"):
            base = getattr(nominal, axis)
            axes[axis] = AxisFriction(
                fs1=base.fs1 * self.friction_scale, fc1=base.fc1 * self.friction_scale,
                fb1=base.fb1 * self.friction_scale, fs2=base.fs2 * self.friction_rate_scale,
                fs3=base.fs3 * self.friction_rate_scale, fc2=base.fc2 * self.friction_rate_scale)
        return FrictionParams(**axes)

    def adaptation(self):
        """The paper's adaptive law with ``Gamma`` scaled and ``theta_hat(0)`` of this setting."""
        from ..params import AdaptationParams, FrictionParams
        paper = AdaptationParams()
        theta0 = tuple(self.estimate_share * t for t in FrictionParams().theta)
        return AdaptationParams(gamma=tuple(self.gamma_scale * g for g in paper.gamma),
                                theta_hat0=theta0)

    def digital_params(self):
        """The :class:`~tceas_ctrl.DigitalParams` of the digital implementation."""
        from ..params import DigitalParams
        limit = None if self.voltage_limit is None else (self.voltage_limit,) * 2
        return DigitalParams(rate=self.rate, delay_samples=self.delay_samples,
                             encoder_bits=self.encoder_bits,
                             speed_estimator=self.speed_estimator, voltage_limit=limit)

    def disturbance_blocks(self):
        """The disturbance blocks of this setting (None for none)."""
        if self.disturbance == "none":
            return None
        if self.disturbance == "pulses":
            from ..blocks import disturbance_block
            from ..signals import Pulse
            return disturbance_block(**{name: Pulse(self.pulse_torque, start, width)
                                        for name, (start, width) in PULSES.items()})
        from ..blocks.road import road_disturbance
        from ..model.vehicle import VehicleParams
        return road_disturbance(self.road_class, seed=self.road_seed,
                                vehicle_params=VehicleParams(speed=self.road_speed / 3.6))

    def loop_options(self, controller=None):
        """Options of :func:`~tceas_ctrl.closed_loop` / :func:`~tceas_ctrl.sampled_loop`.

        For the paper's controllers: the gains, the adaptive law, the true
        friction and the rates the controller knows (the paper's). For a
        user's controller only the true friction: its gains are its own.
        """
        from ..controllers import is_user_controller
        from ..params import FrictionParams
        controller = self.controller if controller is None else controller
        options = {"friction_params": self.friction()}
        if not is_user_controller(controller):
            options.update(gains=self.gains(), controller_friction=FrictionParams())
            if controller != "ARSC":           # ARSC has no adaptive law
                options["adaptation_params"] = self.adaptation()
        return options
