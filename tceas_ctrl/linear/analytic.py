"""The exact-cancellation loop of spec section 12, in closed form.

With the model cancelled by the controller, the loop seen at each plant
input is the same for every operating point::

    L(s) = (k1 kz + (k1 + kz) s) / s^2,      kz = k2 + k2s

(``kz = k2`` for ARC). Its gain crossover solves ``|L(j w)| = 1``:
``w^4 = (k1 kz)^2 + (k1 + kz)^2 w^2``, and its phase there is
``-180 deg + atan((k1 + kz) w / (k1 kz))``.
"""

import math

import control as ct

from ..params import ControllerGains

__all__ = ["analytic_loop", "analytic_loop_system"]


def _k1_kz(gains, i, controller):
    """``(k1, kz)`` of axis `i`; the paper's gains if `gains` is None."""
    gains = gains or ControllerGains()
    return gains.k1[i], gains.k2[i] + (0.0 if controller == "ARC" else gains.k2s[i])


def analytic_loop(gains=None, controller="ARSTC"):
    """Crossover, phase and delay margin of the exact-cancellation loop, per axis.

    Parameters
    ----------
    gains : ControllerGains, optional
    controller : {'ARSTC', 'ARSC', 'ARC'}, optional
        ARC has no ``k2s``.

    Returns
    -------
    dict
        ``{'h': {...}, 'a': {...}}`` with ``crossover`` (rad/s),
        ``phase_margin`` (deg), ``delay_margin`` (s), ``k1`` and ``kz``.

    Examples
    --------
    >>> loop = analytic_loop()
    >>> round(loop["h"]["crossover"]), round(1e6 * loop["h"]["delay_margin"])
    (7354, 186)
    """
    out = {}
    for i, axis in enumerate("ha"):
        k1, kz = _k1_kz(gains, i, controller)
        a, b = k1 * kz, k1 + kz
        wc = math.sqrt((b * b + math.sqrt(b**4 + 4 * a * a)) / 2)
        pm = math.atan2(b * wc, a)
        out[axis] = {"crossover": wc, "phase_margin": math.degrees(pm),
                     "delay_margin": pm / wc, "k1": k1, "kz": kz}
    return out


def analytic_loop_system(axis="h", gains=None, controller="ARSTC"):
    """``L(s)`` of one axis as a state-space system (input ``u``, output ``y``)."""
    k1, kz = _k1_kz(gains, "ha".index(axis), controller)
    return ct.ss(ct.tf([k1 + kz, k1 * kz], [1.0, 0.0, 0.0]), name=f"analytic_L{axis}")
