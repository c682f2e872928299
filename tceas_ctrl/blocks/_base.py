"""Signal names shared by the blocks, and the one place blocks are created.

Every block is a :class:`control.NonlinearIOSystem` whose functions close
over their own parameter objects. None of them uses python-control's
``params`` mechanism: python-control merges ``params`` across an
interconnect, so two blocks with a parameter of the same name would silently
share one value. A block built here has ``params == {}``; to change a value,
build a new block.

Each block also carries ``tceas_role`` (what it is, for
:func:`tceas_ctrl.initial_state`) and ``tceas_initial_state``, a function
``(t0, context) -> list`` giving its default initial state; ``context`` maps
``'reference'`` to the loop's reference signal, ``'road'`` to its road block
and ``'theta_hat0'`` to a requested initial estimate (each None if absent).
"""

import control as ct

__all__ = []

#: Outputs of a reference block: angle, speed and acceleration per axis.
REFERENCE_SIGNALS = ("xdh", "xda", "vdh", "vda", "adh", "ada")
#: States (and outputs) of the plant.
PLANT_STATES = ("qh", "qa", "wh", "wa")
#: Friction torques (N m), outputs of a friction block.
FRICTION_TORQUES = ("Tfh", "Tfa")
#: Disturbance torques and actuator modelling errors (N m).
DISTURBANCE_TORQUES = ("dh", "da", "fc", "fs")
#: Control voltages (V).
CONTROL_INPUTS = ("uh", "ua")
#: Inputs of the plant.
PLANT_INPUTS = CONTROL_INPUTS + FRICTION_TORQUES + DISTURBANCE_TORQUES
#: Tracking errors z1 = x1 - x1d (rad) and second errors z2 = x2 - alpha1 (rad/s).
ERRORS = ("z1h", "z1a", "z2h", "z2a")
#: Friction estimates, in the order of :data:`tceas_ctrl.params.THETA_NAMES`.
THETA_HAT = tuple(f"thetahat[{i}]" for i in range(6))


def _zeros(n):
    def initial(t0, context):
        return [0.0] * n
    return initial


def make_block(update, output, inputs, outputs, states, name, role, initial_state=None):
    """Create a NonlinearIOSystem with named signals, empty params and our tags."""
    kwargs = {"states": list(states)} if states else {}   # static: leave states unset
    block = ct.nlsys(update, output, inputs=list(inputs), outputs=list(outputs), name=name,
                     params={}, **kwargs)
    block.tceas_role = role
    block.tceas_initial_state = initial_state or _zeros(len(states or ()))
    return block
