"""The digital controller's sample step, traced from the kernels the simulations run.

:func:`digital_step` reads the digital diagram of a
:class:`~tceas_ctrl.SampledLoop` (encoder, speed estimator, controller,
adaptation, delay, voltage limit) into its program
(:func:`tceas_ctrl.program.loop_program`) and traces that program on CasADi
symbols (:func:`tceas_ctrl.symbolic.loop_step`): one sample, ``(x, u, r, p)
-> (x+, y)``, with

* ``x`` the controller's states (estimator, estimates, delay line), ``x+``
  their next values;
* ``u`` what it samples of the plant (``qh qa``, and ``wh wa`` with the exact
  speed estimator);
* ``r`` the command ``xdh xda vdh vda adh ada`` (an input: a drive gets it
  from its trajectory generator);
* ``p`` the blocks' numbers, each named after the field of the kernel's
  constants it fills (``controller_k1h``, ``adaptation_gamma_0``, ...), its
  default the toolbox's value. A block whose kernel branches on a number
  (the encoder on its step, a flag that selects code) is traced with its
  numbers: they are fixed in the generated code, and listed as such.

The same kernels run the simulations (Python, numba) and are traced here, so
a change to a kernel changes the generated code.
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["DigitalStep", "Parameter", "digital_step", "REFERENCE_INPUTS"]

#: The command, as the step reads it (rad, rad/s, rad/s^2).
REFERENCE_INPUTS = ("xdh", "xda", "vdh", "vda", "adh", "ada")


@dataclass(frozen=True)
class Parameter:
    """One number of the generated code: its C name, default value, block and whether it is tunable."""

    name: str
    value: float
    block: str
    tunable: bool


@dataclass(frozen=True)
class DigitalStep:
    """One sample of a digital controller, traced.

    Attributes
    ----------
    function : casadi.Function
        ``(t, x, u, y_time, P) -> (x_next, y)`` (:func:`tceas_ctrl.symbolic.loop_step`).
    Ts : float
        Sample time, s.
    state_labels, input_labels, output_labels : tuple of str
        Of ``x``, ``u`` (sampled plant signals) and ``y``.
    reference_labels : tuple of str
        Of ``y_time``: :data:`REFERENCE_INPUTS`.
    parameters : tuple of Parameter
        One per entry of ``P``, in order.
    initial_state : numpy.ndarray
        ``x`` at the start, as :func:`tceas_ctrl.sampled_initial_state` gives
        it for the plant starting on the command.
    fixed_blocks : tuple of str
        Blocks traced with their numbers.
    description : dict
        What the controller is: controller, rate, delay, encoder, estimator,
        limits (for the generated README).
    """

    function: object
    Ts: float
    state_labels: tuple
    input_labels: tuple
    output_labels: tuple
    reference_labels: tuple
    parameters: tuple
    initial_state: np.ndarray
    fixed_blocks: tuple
    description: dict

    @property
    def defaults(self):
        """``P``: every parameter's default value, in order."""
        return np.array([p.value for p in self.parameters], dtype=float)

    def evaluate(self, x, u, r, P=None):
        """``(x_next, y)`` as arrays, evaluated by CasADi (for tests)."""
        P = self.defaults if P is None else P
        x_next, y = self.function(0.0, np.asarray(x, float), np.asarray(u, float),
                                  np.asarray(r, float), np.asarray(P, float))
        return np.asarray(x_next).reshape(-1), np.asarray(y).reshape(-1)


def _names(value, prefix, out):
    """Append ``(name, number, flag)`` for every number of `value`, in the packing order of ``P``.

    A flag (a boolean: it selects code) keeps its slot but is not a parameter.
    """
    if isinstance(value, tuple):
        fields = getattr(type(value), "_fields", None)
        for i, item in enumerate(value):
            _names(item, f"{prefix}_{fields[i] if fields else i}", out)
    elif isinstance(value, np.ndarray):
        for i, item in enumerate(value.ravel()):
            out.append((f"{prefix}_{i}", float(item), False))
    else:
        out.append((prefix, float(value), isinstance(value, (bool, np.bool_))))
    return out


def c_identifier(text):
    """A label as a C identifier: ``thetahat[0]`` -> ``thetahat_0``."""
    name = "".join(ch if ch.isalnum() else "_" for ch in text)
    while "__" in name:
        name = name.replace("__", "_")
    return name.strip("_")


def digital_step(loop):
    """Trace the digital controller of `loop`: a :class:`DigitalStep`.

    Parameters
    ----------
    loop : SampledLoop
        From :func:`tceas_ctrl.sampled_loop`, with the paper's reference
        (its command becomes an input) and an encoder without seeded noise
        (a drive's noise is its own).

    Raises
    ------
    TypeError
        For something else than a SampledLoop.
    ValueError
        For a loop whose digital blocks cannot be traced (encoder noise, a
        block without a compiled form), naming the block; ImportError without
        CasADi (the ``[fast]`` extra).
    """
    from ..jit_loop import packed_blocks
    from ..program import loop_program
    from ..symbolic import loop_step
    from ..wiring import SampledLoop, sampled_initial_state

    if not isinstance(loop, SampledLoop):
        raise TypeError(f"loop = {loop!r} is not allowed: must be a SampledLoop "
                        "(tceas_ctrl.sampled_loop)")
    if loop.params.encoder_noise:
        raise ValueError(f"encoder_noise = {loop.params.encoder_noise!r} is not allowed for "
                         "generated code: the simulated noise is drawn from a seed; a drive's "
                         "own encoder brings its noise (use 0)")
    program = loop_program(loop.digital)
    function, time_outputs, fixed = loop_step(program)
    reference = [b for b, block in enumerate(program.blocks)
                 if set(block.outputs) & set(time_outputs)]
    labels = _block_output_labels(loop.digital, program)
    ref_labels = tuple(labels[k] for k in time_outputs)
    if ref_labels != REFERENCE_INPUTS:
        raise ValueError(f"the digital diagram's blocks of time alone provide {ref_labels}, "
                         f"not the command {REFERENCE_INPUTS}: only the reference may be one")
    parameters = []
    fixed_names = []
    for b in packed_blocks(program):
        block = program.blocks[b]
        numbers = _names(block.kernel.jit.constants, block.name, [])
        tunable = b not in fixed and b not in reference
        if b in fixed:
            fixed_names.append(block.name)
        for name, value, flag in numbers:
            parameters.append(Parameter(c_identifier(name), value, block.name, tunable and not flag))
    seen = set()
    for p in parameters:
        if p.name in seen:
            raise ValueError(f"two numbers of the digital diagram are both named {p.name!r}")
        seen.add(p.name)
    _, x0 = sampled_initial_state(loop)
    d = loop.params
    description = {
        "loop": loop.name, "rate": d.rate, "Ts": d.Ts, "delay_samples": d.delay_samples,
        "encoder_bits": d.encoder_bits, "speed_estimator": d.speed_estimator,
        "voltage_limit": d.voltage_limit, "slew_limit": d.slew_limit,
    }
    return DigitalStep(function, d.Ts, tuple(program.state_labels), tuple(program.input_labels),
                       tuple(program.output_labels), ref_labels, tuple(parameters),
                       np.asarray(x0, dtype=float), tuple(fixed_names), description)


def _block_output_labels(sys, program):
    """The signal name of every stacked block output ``y<k>`` of `program`."""
    labels = {}
    for b, block in enumerate(program.blocks):
        for j, k in enumerate(block.outputs):
            labels[k] = sys.syslist[b].output_labels[j]
    return labels
