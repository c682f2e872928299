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

This layer also knows what the blocks of a diagram are (by their role in
:class:`~tceas_ctrl.blocks.BlockInfo`, never by their name:
:func:`blocks_by_role`): where a loop
starts (:func:`initial_state`) and how its states are scaled for the
solver's tolerances (:func:`state_kinds`, :func:`absolute_tolerances`), so
that :func:`tceas_ctrl.simulate` stays a generic solver wrapper.
"""

from collections.abc import Mapping
from dataclasses import dataclass

import control as ct
import numpy as np

from ._validation import as_real, check_choice, check_range, instance_or_default
from .blocks import (COMMANDED_VOLTAGES, CONTROL_INPUTS, DELAYED_VOLTAGES, DISTURBANCE_TORQUES,
                     ERRORS, ESTIMATED_SPEEDS, FRICTION_TORQUES, MEASURED_ANGLES,
                     MEASURED_ERRORS, PLANT_STATES, REFERENCE_SIGNALS, SATURATION_FLAGS,
                     THETA_HAT, adaptation_block, block_info, controller_block, delay_block,
                     digital_adaptation_block, digital_controller_block, disturbance_block,
                     encoder_block, plant_block, reference_block, speed_estimator_block,
                     tanh_friction_block, voltage_limit_block)
from .blocks._base import ROLES, STATE_KINDS
from .blocks.contract import check_disturbances, check_role
from .blocks.controller import tracking_error_block
from .laws.tracking import VARIANTS, Variant
from .params import AdaptationParams, ControllerGains, DigitalParams, FrictionParams, PlantParams
from .signals.reference import ReferenceSignal

__all__ = ["closed_loop", "sampled_loop", "SampledLoop", "sampled_initial_state",
           "check_initial_state", "LOOP_OUTPUTS", "DIGITAL_OUTPUTS",
           "CONTINUOUS_OUTPUTS", "initial_state", "state_kinds",
           "absolute_tolerances", "blocks_of", "blocks_by_role"]

#: Outputs of every closed loop built by :func:`closed_loop` (plus ``thetahat[i]``
#: for the adaptive controllers).
LOOP_OUTPUTS = (PLANT_STATES + REFERENCE_SIGNALS + ERRORS + CONTROL_INPUTS
                + FRICTION_TORQUES + DISTURBANCE_TORQUES)
#: Outputs of the digital diagram of :func:`sampled_loop` (plus ``thetahat[i]``
#: for the adaptive controllers): the signals of every sample.
DIGITAL_OUTPUTS = (CONTROL_INPUTS + MEASURED_ANGLES + ESTIMATED_SPEEDS + COMMANDED_VOLTAGES
                   + DELAYED_VOLTAGES + SATURATION_FLAGS + MEASURED_ERRORS + REFERENCE_SIGNALS)
#: Outputs of the continuous diagram of :func:`sampled_loop` (plus ``hull_*``
#: with a vehicle).
CONTINUOUS_OUTPUTS = PLANT_STATES + FRICTION_TORQUES + DISTURBANCE_TORQUES


def closed_loop(controller="ARSTC", reference="positioning", disturbance=None, *,
                friction=None, plant=None, adaptation=None, plant_params=None,
                friction_params=None, gains=None, adaptation_params=None, controller_model=None,
                controller_friction=None, sum_disturbances=False, name=None):
    """Wire reference, controller, adaptation, plant, friction and disturbance.

    Every role takes a block of your own as well as the package's: a block
    that fits the role's contract (:mod:`tceas_ctrl.blocks.contract`, its
    signals by name) is wired as the package's blocks are.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}, Variant or block
        The controller: one of the paper's (spec section 7; ARSTC and ARC get
        an adaptation block), or a block that reads the reference ``xdh ...
        ada``, the plant's ``qh qa wh wa`` and possibly estimates
        ``thetahat[i]``, and provides ``uh, ua`` (and possibly the errors
        ``z1h z1a z2h z2a``), e.g. made by :func:`tceas_ctrl.blocks.user_block`.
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
    plant : control.NonlinearIOSystem, optional
        The plant block (inputs ``uh ua Tfh Tfa dh da fc fs``, outputs ``qh
        qa wh wa``); the paper's with `plant_params` if omitted.
    adaptation : control.NonlinearIOSystem, optional
        The block that provides the estimates ``thetahat[i]`` the controller
        reads; the paper's adaptive law if omitted and the controller reads
        estimates (ARSTC, ARC, or a block with ``thetahat[i]`` inputs). A
        controller that reads none has no adaptation.
    plant_params : PlantParams, optional
        The true plant (when `plant` is omitted) and the model of the
        paper's controller and law (unless `controller_model` is given); the
        paper's values if omitted.
    friction_params : FrictionParams, optional
        The true plant friction (tanh model); the paper's values if omitted.
    gains : ControllerGains, optional
        Gains of the paper's controller; the paper's if omitted.
    adaptation_params : AdaptationParams, optional
        ``Gamma``, box and ``theta_hat(0)`` of the paper's adaptive law; the
        paper's if omitted.
    controller_model : PlantParams, optional
        The model the paper's controller and adaptive law believe; the true
        plant if omitted (exact model knowledge, as in the paper).
    controller_friction : FrictionParams, optional
        The friction shape rates the paper's controller and law know; the
        true ones if omitted.
    sum_disturbances : bool, optional
        If True, disturbance blocks that provide the same torque are added
        (for example the road's loads and a constant ``disturbance_block``).
        False (the default): a signal with two sources is refused, since
        :func:`control.interconnect` would add them silently.
    name : str, optional
        Name of the loop; ``'<controller>_loop'`` if omitted.

    Returns
    -------
    control.InterconnectedSystem
        No inputs. States ``plant_qh, plant_qa, plant_wh, plant_wa``, then
        ``adaptation_thetahat[0..5]`` (ARSTC, ARC), then the states of any
        friction or disturbance block (a state-space vehicle: ``vehicle_z``
        ...), then the controller's. Outputs :data:`LOOP_OUTPUTS` (of the
        errors, ``z1h, z1a`` always, from a tracking-error block if the
        controller does not provide them, and ``z2h, z2a`` if it does), then
        the estimates ``thetahat[i]`` of the adaptation, then the hull
        signals ``hull_*`` if a vehicle block is in the loop.

    Raises
    ------
    ValueError
        For an unknown controller name, a block that does not fit its role
        (:class:`~tceas_ctrl.blocks.contract.ContractError`, naming the role
        and the signal), a signal no block provides, a parameter given for a
        part of the paper's loop that a block of yours replaces, or road
        loads (:func:`~tceas_ctrl.blocks.mount_load_block`) built for other
        plant parameters than `plant_params`.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning")
    >>> loop.state_labels[:4]
    ['plant_qh', 'plant_qa', 'plant_wh', 'plant_wa']
    """
    parts = _common_parts(controller, disturbance, friction, name, plant_params,
                          friction_params, controller_model, controller_friction, gains,
                          adaptation_params, sum_disturbances, adaptation, dt=0)
    ref = _reference(reference)
    check_role("reference", ref)
    blocks = [check_role("plant", plant) if plant is not None else plant_block(parts.plant_params)]
    adapt = None
    if parts.adapts:
        adapt = adaptation if adaptation is not None else adaptation_block(
            adaptation_params, controller_model=parts.model, controller_friction=parts.shape)
        blocks.append(adapt)
    if parts.variant is not None:
        control = controller_block(parts.variant, gains, controller_model=parts.model,
                                   controller_friction=parts.shape,
                                   adaptation_params=adaptation_params)
    else:
        control = controller
    blocks += [parts.friction, *parts.disturbances, ref, control]
    errors = [s for s in ERRORS if s in control.output_labels]
    if not {"z1h", "z1a"} <= set(errors):
        if {"z1h", "z1a"} & set(errors):
            raise ValueError(f"controller block {control.name!r} provides only one of z1h, z1a: "
                             "provide both tracking errors, or neither (the loop adds them)")
        blocks.append(tracking_error_block())
        errors = ["z1h", "z1a"] + errors
    outputs = [s for s in LOOP_OUTPUTS if s not in ERRORS or s in errors]
    if adapt is not None:
        outputs += [s for s in THETA_HAT if s in adapt.output_labels]
    _check_provided(blocks, summed=parts.summed)
    loop = ct.interconnect(blocks, inputs=[], outputs=outputs + parts.hull,
                           name=name or f"{parts.label}_loop")
    _record_roles(loop, {"plant": plant, "adaptation": adaptation if parts.adapts else None,
                         "controller": None if parts.variant is not None else controller,
                         "friction": parts.friction, "reference": ref},
                  parts.disturbances)
    return loop


def _record_roles(loop, blocks, disturbances=()):
    """Tell :func:`blocks_by_role` the roles of the loop's blocks that carry no BlockInfo."""
    roles = {b.name: role for role, b in blocks.items()
             if b is not None and block_info(b) is None}
    roles.update({b.name: "disturbance" for b in disturbances if block_info(b) is None})
    loop.tceas_roles = roles


