"""The plant block: the two-axis rigid body with its actuators (spec section 6)."""

from .._validation import instance_or_default
from ..backend import SCALAR
from ..model.mechanics import accelerations, plant_constants
from ..params import PlantParams
from ._base import PLANT_INPUTS, PLANT_STATES, JitForm, Kernel, make_block

__all__ = ["plant_block", "plant_rates", "on_reference"]


def on_reference(t0, context):
    """Initial plant state on the loop's reference: ``(x1d(t0), x1d'(t0))``; zeros without one.

    The default initial state of :func:`plant_block`, and of a plant of yours
    (:func:`~tceas_ctrl.blocks.user_block` with ``role='plant'`` and states
    ``qh, qa, wh, wa``).
    """
    reference = context.get("reference")
    if reference is None:
        return [0.0] * 4
    return list(reference.evaluate(t0)[:4])


def plant_rates(t, x, u, c, xp):
    """Kernel of the plant block: ``(qh', qa', wh', wa')`` for constants `c` (PlantConstants)."""
    qh, qa, wh, wa = x
    uh, ua, Tfh, Tfa, dh, da, fc, fs = u
    ah, aa = accelerations(qh, wh, wa, uh, ua, fc - dh - Tfh, fs - da - Tfa, c, xp)
    return (wh, wa, ah, aa)


def plant_block(plant_params=None, name="plant"):
    """The TCEAS plant as a python-control block.

    Parameters
    ----------
    plant_params : PlantParams, optional
        Physical parameters; the paper's if omitted.
    name : str, optional
        Block name (default ``'plant'``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``uh, ua`` (V), friction torques ``Tfh, Tfa``, disturbance
        torques ``dh, da`` and actuator modelling errors ``fc, fs`` (all N m);
        states and outputs ``qh, qa`` (rad), ``wh, wa`` (rad/s).

    Notes
    -----
    The dynamics are ``M qddot = K u - C qdot - G - Tf + [fc - dh, fs - da]``,
    i.e. the paper's ``D = [(fc - dh)/M11, (fs - da)/M22]`` formed inside
    the block from the torques. The initial state defaults to the
    reference's angle and speed at ``t0`` (see :func:`tceas_ctrl.initial_state`).

    Examples
    --------
    >>> plant = plant_block()
    >>> plant.input_labels[:4], plant.state_labels
    (['uh', 'ua', 'Tfh', 'Tfa'], ['qh', 'qa', 'wh', 'wa'])
    """
    params = instance_or_default("plant_params", plant_params, PlantParams)
    c = plant_constants(params)

    def update(t, x, u):
        return plant_rates(t, x, u, c, SCALAR)

    # outputs are the states: no feedthrough
    return make_block(Kernel(update=update, jit=JitForm(update=plant_rates, constants=c)),
                      PLANT_INPUTS, PLANT_STATES, PLANT_STATES, name,
                      "plant", feedthrough=False, initial_state=on_reference,
                      state_kinds=("angle", "angle", "speed", "speed"), params=params)
