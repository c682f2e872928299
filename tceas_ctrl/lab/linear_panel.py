"""The lab's linear panel: the loop broken at ``uh`` and ``ua`` at the current operating point.

The operating point is where the command is at the end of the horizon
(angles and speeds of ``x1d(T)``), frozen with zero tracking error, the
estimates at their initial values, as ``tceas-ctrl linear-report`` takes its
points (:func:`tceas_ctrl.linear.frozen_point`). It depends on the setting
only, not on how the run went, so an unstable run still has its margins.

On it: the Bode response of each loop transfer (dB against Hz, on
:data:`OMEGA`), its margins (:func:`~tceas_ctrl.linear.loop_margins`), its
disk margin (:func:`~tceas_ctrl.linear.loop_robustness`) and the critical
sample rate of the digital controller with the setting's delay
(:func:`~tceas_ctrl.linear.critical_sample_rate`, to 1 %). The critical rate
costs a bisection over sampled-data loops (about 10 of them, 0.2 s), so it is
computed at rest at the point's angles rounded to :data:`CRITICAL_RATE_ANGLE`
(it changes by well under its 1 % tolerance over such a step) and kept per
setting of what it depends on (:data:`CRITICAL_RATE_CACHE` entries): moving the
horizon or the command does not bisect again; new gains do.
"""

import functools
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LinearView", "AxisLoop", "linear_view", "operating_point", "OMEGA",
           "CRITICAL_RATE_RTOL", "CRITICAL_RATE_ANGLE"]

#: The lab's frequency grid, rad/s: 0.016 Hz to 160 kHz, 600 points. The margins
#: refine each crossing by root finding, so the grid only has to separate them.
OMEGA = np.logspace(-1, 6, 600)

#: Relative tolerance of the critical sample rate's bisection.
CRITICAL_RATE_RTOL = 1e-2

#: The angles of the critical rate's point are rounded to this, rad.
CRITICAL_RATE_ANGLE = 0.05

#: How many critical rates are kept (least recently used dropped).
CRITICAL_RATE_CACHE = 64


@dataclass
class AxisLoop:
    """One loop transfer: its Bode data and what its margins say."""

    at: str
    frequency_hz: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    margins: object
    robustness: object

    def rows(self):
        """``[(label, value text)]`` of its margins, for a table."""
        m, r = self.margins, self.robustness
        return [("gain margin", _db(m.gain_margin)),
                ("phase margin", _fmt(m.phase_margin, "deg")),
                ("crossover", _fmt(m.gain_crossover / (2 * math.pi), "Hz")),
                ("delay margin", _fmt(m.delay_margin * 1e6, "us")),
                ("disk margin", f"{_db(r.disk_gain[1])}, +-{r.disk_phase:.1f} deg"),
                ("closed loop", "stable" if m.stable else "unstable")]


@dataclass
class LinearView:
    """The linear panel of one setting."""

    point: tuple
    loops: dict
    critical_rate: float
    critical_point: tuple = ()
    status: str = "ok"
    cause: str = ""

    @property
    def ok(self):
        return self.status == "ok"


def _fmt(value, unit):
    return "none" if not math.isfinite(value) else f"{value:.3g} {unit}"


def _db(factor):
    if not math.isfinite(factor) or factor <= 0:
        return "inf dB" if factor == math.inf else "none"
    return f"{20 * math.log10(factor):.1f} dB"


def operating_point(settings):
    """``(qh, qa, wh, wa)``: the command at the end of the horizon, rad and rad/s."""
    from ..signals import as_reference
    xd, vd, _ = as_reference(settings.command)(settings.T)
    return (float(xd[0]), float(xd[1]), float(vd[0]), float(vd[1]))


def _axis_loop(point, blocks, at):
    import control as ct

    from ..linear import loop_margins, loop_robustness, loop_transfer
    L = loop_transfer(point, at, blocks=blocks)
    resp = ct.frequency_response(L, OMEGA)
    H = np.squeeze(resp.magnitude) * np.exp(1j * np.squeeze(resp.phase))
    return AxisLoop(at, OMEGA / (2 * math.pi), 20 * np.log10(np.abs(H)),
                    np.degrees(np.unwrap(np.angle(H))), loop_margins(L, OMEGA),
                    loop_robustness(L, OMEGA))


@functools.lru_cache(maxsize=CRITICAL_RATE_CACHE)
def _critical_rate(controller, delay, qh, qa, settings_key):
    from ..linear import critical_sample_rate
    from .settings import LabSettings
    settings = LabSettings(**dict(settings_key))
    return critical_sample_rate(controller, delay, qh=qh, qa=qa, rtol=CRITICAL_RATE_RTOL,
                                **settings.loop_options(controller))


def _rounded(*angles):
    return tuple(round(q / CRITICAL_RATE_ANGLE) * CRITICAL_RATE_ANGLE for q in angles)


def _rate_key(settings):
    # what the sampled point depends on (its estimates sit at the true friction, so not
    # on theta_hat(0))
    names = ("gain_mode", "gain_scale", "k1h", "k1a", "k2h", "k2a", "k2sh", "k2sa",
             "gamma_scale", "friction_scale", "friction_rate_scale")
    return tuple((n, getattr(settings, n)) for n in names)


def linear_view(settings, controller=None):
    """The linear panel of `settings` for `controller` (``settings.controller`` if None).

    Returns
    -------
    LinearView
        Status 'failed' and the cause if the point cannot be linearized (the
        loop, its margins or the critical rate raised).

    Examples
    --------
    >>> from tceas_ctrl.lab.settings import LabSettings
    >>> view = linear_view(LabSettings(command="positioning", T=10.0))
    >>> round(view.loops["uh"].margins.phase_margin)
    78
    """
    from ..controllers import controller_block, is_user_controller
    from ..linear import frozen_point, linear_blocks

    controller = settings.controller if controller is None else controller
    qh, qa, wh, wa = operating_point(settings)
    try:
        block = controller_block(controller) if is_user_controller(controller) else controller
        point = frozen_point(block, qh, qa, wh, wa, **settings.loop_options(controller))
        blocks = linear_blocks(point)
        loops = {at: _axis_loop(point, blocks, at) for at in ("uh", "ua")}
        critical = _critical_rate(controller, settings.delay_samples, *_rounded(qh, qa),
                                  _rate_key(settings))
    except (ValueError, TypeError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return LinearView((qh, qa, wh, wa), {}, math.nan, (), "failed",
                          f"{type(exc).__name__}: {exc}".replace("\n", " "))
    return LinearView((qh, qa, wh, wa), loops, critical, _rounded(qh, qa))
