"""Margins over a grid of operating points, and the friction's local slope."""

from dataclasses import dataclass, field

import numpy as np

from ..model.friction import tanh_regressor
from ..params import FrictionParams
from .linearize import linear_blocks, loop_transfer
from .margins import loop_margins
from .points import frozen_point

__all__ = ["MarginMap", "margin_map", "friction_slope"]

#: The margins of a row of :meth:`MarginMap.rows` (NaN where the loop has none).
_MARGINS = ("gain_crossover", "phase_margin", "delay_margin", "gain_margin", "lower_gain_margin")


@dataclass
class MarginMap:
    """Margins at every ``(speed, qh)`` of a grid, for loops broken at ``uh`` and ``ua``.

    Attributes
    ----------
    qh, speeds : ndarray
        Grid; both axes move at the same speed.
    margins : dict
        ``margins[at][i][j]``: :class:`LoopMargins` at ``speeds[i]``, ``qh[j]``.
    """

    controller: str
    qh: np.ndarray
    speeds: np.ndarray
    qa: float
    other: str
    margins: dict = field(default_factory=dict)

    def field(self, at, name):
        """Array ``(len(speeds), len(qh))`` of one margin field for the loop broken at `at`."""
        return np.array([[getattr(m, name) for m in row] for row in self.margins[at]])

    def rows(self):
        """Flat rows for a CSV table.

        A loop whose closed loop is unstable, or that has no gain crossover
        in the grid, has NaN margins and its reason in ``note`` (an unstable
        loop's negative delay margin is not a margin).
        """
        return [{"controller": self.controller, "break_at": at, "other_loop": self.other,
                 "qh": q, "qa": self.qa, "speed": w,
                 **{k: np.nan if m.note else getattr(m, k) for k in _MARGINS},
                 "stable": m.stable, "note": m.note}
                for at, by_speed in self.margins.items() for w, row in zip(self.speeds, by_speed)
                for q, m in zip(self.qh, row)]


def margin_map(controller="ARSTC", qh=None, speeds=(0.0, 0.01, 0.1, 0.5), qa=0.6,
               other="closed", step=None, **loop_kwargs):
    """Margins over a grid of elevation angles and axis speeds.

    Parameters
    ----------
    controller : str
    qh : array_like, optional
        Elevation angles, rad; ``linspace(-0.1, 0.6, 8)`` by default.
    speeds : array_like, optional
        Speeds of both axes, rad/s.
    qa : float, optional
        Azimuth angle, rad.
    other : {'closed', 'open'}
        The other loop while one is broken.
    step : callable, optional
        Called after each grid point (a progress bar's step).
    **loop_kwargs
        Passed to :func:`tceas_ctrl.closed_loop`.

    Returns
    -------
    MarginMap
    """
    qh = np.linspace(-0.1, 0.6, 8) if qh is None else np.asarray(qh, dtype=float)
    speeds = np.asarray(speeds, dtype=float)
    result = MarginMap(controller, qh, speeds, float(qa), other, {"uh": [], "ua": []})
    for w in speeds:
        for rows in result.margins.values():
            rows.append([])
        for q in qh:
            point = frozen_point(controller, q, qa, w, w, **loop_kwargs)
            blocks = linear_blocks(point)
            for at, rows in result.margins.items():
                rows[-1].append(loop_margins(loop_transfer(point, at, other, blocks)))
            if step is not None:
                step()
    return result


def friction_slope(speeds, params=None):
    """Local slope ``dTf/dw`` of the tanh friction of both axes, N m s/rad.

    At zero speed the Stribeck and Coulomb terms are steepest
    (``fs1 (fs2 - fs3) + fc1 fc2 + fb1``); away from it only ``fb1`` is
    left. Central differences of step 1e-7 rad/s.

    Returns
    -------
    ndarray, shape (2, len(speeds))
    """
    p = params or FrictionParams()
    speeds, h = np.asarray(speeds, dtype=float), 1e-7

    def slope(v, axis):
        plus, minus = tanh_regressor(v + h, axis), tanh_regressor(v - h, axis)
        return sum(t * (a - b) for t, a, b in zip(axis.amplitudes, plus, minus)) / (2 * h)

    return np.array([[slope(v, axis) for v in speeds] for axis in (p.h, p.a)])


