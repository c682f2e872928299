"""What a block must be to take a role in the diagram: its signals, their units, its timebase.

Every role of the block diagram (reference, controller, adaptation, plant,
friction, disturbance) is a contract on signal names: the inputs a block of
that role may read, the outputs it must provide and those it may provide.
:func:`tceas_ctrl.closed_loop` and :func:`tceas_ctrl.sampled_loop` take a
block for any role and check it with :func:`check_role`, so a block written
by a user is wired exactly as the package's own: by name, through
:func:`control.interconnect`.

The continuous loop (:func:`~tceas_ctrl.closed_loop`) and the digital
diagram of the sampled loop (:func:`~tceas_ctrl.sampled_loop`) differ only
for the controller and the adaptation: on hardware these read the encoder's
angles and the estimated speeds (``qh_meas``, ``wh_est``, ...) and command
``uh_cmd, ua_cmd``, at ``dt = Ts``.

Examples
--------
>>> CONTRACTS["controller"].required_outputs
('uh', 'ua')
>>> SIGNAL_UNITS["Tfh"]
'N m'
"""

from dataclasses import dataclass

import control as ct

from ._base import (COMMANDED_VOLTAGES, CONTROL_INPUTS, DELAYED_VOLTAGES, DISTURBANCE_TORQUES,
                    ERRORS, ESTIMATED_SPEEDS, FRICTION_TORQUES, MEASURED_ANGLES,
                    MEASURED_ERRORS, PLANT_INPUTS, PLANT_STATES, REFERENCE_SIGNALS,
                    SATURATION_FLAGS, THETA_HAT)

__all__ = ["RoleContract", "ContractError", "CONTRACTS", "DIGITAL_CONTRACTS", "SIGNAL_UNITS",
           "RESERVED_SIGNALS", "check_role", "check_disturbances"]

#: Unit of every signal of the diagrams.
SIGNAL_UNITS = {
    **{s: "rad" for s in ("xdh", "xda", "qh", "qa", "z1h", "z1a") + MEASURED_ANGLES
       + ("z1h_meas", "z1a_meas")},
    **{s: "rad/s" for s in ("vdh", "vda", "wh", "wa", "z2h", "z2a") + ESTIMATED_SPEEDS
       + ("z2h_meas", "z2a_meas")},
    **{s: "rad/s^2" for s in ("adh", "ada")},
    **{s: "V" for s in CONTROL_INPUTS + COMMANDED_VOLTAGES + DELAYED_VOLTAGES},
    **{s: "N m" for s in FRICTION_TORQUES + DISTURBANCE_TORQUES},
    **{s: "as theta_i (N m, or N m s/rad for the viscous terms)" for s in THETA_HAT},
    **{s: "1 (a flag)" for s in SATURATION_FLAGS},
}


class ContractError(ValueError):
    """A block does not fit the role it is given: a missing or extra signal, a wrong timebase.

    Attributes
    ----------
    role : str
    block : str
        The block's name.
    signal : str or None
        The signal at fault (None for a timebase).
    """

    def __init__(self, role, block, signal, message):
        self.role, self.block, self.signal = role, block, signal
        super().__init__(message)


@dataclass(frozen=True)
class RoleContract:
    """The signals of one role.

    Attributes
    ----------
    role : str
    inputs : tuple of str
        The signals a block of this role may read (any subset).
    required_inputs : tuple of str
        Those it must read.
    required_outputs : tuple of str
        The signals it must provide.
    optional_outputs : tuple of str
        Those it may provide besides.
    meaning : str
        What the role does, one line.
    """

    role: str
    inputs: tuple
    required_inputs: tuple
    required_outputs: tuple
    optional_outputs: tuple
    meaning: str

    @property
    def outputs(self):
        """Every output a block of this role may have."""
        return self.required_outputs + self.optional_outputs


