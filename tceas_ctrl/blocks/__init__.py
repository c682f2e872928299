"""The python-control blocks of the block diagram, one module per block.

* ``reference``: :func:`reference_block`, -> ``xdh xda vdh vda adh ada``;
* ``controller``: :func:`controller_block`, reference, ``qh qa wh wa``,
  ``thetahat`` -> ``uh ua z1h z1a z2h z2a``;
* ``adaptation``: :func:`adaptation_block`, ``qh wh wa z2h z2a`` ->
  ``thetahat[0..5]`` (states);
* ``plant``: :func:`plant_block`, ``uh ua Tfh Tfa dh da fc fs`` -> ``qh qa wh wa``;
* ``friction``: :func:`tanh_friction_block` (and Coulomb-viscous, LuGre),
  ``wh wa`` -> ``Tfh Tfa``;
* ``disturbance``: :func:`disturbance_block`, -> ``dh da fc fs``;
* ``road``: :func:`road_disturbance`, road -> vehicle -> mount loads ->
  ``dh da fc fs`` (road and vehicle in closed form by default,
  :func:`road_vehicle_block`).
* ``digital``: the digital controller's discrete-time blocks at ``dt = Ts``:
  :func:`encoder_block`, :func:`speed_estimator_block`,
  :func:`digital_controller_block`, :func:`digital_adaptation_block`,
  :func:`delay_block`, :func:`voltage_limit_block`.

Every block carries one :class:`BlockInfo` (``block.tceas``, read with
:func:`block_info`): its role, parameters, law, default initial state, kinds
of state, and its :class:`Kernel` for the compiled loop of
:mod:`tceas_ctrl.engine`.

* ``user``: :func:`user_block`, your own block from plain functions
  ``f(t, x, u, params, xp)``, which python-control, numba and CasADi run;
* ``contract``: the signals each role reads and provides
  (:data:`CONTRACTS`), checked by :func:`check_role`.

Signals with the same name are connected by :func:`control.interconnect`;
:func:`tceas_ctrl.closed_loop` does that wiring in one place, and takes a
block of yours for any role.
"""

from ._base import (COMMANDED_VOLTAGES, CONTROL_INPUTS, DELAYED_VOLTAGES, DISTURBANCE_TORQUES,
                    ERRORS, ESTIMATED_SPEEDS, FRICTION_TORQUES, MEASURED_ANGLES,
                    MEASURED_ERRORS, PLANT_INPUTS, PLANT_STATES, REFERENCE_SIGNALS, ROLES,
                    SATURATION_FLAGS, STATE_KINDS, THETA_HAT, BlockInfo, IgnoredParamsWarning,
                    Kernel, block_info)
from .adaptation import adaptation_block
from .contract import CONTRACTS, DIGITAL_CONTRACTS, SIGNAL_UNITS, ContractError, check_role
from .controller import controller_block, tracking_error_block
from .digital import (delay_block, digital_adaptation_block, digital_controller_block,
                      encoder_block, speed_estimator_block, voltage_limit_block)
from .disturbance import disturbance_block
from .friction import coulomb_viscous_friction_block, lugre_friction_block, tanh_friction_block
from .plant import plant_block
from .reference import reference_block
from .road import (mount_load_block, road_block, road_disturbance, road_vehicle_block,
                   vehicle_block)
from .user import params_type, user_block

__all__ = [
    "plant_block", "tanh_friction_block", "coulomb_viscous_friction_block",
    "lugre_friction_block", "reference_block", "controller_block", "adaptation_block",
    "disturbance_block", "road_block", "vehicle_block", "road_vehicle_block", "mount_load_block",
    "road_disturbance", "BlockInfo", "Kernel", "block_info", "IgnoredParamsWarning", "ROLES", "STATE_KINDS",
    "REFERENCE_SIGNALS", "PLANT_STATES", "PLANT_INPUTS", "FRICTION_TORQUES",
    "DISTURBANCE_TORQUES", "CONTROL_INPUTS", "ERRORS", "THETA_HAT",
    "encoder_block", "speed_estimator_block", "digital_controller_block",
    "digital_adaptation_block", "delay_block", "voltage_limit_block", "MEASURED_ANGLES",
    "ESTIMATED_SPEEDS", "COMMANDED_VOLTAGES", "DELAYED_VOLTAGES", "SATURATION_FLAGS",
    "MEASURED_ERRORS", "user_block", "params_type", "tracking_error_block", "CONTRACTS",
    "DIGITAL_CONTRACTS", "SIGNAL_UNITS", "ContractError", "check_role",
]