@dataclass(frozen=True)
class SampledLoop:
    """A sampled-data loop: a digital diagram at ``Ts``, a continuous one, a hold between.

    Made by :func:`sampled_loop`; simulated by :func:`tceas_ctrl.simulate_sampled`.
    python-control refuses to interconnect systems of different timebases,
    so the two diagrams stay apart and the simulation closes the loop: at
    every sample ``t_k`` the digital diagram reads the plant's ``qh qa wh
    wa``, and its ``uh ua`` are held over ``[t_k, t_k + Ts)`` (a zero-order
    hold) as the continuous diagram's inputs.

    Attributes
    ----------
    digital : control.InterconnectedSystem
        Discrete-time (``dt = Ts``): reference, encoder, speed estimator,
        controller, adaptation (ARSTC, ARC), delay, voltage limit. Inputs
        ``qh qa wh wa`` (the true plant at the sample), outputs
        :data:`DIGITAL_OUTPUTS` (and ``thetahat[0..5]``).
    continuous : control.InterconnectedSystem
        Plant, friction and disturbance. Inputs ``uh ua`` (held), outputs
        :data:`CONTINUOUS_OUTPUTS` (and ``hull_*``).
    params : DigitalParams
        Rate, sensors, delay and limits.
    name : str
    """

    digital: ct.InterconnectedSystem
    continuous: ct.InterconnectedSystem
    params: DigitalParams
    name: str

    @property
    def Ts(self):
        """Sample time, s."""
        return self.params.Ts

    @property
    def reference(self):
        """The reference signal (a :class:`~tceas_ctrl.signals.ReferenceSignal`)."""
        return _reference_signal(self.digital)

    def __repr__(self):
        p = self.params
        return (f"<SampledLoop {self.name!r}: {p.rate:g} Hz, delay {p.delay_samples}, "
                f"encoder {p.encoder_bits or 'exact'}, speed {p.speed_estimator!r}, "
                f"limit {p.voltage_limit}>")