#: Contracts of the continuous loop of :func:`tceas_ctrl.closed_loop` (and of the
#: continuous diagram of :func:`tceas_ctrl.sampled_loop`: plant, friction, disturbance).
CONTRACTS = {
    "reference": RoleContract(
        "reference", (), (), REFERENCE_SIGNALS, (),
        "the command: angle, speed and acceleration of each axis, functions of time"),
    "controller": RoleContract(
        "controller", REFERENCE_SIGNALS + PLANT_STATES + THETA_HAT, (), CONTROL_INPUTS, ERRORS,
        "the voltages from the command and the measured states (and estimates, if it adapts)"),
    "adaptation": RoleContract(
        "adaptation", REFERENCE_SIGNALS + PLANT_STATES + ERRORS + CONTROL_INPUTS, (), (),
        THETA_HAT, "the friction estimates the controller reads (at least one)"),
    "plant": RoleContract(
        "plant", PLANT_INPUTS, CONTROL_INPUTS, PLANT_STATES, (),
        "the two axes: voltages, friction and disturbance torques in, angles and speeds out"),
    "friction": RoleContract(
        "friction", PLANT_STATES + CONTROL_INPUTS, (), FRICTION_TORQUES, (),
        "the friction torques of the two axes, from their speeds (and angles)"),
    "disturbance": RoleContract(
        "disturbance", PLANT_STATES, (), (), DISTURBANCE_TORQUES,
        "the disturbance torques and modelling errors; several blocks may share the four, and "
        "pass signals of their own between them (a road, a vehicle, its mount loads)"),
}

#: Contracts of the digital diagram of :func:`tceas_ctrl.sampled_loop` (at ``dt = Ts``).
DIGITAL_CONTRACTS = {
    "reference": CONTRACTS["reference"],
    "controller": RoleContract(
        "controller", REFERENCE_SIGNALS + MEASURED_ANGLES + ESTIMATED_SPEEDS + THETA_HAT, (),
        COMMANDED_VOLTAGES, MEASURED_ERRORS,
        "the commanded voltages from the command, the encoder's angles and the estimated "
        "speeds, once per sample"),
    "adaptation": RoleContract(
        "adaptation", REFERENCE_SIGNALS + MEASURED_ANGLES + ESTIMATED_SPEEDS + MEASURED_ERRORS
        + COMMANDED_VOLTAGES, (), (), THETA_HAT,
        "the friction estimates, one step per sample (at least one)"),
}

#: Signals that belong to a role: no other block may provide them, and a
#: disturbance block may read only the plant's among them.
RESERVED_SIGNALS = frozenset(
    REFERENCE_SIGNALS + PLANT_STATES + CONTROL_INPUTS + FRICTION_TORQUES + DISTURBANCE_TORQUES
    + ERRORS + THETA_HAT + MEASURED_ANGLES + ESTIMATED_SPEEDS + COMMANDED_VOLTAGES
    + DELAYED_VOLTAGES + SATURATION_FLAGS + MEASURED_ERRORS)


def _listed(signals):
    return ", ".join(signals) if signals else "none"


def _check_timebase(role, block, dt):
    """A continuous block for ``dt = 0``, one at `dt` for a digital diagram."""
    if dt == 0:
        if ct.isdtime(block, strict=True):
            raise ContractError(role, block.name, None,
                                f"{role} block {block.name!r} is discrete-time (dt = "
                                f"{block.dt!r}): this diagram is continuous; give a "
                                "discrete-time controller to tceas_ctrl.sampled_loop")
    elif block.dt != dt and not (block.dt is None or block.dt is True):
        kind = "continuous-time" if block.dt == 0 else f"at dt = {block.dt!r}"
        raise ContractError(role, block.name, None,
                            f"{role} block {block.name!r} is {kind}: the digital diagram "
                            f"runs at Ts = {dt!r} s; build the block with dt = {dt!r}")


