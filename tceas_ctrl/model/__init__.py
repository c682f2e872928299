"""Pure model math of the plant: no python-control inside.

* :mod:`~tceas_ctrl.model.cylinder`: electric-cylinder geometry of the
  elevation axis;
* :mod:`~tceas_ctrl.model.mechanics`: ``M, K, C, G``, forward dynamics and
  energies;
* :mod:`~tceas_ctrl.model.friction`: tanh friction and its regressor, and
  the alternative Coulomb-viscous and LuGre models;
* :mod:`~tceas_ctrl.model.vehicle`: the carrying vehicle (road -> hull);
* :mod:`~tceas_ctrl.model.mount_loads`: hull motion -> torques on the axes.

The block wrappers in :mod:`tceas_ctrl.blocks` call the scalar kernels of
these modules; users call the array functions re-exported here.
"""

from .cylinder import (hinge_distance, kinematic_ratio, kinematic_ratio_derivative,
                       motor_angle, rod_extension)
from .friction import (CoulombViscousAxis, LuGreAxis, axis_friction_torque,
                       friction_regressor, friction_torque, lugre_bristle_rate, lugre_torque)
from .mount_loads import MountLoads, mount_torques
from .vehicle import VehicleParams, vehicle_matrices
from .mechanics import (damping_power, forward_dynamics, kinetic_energy, matrices,
                        plant_constants, potential_energy)

__all__ = [
    "hinge_distance", "rod_extension", "motor_angle", "kinematic_ratio",
    "kinematic_ratio_derivative",
    "matrices", "forward_dynamics", "kinetic_energy", "potential_energy", "damping_power",
    "plant_constants",
    "axis_friction_torque", "friction_torque", "friction_regressor",
    "CoulombViscousAxis", "LuGreAxis", "lugre_bristle_rate", "lugre_torque",
    "VehicleParams", "vehicle_matrices", "MountLoads", "mount_torques",
]