def sampled_loop(controller="ARSTC", reference="positioning", disturbance=None, *, digital=None,
                 friction=None, plant=None, adaptation=None, plant_params=None,
                 friction_params=None, gains=None, adaptation_params=None, controller_model=None,
                 controller_friction=None, sum_disturbances=False, name=None):
    """Wire the digital controller and the continuous plant of a sampled-data loop.

    The same controllers, plant, friction and disturbances as
    :func:`closed_loop` (same parameters), with the controller as it runs on
    hardware: sampled at ``digital.rate``, reading encoder angles and
    estimated speeds, its adaptive law a projected step per sample, its
    voltage delayed by whole samples and limited.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}, Variant or block
        One of the paper's, or a discrete-time block at ``dt = Ts`` that
        reads the reference ``xdh ... ada``, the measured ``qh_meas,
        qa_meas, wh_est, wa_est`` and possibly ``thetahat[i]``, and provides
        ``uh_cmd, ua_cmd`` (and possibly ``z1h_meas ... z2a_meas``); see
        :data:`~tceas_ctrl.blocks.contract.DIGITAL_CONTRACTS`.
    adaptation : control.NonlinearIOSystem, optional
        A discrete-time block at ``Ts`` providing the estimates the
        controller reads; the paper's law, one projected step per sample,
        if omitted and the controller reads estimates.
    reference, disturbance, friction, plant, plant_params, friction_params, gains,
    adaptation_params, controller_model, controller_friction, sum_disturbances, name
        As for :func:`closed_loop`. A reference given as a block must be a
        tceas-ctrl reference block (it is re-made at ``dt = Ts``) or a
        discrete-time block at ``Ts``.
    digital : DigitalParams, optional
        Rate, encoder, speed estimator, delay, limits; the defaults (10 kHz,
        exact sampled signals, no delay, no limit) if omitted.

    Returns
    -------
    SampledLoop

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.sampled_loop("ARSTC", digital=tc.DigitalParams(rate=5000, encoder_bits=18))
    >>> loop.digital.dt, loop.continuous.input_labels
    (0.0002, ['uh', 'ua'])
    """
    digital = instance_or_default("digital", digital, DigitalParams)
    Ts = digital.Ts
    parts = _common_parts(controller, disturbance, friction, name, plant_params,
                          friction_params, controller_model, controller_friction, gains,
                          adaptation_params, sum_disturbances, adaptation, dt=Ts)
    ref = _reference(reference, dt=Ts)
    if ref.dt != Ts:
        raise ValueError(f"reference block {ref.name!r} has dt = {ref.dt!r}: the digital "
                         f"controller runs at Ts = {Ts!r}")
    check_role("reference", ref, dt=Ts)
    cont_blocks = [check_role("plant", plant) if plant is not None
                   else plant_block(parts.plant_params), parts.friction, *parts.disturbances]
    _check_provided(cont_blocks, external=CONTROL_INPUTS, summed=parts.summed)
    continuous = ct.interconnect(cont_blocks, inputs=list(CONTROL_INPUTS),
                                 outputs=list(CONTINUOUS_OUTPUTS) + parts.hull,
                                 name=f"{name or parts.label}_continuous")
    _record_roles(continuous, {"plant": plant, "friction": parts.friction},
                  parts.disturbances)

    if parts.variant is not None:
        control = digital_controller_block(parts.variant, gains, controller_model=parts.model,
                                           controller_friction=parts.shape,
                                           adaptation_params=adaptation_params,
                                           digital=digital)
    else:
        control = controller
    dig_blocks = [ref, encoder_block(digital), speed_estimator_block(digital), control]
    outputs = [s for s in DIGITAL_OUTPUTS
               if s not in MEASURED_ERRORS or s in control.output_labels]
    adapt = None
    if parts.adapts:
        adapt = adaptation if adaptation is not None else digital_adaptation_block(
            adaptation_params, controller_model=parts.model, controller_friction=parts.shape,
            digital=digital)
        dig_blocks.append(adapt)
        outputs += [s for s in THETA_HAT if s in adapt.output_labels]
    dig_blocks += [delay_block(digital), voltage_limit_block(digital)]
    _check_provided(dig_blocks, external=PLANT_STATES)
    inputs = [s for s in PLANT_STATES if any(s in b.input_labels for b in dig_blocks)]
    digital_diagram = ct.interconnect(dig_blocks, inputs=inputs, outputs=outputs,
                                      name=f"{name or parts.label}_digital", dt=Ts)
    _record_roles(digital_diagram, {"controller": None if parts.variant is not None
                                    else controller, "adaptation": adaptation,
                                    "reference": ref})
    return SampledLoop(digital_diagram, continuous, digital,
                       name or f"{parts.label}_sampled_loop")