def check_role(role, block, dt=0):
    """Check that `block` can take `role`: its signals, and its timebase.

    Parameters
    ----------
    role : str
        A key of :data:`CONTRACTS`.
    block : control.NonlinearIOSystem
    dt : float, optional
        0 for the continuous loop; the sample time ``Ts`` for the digital
        diagram of a sampled loop (the controller and adaptation then follow
        :data:`DIGITAL_CONTRACTS`).

    Returns
    -------
    control.NonlinearIOSystem
        `block`.

    Raises
    ------
    TypeError
        If `block` is not a :class:`control.NonlinearIOSystem`.
    ContractError
        A :class:`ValueError` in one line that names the role, the block and
        the signal: an input the role may not read, a required input or
        output missing, an output the role may not provide, or the wrong
        timebase.

    Examples
    --------
    >>> import control as ct
    >>> pd = ct.nlsys(None, lambda t, x, u, p: [u[0] - u[1], 0.0], inputs=["xdh", "qh"],
    ...               outputs=["uh", "ub"], name="pd")
    >>> check_role("controller", pd)
    Traceback (most recent call last):
    ...
    tceas_ctrl.blocks.contract.ContractError: controller block 'pd': output 'ub' is not a signal a controller provides (it must provide uh, ua and may provide z1h, z1a, z2h, z2a)
    """
    contracts = CONTRACTS if dt == 0 else {**CONTRACTS, **DIGITAL_CONTRACTS}
    if role not in contracts or role == "disturbance":
        allowed = [r for r in contracts if r != "disturbance"]
        raise ValueError(f"role = {role!r} is not allowed: must be one of {allowed} (the "
                         "disturbance blocks are checked together, by check_disturbances)")
    if not isinstance(block, ct.NonlinearIOSystem):
        raise TypeError(f"{role} = {block!r} is not allowed: must be a "
                        "control.NonlinearIOSystem block (or a name)")
    contract = contracts[role]
    name = block.name
    for signal in block.input_labels:
        if signal not in contract.inputs:
            raise ContractError(role, name, signal,
                                f"{role} block {name!r}: input {signal!r} is not a signal a "
                                f"{role} may read (allowed: {_listed(contract.inputs)})")
    for signal in contract.required_inputs:
        if signal not in block.input_labels:
            raise ContractError(role, name, signal,
                                f"{role} block {name!r} lacks the input {signal!r} (a {role} "
                                f"must read {_listed(contract.required_inputs)})")
    for signal in block.output_labels:
        if signal not in contract.outputs:
            may = (f" and may provide {_listed(contract.optional_outputs)}"
                   if contract.optional_outputs and contract.required_outputs else "")
            must = (f"must provide {_listed(contract.required_outputs)}"
                    if contract.required_outputs
                    else f"may provide {_listed(contract.optional_outputs)}")
            raise ContractError(role, name, signal,
                                f"{role} block {name!r}: output {signal!r} is not a signal a "
                                f"{role} provides (it {must}{may})")
    for signal in contract.required_outputs:
        if signal not in block.output_labels:
            raise ContractError(role, name, signal,
                                f"{role} block {name!r} lacks the output {signal!r} (a {role} "
                                f"must provide {_listed(contract.required_outputs)})")
    if not block.output_labels:
        raise ContractError(role, name, None, f"{role} block {name!r} has no outputs (a "
                            f"{role} provides some of {_listed(contract.outputs)})")
    _check_timebase(role, block, dt)
    return block


def check_disturbances(blocks):
    """Check the disturbance blocks together: the four torques provided, no signal of another role.

    Disturbance blocks may pass signals of their own between them (a road
    profile to a vehicle, the vehicle's motion to its mount loads); among the
    signals of the roles (:data:`RESERVED_SIGNALS`) they read only the
    plant's states and provide only the disturbance torques.

    Raises
    ------
    TypeError
        For an item that is not a :class:`control.NonlinearIOSystem`.
    ContractError
        Naming the block and the signal.
    """
    for block in blocks:
        if not isinstance(block, ct.NonlinearIOSystem):
            raise TypeError(f"disturbance = {block!r} is not allowed: must be a "
                            "control.NonlinearIOSystem block, or a list of them")
        _check_timebase("disturbance", block, 0)
    for block in blocks:
        for signal in block.output_labels:
            if signal in RESERVED_SIGNALS and signal not in DISTURBANCE_TORQUES:
                raise ContractError("disturbance", block.name, signal,
                                    f"disturbance block {block.name!r}: output {signal!r} is a "
                                    "signal of another role (a disturbance provides "
                                    f"{_listed(DISTURBANCE_TORQUES)} and signals of its own)")
        for signal in block.input_labels:
            if signal in RESERVED_SIGNALS and signal not in PLANT_STATES:
                raise ContractError("disturbance", block.name, signal,
                                    f"disturbance block {block.name!r}: input {signal!r} is not "
                                    "a signal a disturbance may read (of the loop's signals: "
                                    f"{_listed(PLANT_STATES)})")
    provided = {s for b in blocks for s in b.output_labels}
    for signal in DISTURBANCE_TORQUES:
        if signal not in provided:
            names = ", ".join(repr(b.name) for b in blocks)
            raise ContractError("disturbance", names, signal,
                                f"disturbance block {names} lacks the output {signal!r} (the "
                                f"disturbance blocks together provide "
                                f"{_listed(DISTURBANCE_TORQUES)})")
    return list(blocks)
