"""The block diagram: the one place where the blocks are wired into closed loops.

::

                 +-----------+  xd vd ad   +------------+  uh ua   +-------+  qh qa wh wa
                 | reference |------------>| controller |--------->| plant |------+----->
                 +-----------+             +------------+          +-------+      |
                                             ^   ^   | z2h z2a       ^   ^  ^     |
                           thetahat[0..5]    |   |   v               |   |  |     |
                                      +------------+  qh wh wa      |   |  |     |
                                      | adaptation |<---------------+---|--|-----+
                                      +------------+                 |   |  |
                                      +----------+  Tfh Tfa          |   |  |  wh wa
                                      | friction |-------------------+   |  +---------
                                      +----------+                       |
                                      +-------------+  dh da fc fs       |
                                      | disturbance |--------------------+
                                      +-------------+

Every signal has one name; :func:`control.interconnect` connects an output to
every input of the same name.
"""

import control as ct

from ._validation import check_choice, instance_or_default
from .blocks import (CONTROL_INPUTS, DISTURBANCE_TORQUES, ERRORS, FRICTION_TORQUES,
                     PLANT_STATES, REFERENCE_SIGNALS, THETA_HAT, adaptation_block,
                     controller_block, disturbance_block, plant_block, reference_block,
                     tanh_friction_block)
from .laws.tracking import VARIANTS, Variant
from .params import FrictionParams, PlantParams

__all__ = ["closed_loop", "LOOP_OUTPUTS"]

#: Outputs of every closed loop built by :func:`closed_loop` (plus ``thetahat[i]``
#: for the adaptive controllers).
LOOP_OUTPUTS = (PLANT_STATES + REFERENCE_SIGNALS + ERRORS + CONTROL_INPUTS
                + FRICTION_TORQUES + DISTURBANCE_TORQUES)


def _check_block(name, block, outputs):
    if not isinstance(block, ct.NonlinearIOSystem):
        raise TypeError(f"{name} = {block!r} is not allowed: must be a "
                        "control.NonlinearIOSystem block")
    missing = [s for s in outputs if s not in block.output_labels]
    if missing:
        raise ValueError(f"{name} block {block.name!r} lacks the output(s) {missing}; its "
                         f"outputs are {block.output_labels}")


def closed_loop(controller="ARSTC", reference="positioning", disturbance=None, *,
                friction=None, plant_params=None, friction_params=None, gains=None,
                adaptation_params=None, controller_model=None, controller_friction=None,
                name=None):
    """Wire reference, controller, adaptation, plant, friction and disturbance.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'} or Variant
        The controller (spec section 7). ARSTC and ARC get an adaptation block.
    reference : {'positioning', 'servo'}, ReferenceSignal, callable or block
        The command: the paper's signals, any ReferenceSignal, a callable
        ``t -> (xd, vd, ad)``, or a block with outputs ``xdh ... ada``.
    disturbance : control.NonlinearIOSystem or list of them, optional
        A block, or blocks, providing ``dh, da, fc, fs``; their inputs (if
        any) are connected by name (e.g. ``qh``), as for the road blocks of
        :func:`tceas_ctrl.blocks.road_disturbance`. None: all four are zero.
    friction : control.NonlinearIOSystem, optional
        The plant's friction block (inputs ``wh, wa``, outputs ``Tfh, Tfa``);
        the tanh model with `friction_params` if omitted.
    plant_params : PlantParams, optional
        The true plant; the paper's values if omitted.
    friction_params : FrictionParams, optional
        The true plant friction (tanh model); the paper's values if omitted.
    gains : ControllerGains, optional
        Controller gains; the paper's if omitted.
    adaptation_params : AdaptationParams, optional
        ``Gamma``, box and ``theta_hat(0)``; the paper's if omitted.
    controller_model : PlantParams, optional
        The model the controller and the adaptive law believe; the true
        plant if omitted (exact model knowledge, as in the paper).
    controller_friction : FrictionParams, optional
        The friction shape rates the controller knows; the true ones if
        omitted.
    name : str, optional
        Name of the loop; ``'<controller>_loop'`` if omitted.

    Returns
    -------
    control.InterconnectedSystem
        No inputs. States ``plant_qh, plant_qa, plant_wh, plant_wa``, then
        ``adaptation_thetahat[0..5]`` (ARSTC, ARC), then the states of any
        friction or disturbance block (a vehicle: ``vehicle_z`` ...). Outputs :data:`LOOP_OUTPUTS`, then
        ``thetahat[0..5]`` for ARSTC and ARC, then the hull signals
        ``hull_*`` if a vehicle block is in the loop.

    Raises
    ------
    ValueError
        For an unknown controller name, or a block that lacks the signals
        it must provide or needs a signal no block provides.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning")
    >>> loop.state_labels[:4]
    ['plant_qh', 'plant_qa', 'plant_wh', 'plant_wa']
    """
    variant = controller if isinstance(controller, Variant) else VARIANTS[
        check_choice("controller", controller, tuple(VARIANTS))]
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name = {name!r} is not allowed: must be a string")
    plant_params = instance_or_default("plant_params", plant_params, PlantParams)
    friction_params = instance_or_default("friction_params", friction_params, FrictionParams)
    model = controller_model if controller_model is not None else plant_params
    shape = controller_friction if controller_friction is not None else friction_params

    if isinstance(reference, ct.InputOutputSystem):
        _check_block("reference", reference, REFERENCE_SIGNALS)
        ref = reference
    else:
        ref = reference_block(reference)
    if friction is None:
        friction = tanh_friction_block(friction_params)
    _check_block("friction", friction, FRICTION_TORQUES)
    if disturbance is None:
        disturbance = disturbance_block()
    disturbances = list(disturbance) if isinstance(disturbance, (list, tuple)) else [disturbance]
    for block in disturbances:
        _check_block("disturbance", block, ())
    provided = {s for b in disturbances for s in b.output_labels}
    missing = [s for s in DISTURBANCE_TORQUES if s not in provided]
    if missing:
        names = ", ".join(repr(b.name) for b in disturbances)
        raise ValueError(f"disturbance block {names} lacks the output(s) {missing}")

    blocks = [plant_block(plant_params)]
    outputs = list(LOOP_OUTPUTS)
    # hull motion, if a vehicle is in the loop
    outputs += [s for b in disturbances for s in b.output_labels if s.startswith("hull_")]
    if variant.adaptive:
        blocks.append(adaptation_block(adaptation_params, model=model, friction=shape))
        outputs += THETA_HAT
    blocks += [friction, *disturbances, ref,
               controller_block(variant, gains, model=model, friction=shape,
                                adaptation=adaptation_params)]

    names = [b.name for b in blocks]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"block name(s) {duplicated} appear twice in the loop {names}: "
                         "give the blocks distinct names")
    provided = {s for b in blocks for s in b.output_labels}
    for b in blocks:
        missing = [s for s in b.input_labels if s not in provided]
        if missing:
            raise ValueError(f"block {b.name!r} needs the input(s) {missing}, which no block "
                             f"of the loop provides; provided signals: {sorted(provided)}")
    return ct.interconnect(blocks, inputs=[], outputs=outputs,
                           name=name or f"{variant.name}_loop")