@dataclass(frozen=True)
class _Parts:
    """The checked parts of a loop that :func:`closed_loop` and :func:`sampled_loop` share.

    ``variant`` is the paper's controller (None for a block of the user's),
    ``label`` the controller's name, ``adapts`` whether the loop has an
    adaptation block, ``hull`` the ``hull_*`` outputs, ``summed`` the
    signals that may be summed.
    """

    variant: object
    label: str
    adapts: bool
    plant_params: PlantParams
    model: PlantParams
    shape: FrictionParams
    disturbances: list
    friction: object
    hull: list
    summed: dict


def _controller_choice(controller, dt):
    """``(variant, None)`` for one of the paper's controllers, ``(None, block)`` for a block."""
    if isinstance(controller, Variant):
        return controller, None
    if isinstance(controller, str):
        return VARIANTS[check_choice("controller", controller, tuple(VARIANTS))], None
    if isinstance(controller, ct.InputOutputSystem):
        return None, check_role("controller", controller, dt=dt)
    raise TypeError(f"controller = {controller!r} is not allowed: must be one of "
                    + ", ".join(repr(v) for v in VARIANTS)
                    + ", a Variant, or a control.NonlinearIOSystem block")


def _common_parts(controller, disturbance, friction, name, plant_params, friction_params,
                  controller_model, controller_friction, gains, adaptation_params,
                  sum_disturbances, adaptation=None, dt=0):
    """The checked :class:`_Parts` of a loop (the friction block is the tanh one by default)."""
    variant, block = _controller_choice(controller, dt)
    if gains is not None and not isinstance(gains, ControllerGains):
        raise TypeError(f"gains = {gains!r} is not allowed: must be a ControllerGains "
                        "(tceas_ctrl.ControllerGains(...), or ControllerGains.from_dict)")
    if variant is not None:
        label, reads_estimates = variant.name, variant.adaptive
        if gains is not None and not variant.nonlinear_robust and gains.robust != "linear":
            raise ValueError(f"gains.robust = {gains.robust!r} is given but {variant.name} has "
                             "no nonlinear robust term: use robust='linear' (k2s is ignored "
                             "too)")
    else:
        label = block.name
        reads_estimates = any(s in THETA_HAT for s in block.input_labels)
        if gains is not None:
            raise ValueError("gains is given but the controller is the block "
                             f"{block.name!r}: gains configure the paper's controllers; set "
                             "your block's own parameters instead")
    if adaptation is not None:
        check_role("adaptation", adaptation, dt=dt)
        if not reads_estimates:
            raise ValueError(f"adaptation block {adaptation.name!r} is given but the "
                             f"controller {label!r} reads no estimates thetahat[i]: leave it "
                             "out, or give a controller that reads them")
    paper_law = reads_estimates and adaptation is None
    uses_box = variant is not None and gains is not None and gains.robust != "linear"
    if adaptation_params is not None and not (paper_law or uses_box):
        raise ValueError(f"adaptation_params is given but {label} has no adaptive "
                         "law of the paper's (and no nonlinear robust term that uses its box): "
                         "leave it out")
    for argument, value in (("controller_model", controller_model),
                            ("controller_friction", controller_friction)):
        if value is not None and variant is None and not paper_law:
            raise ValueError(f"{argument} is given but neither the controller {label!r} nor "
                             "the adaptation is the paper's, which are what it configures: "
                             "leave it out")
    if name is not None and not isinstance(name, str):
        raise TypeError(f"name = {name!r} is not allowed: must be a string")
    plant_params = instance_or_default("plant_params", plant_params, PlantParams)
    friction_params = instance_or_default("friction_params", friction_params, FrictionParams)
    # checked here so that an error names the user's argument, not the law's
    instance_or_default("controller_model", controller_model, PlantParams)
    instance_or_default("controller_friction", controller_friction, FrictionParams)
    model = controller_model if controller_model is not None else plant_params
    shape = controller_friction if controller_friction is not None else friction_params
    if disturbance is None:
        disturbance = disturbance_block()
    disturbances = list(disturbance) if isinstance(disturbance, (list, tuple)) else [disturbance]
    check_disturbances(disturbances)
    for block_ in disturbances:
        info = block_info(block_)
        loads_plant = info.extra.get("plant_params") if info is not None else None
        if loads_plant is not None and loads_plant != plant_params:
            raise ValueError(
                f"disturbance block {block_.name!r} was built for other plant parameters than "
                "the loop's plant_params: build it with the same ones, e.g. "
                "road_disturbance(..., plant_params=plant_params)")
    if friction is None:
        friction = tanh_friction_block(friction_params)
    check_role("friction", friction)
    if not isinstance(sum_disturbances, bool):
        raise TypeError(f"sum_disturbances = {sum_disturbances!r} is not allowed: must be True "
                        "or False")
    hull = [s for b in disturbances for s in b.output_labels if s.startswith("hull_")]
    summed = {"signals": DISTURBANCE_TORQUES if sum_disturbances else (),
              "blocks": {b.name for b in disturbances}}
    return _Parts(variant, label, reads_estimates, plant_params, model, shape, disturbances,
                  friction, hull, summed)


def _reference(reference, dt=0):
    if isinstance(reference, ct.InputOutputSystem):
        # the timebase is checked by the caller: ours is re-made at Ts below
        check_role("reference", reference,
                   dt=reference.dt if ct.isdtime(reference, strict=True) else 0)
        if dt and not ct.isdtime(reference, strict=True):
            info = block_info(reference)
            if info is None or info.role != "reference":
                raise ValueError(f"reference block {reference.name!r} is continuous-time: a "
                                 "digital controller needs a reference signal, or a "
                                 f"discrete-time block with dt = {dt!r}")
            return reference_block(info.params, name=reference.name, dt=dt)
        return reference
    return reference_block(reference, dt=dt)


def _check_provided(blocks, external=(), summed=None):
    """Distinct block names, one source per signal (but `summed`), every input provided."""
    names = [b.name for b in blocks]
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"block name(s) {duplicated} appear twice in the loop {names}: "
                         "give the blocks distinct names")
    summed = summed or {"signals": (), "blocks": set()}
    drivers = {}
    for b in blocks:
        for signal in b.output_labels:
            drivers.setdefault(signal, []).append(b.name)
    for signal, names in drivers.items():
        if len(names) > 1 and not (signal in summed["signals"]
                                   and set(names) <= summed["blocks"]):
            # control.interconnect would add them silently
            raise ValueError(f"signal {signal!r} is an output of the blocks {names}: each "
                             "signal must have one source; to add disturbances, pass "
                             "sum_disturbances=True (or give one block whose output is "
                             "their sum)")
    provided = {s for b in blocks for s in b.output_labels} | set(external)
    for b in blocks:
        missing = [s for s in b.input_labels if s not in provided]
        if missing:
            raise ValueError(f"block {b.name!r} needs the input(s) {missing}, which no block "
                             f"of the loop provides; provided signals: {sorted(provided)}")


def blocks_of(sys):
    """The blocks of a diagram (``[sys]`` for a lone block)."""
    return list(getattr(sys, "syslist", [sys]))


def blocks_by_role(sys, role):
    """The blocks of `sys` that have `role`, with their BlockInfo and states (never by name).

    Parameters
    ----------
    sys : control.InputOutputSystem
        A diagram (its blocks in order), or a lone block.
    role : str or tuple of str
        A role of :data:`~tceas_ctrl.blocks.ROLES`, or several.

    Returns
    -------
    list of (block, BlockInfo or None, slice)
        In the diagram's order; the slice indexes the block's states in the
        state vector of `sys`. A block that carries no BlockInfo (a user's
        ``ct.nlsys``) has the role :func:`closed_loop` gave it when it wired
        it (``sys.tceas_roles``), and None for its BlockInfo; in a diagram
        wired by hand it has no role.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning")
    >>> [(b.name, states) for b, info, states in blocks_by_role(loop, "adaptation")]
    [('adaptation', slice(4, 10, None))]
    """
    roles = {check_choice("role", r, ROLES) for r in ((role,) if isinstance(role, str) else role)}
    given = getattr(sys, "tceas_roles", {})
    found, start = [], 0
    for block in blocks_of(sys):
        info = block_info(block)
        if (info.role if info is not None else given.get(block.name)) in roles:
            found.append((block, info, slice(start, start + block.nstates)))
        start += block.nstates
    return found


class _BlockReference:
    """Evaluate a static reference block that is not one of ours."""

    def __init__(self, block):
        self.block = block
        self._index = [block.output_labels.index(s) for s in ("xdh", "xda", "vdh", "vda")]

    def evaluate(self, t):
        y = np.asarray(self.block.output(t, [], []), dtype=float)
        return tuple(float(y[i]) for i in self._index)


def _reference_signal(sys):
    """The signal of the block that provides the reference, if any."""
    ours = [info for _, info, _ in blocks_by_role(sys, "reference")
            if info is not None and isinstance(info.params, ReferenceSignal)]
    if ours:
        return ours[0].params
    for b in blocks_of(sys):
        if {"xdh", "xda", "vdh", "vda"} <= set(b.output_labels):
            if b.nstates or b.ninputs:
                raise ValueError(f"the reference block {b.name!r} has states or inputs, so "
                                 "the plant's initial state cannot be read from it: pass X0")
            return _BlockReference(b)
    return None


def initial_state(sys, t0=0.0, theta_hat0=None):
    """Default initial state of a loop built from tceas-ctrl blocks.

    The plant starts on the reference (``q = x1d(t0)``, ``qdot = x1d'(t0)``,
    so ``z1 = z2 = 0``), the adaptation at ``theta_hat(0)`` (its
    :class:`~tceas_ctrl.params.AdaptationParams` default, or `theta_hat0`),
    a state-space vehicle on its periodic steady state under the loop's road
    (no start-up transient), any other state (LuGre bristles) at zero.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A loop from :func:`tceas_ctrl.closed_loop`, or one wired by hand from
        the blocks of :mod:`tceas_ctrl.blocks`.
    t0 : float, optional
        Start time, s.
    theta_hat0 : array_like, shape (6,), optional
        Overrides the adaptation block's initial estimate.

    Returns
    -------
    ndarray, shape (sys.nstates,)

    Raises
    ------
    ValueError
        If a block with states carries no default (pass ``X0`` to
        :func:`tceas_ctrl.simulate` then), the reference block has states or
        inputs, `theta_hat0` is given to a loop without an adaptation block,
        or lies outside the box.
    """
    if not isinstance(sys, ct.InputOutputSystem):
        raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
    t0 = as_real("t0", t0)
    if theta_hat0 is not None and not blocks_by_role(sys, "adaptation"):
        raise ValueError(f"theta_hat0 = {theta_hat0!r} is given but {sys.name!r} has no "
                         "adaptation block (ARSC has none)")
    return _initial_of(sys, t0, {"reference": _reference_signal(sys), "theta_hat0": theta_hat0})


def _initial_of(sys, t0, context):
    """The default initial states of the blocks of `sys`, concatenated."""
    roads = blocks_by_role(sys, "road")
    context = {"road": roads[0][1] if roads else None, **context}
    x0 = []
    for b in blocks_of(sys):
        if b.nstates == 0:
            continue
        info = block_info(b)
        if info is None:
            raise ValueError(f"block {b.name!r} has {b.nstates} states but no default initial "
                             "state: pass X0 to simulate")
        x0 += list(info.initial_state(t0, context))
    return np.array(x0, dtype=float)


def sampled_initial_state(loop, t0=0.0, theta_hat0=None):
    """Default initial states of a :class:`SampledLoop`: ``(continuous, digital)``.

    The plant starts on the reference, as in :func:`initial_state`; the
    speed estimator on the first measured angles and the reference's speed;
    the adaptation at ``theta_hat(0)`` (or `theta_hat0`); the delay line and
    a slew limiter on the first command, as if the controller had held it
    before the start (no start-up kick from an empty delay line).

    Returns
    -------
    x_continuous : ndarray, shape (loop.continuous.nstates,)
    x_digital : ndarray, shape (loop.digital.nstates,)
    """
    if not isinstance(loop, SampledLoop):
        raise TypeError(f"loop = {loop!r} is not allowed: must be a SampledLoop "
                        "(tceas_ctrl.sampled_loop)")
    t0 = as_real("t0", t0)
    if theta_hat0 is not None and not blocks_by_role(loop.digital, "adaptation"):
        raise ValueError(f"theta_hat0 = {theta_hat0!r} is given but {loop.name!r} has no "
                         "adaptation block (ARSC has none)")
    context = {"reference": loop.reference, "theta_hat0": theta_hat0}
    xc = _initial_of(loop.continuous, t0, context)
    plant = dict(zip(PLANT_STATES, xc[:4]))
    encoder = blocks_by_role(loop.digital, "encoder")[0][1]
    context["measured"] = list(encoder.kernel.output(t0, (), (plant["qh"], plant["qa"])))
    y = loop.digital.output(t0, _initial_of(loop.digital, t0, context),
                            [plant[s] for s in loop.digital.input_labels])
    context["command"] = [float(y[loop.digital.output_labels.index(s)])
                          for s in COMMANDED_VOLTAGES]
    return xc, _initial_of(loop.digital, t0, context)


def check_initial_state(sys, x0, name="X0"):
    """Check a given initial state against what the blocks allow.

    The estimates of an adaptation block must lie in its box
    ``[theta_min, theta_max]`` (as ``theta_hat0`` must): outside it the
    projection's property P1 does not hold from the start.

    Raises
    ------
    ValueError
        Naming the entry of `x0`, its state and the box.
    """
    for _, info, states in blocks_by_role(sys, "adaptation"):
        if info is None or not isinstance(info.params, AdaptationParams):
            continue            # a user's law: its own box, if any
        lo, hi = info.params.theta_min, info.params.theta_max
        for i, k in enumerate(range(states.start, states.stop)):
            value = float(x0[k])
            if not lo[i] <= value <= hi[i]:
                raise ValueError(
                    f"{name}[{k}] ({sys.state_labels[k]}) = {value!r} is not allowed: an "
                    f"estimate must lie in [theta_min, theta_max] = [{lo[i]!r}, {hi[i]!r}]")


def _state_facts(sys):
    """``(kinds, scales)`` of every state of `sys`."""
    kinds, scales = [], []
    for block in blocks_of(sys):
        info = block_info(block)
        if info is not None:
            kinds += info.state_kinds
            scales += info.tolerance_scales
            continue
        for label in block.state_labels:   # not ours: classify by state name alone
            base = label.rsplit("_", 1)[-1]
            kinds.append("angle" if base in ("qh", "qa") else
                         "speed" if base in ("wh", "wa") else "other")
            scales.append(1.0)
    return kinds, scales


def state_kinds(sys):
    """Kind of every state of `sys`, for per-state tolerances.

    Plant states are ``'angle'`` (``qh, qa``) or ``'speed'`` (``wh, wa``),
    adaptation states ``'estimate'``, vehicle states ``'vehicle'``, any other
    ``'other'``, as each block's :class:`~tceas_ctrl.blocks.BlockInfo`
    declares; a block that is not tceas-ctrl's is classified by its state
    names alone.
    """
    return _state_facts(sys)[0]


def absolute_tolerances(sys, atol):
    """Per-state absolute tolerances of `sys` from a scalar, an array or a dict.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
    atol : float, array_like or dict
        A dict maps the kinds of :func:`state_kinds` (``'angle'``,
        ``'speed'``, ``'estimate'``, ``'vehicle'``, ``'other'``) to
        tolerances; every kind present in `sys` must be given. The
        ``'estimate'`` entry is per unit of ``Gamma``: estimate ``i`` gets
        ``atol['estimate'] * Gamma_i``, a tolerance on the integrated
        adaptation function ``theta_hat_i / Gamma_i``. The roundoff of ``z2``
        reaches ``theta_hat'`` multiplied by ``Gamma``, so a fixed tolerance
        would fall below that noise for a large ``Gamma``.

    Returns
    -------
    ndarray, shape (sys.nstates,)
    """
    if isinstance(atol, Mapping):
        unknown = set(atol) - set(STATE_KINDS)
        if unknown:
            raise ValueError(f"atol keys {sorted(unknown)} are not allowed: use "
                             + ", ".join(repr(k) for k in STATE_KINDS))
        values = []
        for label, kind, scale in zip(sys.state_labels, *_state_facts(sys)):
            if kind not in atol:
                raise ValueError(f"atol has no entry {kind!r}, needed for state {label!r}")
            values.append(scale * check_range(f"atol[{kind!r}]", atol[kind], 0.0,
                                              low_open=True))
        return np.array(values)
    if np.ndim(atol) == 0:
        return np.full(sys.nstates, check_range("atol", atol, 0.0, low_open=True))
    values = np.asarray(atol, dtype=float)
    if values.shape != (sys.nstates,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError(f"atol has shape {values.shape}: must be a positive scalar, a dict, "
                         f"or {sys.nstates} positive values")
    return values
