"""Road disturbance blocks: road profile, vehicle, and the loads it puts on the axes.

::

    +------+  road_1L ... road_4R  +---------+  hull_*  +-------------+  dh da fc fs
    | road |---------------------->| vehicle |--------->| mount_loads |------------->
    +------+                       +---------+          +-------------+
                                                          ^  qh qa (from the plant)

* :func:`road_block`: the ISO 8608 profile under each of the eight wheels
  (:class:`~tceas_ctrl.signals.road.RoadProfile`), the wheel at ``x_j``
  reading the road at ``speed * t + x_j``: rear axles see what the front
  axle saw ``(x_front - x_j) / speed`` earlier.
* :func:`vehicle_block`: the linear heave-pitch-roll model of
  :mod:`tceas_ctrl.model.vehicle` (a :class:`control.StateSpace`, which is a
  ``NonlinearIOSystem``); it starts on its periodic steady state, computed
  from the road's harmonics, so a run has no start-up transient.
* :func:`road_vehicle_block`: road and vehicle in one block with no states:
  nothing feeds back into the vehicle, so once it is on its periodic steady
  state its hull motion is the sum of its steady-state responses to the
  road's harmonics, ``Re sum_i H(j w_i) U_i exp(j w_i t)``. It equals
  :func:`road_block` wired to :func:`vehicle_block` to the solver's
  tolerance (a test checks it), and saves the solver 22 states.
* :func:`mount_load_block`: the torques of :mod:`tceas_ctrl.model.mount_loads`;
  it takes the plant's angles ``qh, qa``.

:func:`road_disturbance` builds them consistently; pass the list to
:func:`tceas_ctrl.closed_loop` as ``disturbance``.
"""

import control as ct
import numpy as np

from .._validation import check_choice, instance_or_default
from ..backend import ARRAY
from ..model.mount_loads import MountLoads, mount_load_torques
from ..model.vehicle import (HULL_SIGNALS, ROAD_SIGNALS, VEHICLE_STATES, VehicleParams,
                             vehicle_matrices, wheel_positions)
from ..params import PlantParams
from ..signals.road import RoadProfile
from .disturbance import _on_grid, _signal
from ._base import (DISTURBANCE_TORQUES, BlockInfo, JitForm, Kernel, make_block,
                    state_space_form)

__all__ = ["road_block", "vehicle_block", "road_vehicle_block", "mount_load_block",
           "road_disturbance", "harmonic_sum_outputs", "mount_load_outputs"]


def harmonic_sum_outputs(t, x, u, k, xp):
    """Compiled kernel of a harmonic sum ``Re sum_i G[:, i] exp(j w_i t)``, as an array.

    `k` is ``(Re G, Im G, w)``, ``G`` flattened row by row; the same sum as
    :class:`_HarmonicSum`, one output at a time (a test compares them).
    """
    re, im, w = k
    n = w.size
    rows = re.size // n
    out = np.zeros(rows)
    for i in range(n):
        c = xp.cos(w[i] * t)
        s = xp.sin(w[i] * t)
        for j in range(rows):
            out[j] += re[j * n + i] * c - im[j * n + i] * s
    return out


def mount_load_outputs(t, x, u, k, xp):
    """Compiled kernel of the mount loads with constant actuator errors: ``k = (loads, fc, fs)``."""
    qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc = u
    dh, da = mount_load_torques(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc, k[0], xp)
    return (dh, da, k[1], k[2])

_HULL_INPUTS = ("hull_z_acc", "hull_pitch", "hull_pitch_acc", "hull_roll", "hull_roll_acc")
_CHUNK = 2048      # time points per chunk of a vectorized harmonic sum (bounds its memory)
# ... and of the sum on equally spaced times: its tables stay in the cache (measured, 200
# harmonics: 0.62 s for 200 001 times with 512, 3.4 s with 2048; on 2026-12-21, 200 001
# times 0.19 s with 256 or 512, 10 001 times 16 ms with 256 against 19 to 24 ms with 512)
_UNIFORM_CHUNK = 256


class _HarmonicSum:
    """``y(t) = Re sum_i G[:, i] exp(j w_i t)`` for floats (cached per t) and arrays."""

    def __init__(self, G, omega):
        self.G, self.omega = np.asarray(G, dtype=complex), np.asarray(omega, dtype=float)
        self._Gr, self._Gi = self.G.real.copy(), self.G.imag.copy()
        self._last = (None, None)    # python-control asks up to three times per t

    def __call__(self, t):
        last_t, last_y = self._last
        if t != last_t:
            last_y = (self.G @ np.exp(1j * self.omega * t)).real.tolist()
            self._last = (t, last_y)
        return last_y

    def kernel(self):
        """The sum as the kernel of a block with no inputs and no states."""
        jit = JitForm(output=harmonic_sum_outputs,
                      constants=(self._Gr.reshape(-1), self._Gi.reshape(-1), self.omega))
        return Kernel(output=lambda t, x, u: self(t), output_many=lambda t, x, u: self.many(t),
                      jit=jit)

    def many(self, t):
        t = np.asarray(t, dtype=float).reshape(-1)
        out = np.empty((self.G.shape[0], t.size))
        if t.size > _CHUNK and _uniform(t):
            return self._many_uniform(t, out)
        for start in range(0, t.size, _CHUNK):
            phase = np.outer(self.omega, t[start:start + _CHUNK])
            out[:, start:start + _CHUNK] = self._Gr @ np.cos(phase) - self._Gi @ np.sin(phase)
        return out

    def _many_uniform(self, t, out):
        """The sum on equally spaced times, with two trigonometric tables instead of one per time.

        ``cos(w (t_c + j d)) = cos(w t_c) cos(w j d) - sin(w t_c) sin(w j d)``
        (and the same for sin): the tables of ``w j d`` serve every chunk,
        each chunk starting from its own ``t_c``, so rounding does not
        accumulate. Measured: 8x faster than a cosine and a sine per time
        and harmonic on the 200 001 stage times of a 10 s run at 10 kHz (0.6 s against
        4.8 s, on a loaded day).
        """
        d = (t[-1] - t[0]) / (t.size - 1)
        phase = np.outer(self.omega, d * np.arange(_UNIFORM_CHUNK))
        cos_step, sin_step = np.cos(phase), np.sin(phase)
        for start in range(0, t.size, _UNIFORM_CHUNK):
            n = min(_UNIFORM_CHUNK, t.size - start)
            wt = self.omega * (t[0] + start * d)
            c0, s0 = np.cos(wt)[:, None], np.sin(wt)[:, None]
            cos_block = c0 * cos_step[:, :n] - s0 * sin_step[:, :n]
            sin_block = s0 * cos_step[:, :n] + c0 * sin_step[:, :n]
            out[:, start:start + n] = self._Gr @ cos_block - self._Gi @ sin_block
        return out


def _uniform(t):
    """Whether `t` is ``t[0] + d k`` to rounding (a fixed-step integrator's stage times)."""
    d = (t[-1] - t[0]) / (t.size - 1)
    if not d > 0.0:
        return False
    ideal = t[0] + d * np.arange(t.size)
    return bool(np.max(np.abs(t - ideal)) <= 1e-12 * max(1.0, float(np.max(np.abs(t)))))


def road_block(road_profile=None, *, vehicle_params=None, name="road"):
    """Road heights under the eight wheels as a block with no inputs.

    Parameters
    ----------
    road_profile : RoadProfile, optional
        Default: class E, seed 0.
    vehicle_params : VehicleParams, optional
        Speed and wheel positions.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Outputs ``road_1L, road_1R, ..., road_4R`` (m). Its
        ``block.tceas`` holds the profile (``params``) and, in ``extra``, the
        ``vehicle_params`` and ``harmonics(t0)`` (the complex amplitudes per wheel,
        used for the vehicle's steady state).
    """
    profile = instance_or_default("road_profile", road_profile, RoadProfile)
    vehicle = instance_or_default("vehicle_params", vehicle_params, VehicleParams)
    pos = wheel_positions(vehicle)
    amps, k, _ = profile.harmonics(0)
    side = np.array([0 if y > 0 else 1 for y in pos[:, 1]])
    # phase offset of each harmonic at each wheel: k_i x_j + phi_{side(j), i}
    offsets = np.outer(pos[:, 0], k) + profile.phases[side]
    omega = k * vehicle.speed

    heights = _HarmonicSum(amps * np.exp(1j * offsets), omega)   # (8, n) phasors

    def harmonics(t0):
        """Complex amplitudes ``U[j, i]`` with road_j(t) = Re sum_i U[j, i] e^{i w_i (t - t0)}."""
        return amps * np.exp(1j * (omega * t0 + offsets)), omega

    return make_block(heights.kernel(), (), ROAD_SIGNALS, (), name, "road", feedthrough=False,
                      params=profile,
                      extra={"vehicle_params": vehicle, "harmonics": harmonics})


def vehicle_block(vehicle_params=None, name="vehicle"):
    """The vehicle model as a linear block: road heights in, hull motion out.

    Parameters
    ----------
    vehicle_params : VehicleParams, optional
    name : str, optional

    Returns
    -------
    control.StateSpace
        Inputs :data:`~tceas_ctrl.model.vehicle.ROAD_SIGNALS`, outputs
        ``hull_z, hull_pitch, hull_roll, hull_z_acc, hull_pitch_acc,
        hull_roll_acc``, 22 states.
    """
    vehicle = instance_or_default("vehicle_params", vehicle_params, VehicleParams)
    A, B, C, D = vehicle_matrices(vehicle)
    block = ct.ss(A, B, C, D, inputs=list(ROAD_SIGNALS), outputs=list(HULL_SIGNALS),
                  states=list(VEHICLE_STATES), name=name)

    def initial(t0, context):
        road = context.get("road")
        if road is None:
            return [0.0] * A.shape[0]
        U, omega = road.extra["harmonics"](t0)             # (8, n), (n,)
        return _steady_state(A, B, U, omega).sum(axis=1).real.tolist()

    def update(t, x, u):
        return (A @ np.asarray(x) + B @ np.asarray(u)).tolist()

    def output(t, x, u):
        return (C @ np.asarray(x) + D @ np.asarray(u)).tolist()

    def output_many(t, x, u):
        return C @ np.asarray(x) + D @ np.asarray(u)

    # D = 0 (the road reaches the hull through the wheels): no feedthrough, so the
    # compiled loop evaluates it first and passes zero inputs to its output
    block.tceas = BlockInfo(role="vehicle", kernel=Kernel(output, update, output_many,
                                                          state_space_form(A, B, C, D)),
                            feedthrough=bool(np.any(D)), initial_state=initial,
                            state_kinds=("vehicle",) * A.shape[0],
                            tolerance_scales=(1.0,) * A.shape[0], params=vehicle)
    return block


def _steady_state(A, B, U, omega):
    """Complex state amplitudes ``X[:, i] = (j w_i I - A)^-1 B U[:, i]`` of the periodic response.

    With the road ``Re sum_i U[:, i] e^{j w_i (t - t0)}`` the vehicle's
    steady state is ``x(t) = Re sum_i X[:, i] e^{j w_i (t - t0)}``.
    """
    eye = np.eye(A.shape[0])
    return np.column_stack([np.linalg.solve(1j * w * eye - A, B @ U[:, i])
                            for i, w in enumerate(omega)])


def road_vehicle_block(road_profile=None, *, vehicle_params=None, name="road_vehicle"):
    """Road and vehicle in closed form: the hull's periodic steady-state motion.

    Parameters
    ----------
    road_profile : RoadProfile, optional
        Default: class E, seed 0.
    vehicle_params : VehicleParams, optional
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        No inputs, no states; outputs ``hull_z, hull_pitch, hull_roll,
        hull_z_acc, hull_pitch_acc, hull_roll_acc``, equal to
        :func:`road_block` wired to :func:`vehicle_block` started on its
        steady state (which :func:`tceas_ctrl.initial_state` does).

    Notes
    -----
    Valid because nothing feeds back into the road or the vehicle (the
    actuators' reactions on the hull are neglected, see the theory page).
    For a diagram where something does feed back, use the state-space
    :func:`vehicle_block`.
    """
    road = road_block(road_profile, vehicle_params=vehicle_params)
    vehicle = road.tceas.extra["vehicle_params"]
    A, B, C, D = vehicle_matrices(vehicle)
    U, omega = road.tceas.extra["harmonics"](0.0)
    X = _steady_state(A, B, U, omega)
    hull = _HarmonicSum(C @ X + D @ U, omega)         # y = Re sum_i (C X_i + D U_i) e^{j w_i t}

    return make_block(hull.kernel(), (), HULL_SIGNALS, (), name, "vehicle", feedthrough=False,
                      params=vehicle, extra={"road_profile": road.tceas.params})


def mount_load_block(plant_params=None, *, vehicle_params=None, fc=0.0, fs=0.0,
                     name="mount_loads"):
    """Disturbance torques on the axes from the hull's motion.

    Parameters
    ----------
    plant_params : PlantParams, optional
        The true plant (masses and lengths of the elevating part).
    vehicle_params : VehicleParams, optional
        Mount position.
    fc, fs : float or callable, optional
        Actuator modelling errors passed through (N m), constants or
        ``t -> float``; zero by default.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``qh, qa, hull_z_acc, hull_pitch, hull_pitch_acc, hull_roll,
        hull_roll_acc``; outputs ``dh, da, fc, fs``.
    """
    loads = MountLoads(instance_or_default("plant_params", plant_params, PlantParams),
                       instance_or_default("vehicle_params", vehicle_params, VehicleParams))
    torques = loads.torques
    f_fc, f_fs = _signal("fc", fc), _signal("fs", fs)

    def output(t, x, u):
        qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc = u
        dh, da = torques(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc)
        return (dh, da, f_fc(t), f_fs(t))

    def output_many(t, x, u):
        dh, da = torques(*u, xp=ARRAY)
        return (dh, da, _on_grid(f_fc, t), _on_grid(f_fs, t))

    jit = None if callable(fc) or callable(fs) else JitForm(
        output=mount_load_outputs, constants=(loads.constants, f_fc(0.0), f_fs(0.0)))
    return make_block(Kernel(output=output, output_many=output_many, jit=jit),
                      ("qh", "qa") + _HULL_INPUTS, DISTURBANCE_TORQUES, (), name, "disturbance",
                      feedthrough=True, params=loads, extra={"plant_params": loads.plant_params})


def road_disturbance(road_class="E", seed=0, *, plant_params=None, vehicle_params=None,
                     n_bins=200, coherence=0.5, scale=1.0, fc=0.0, fs=0.0,
                     vehicle_model="closed_form"):
    """The road blocks, consistent with one another.

    Parameters
    ----------
    road_class : {'A', ..., 'H'}, optional
        ISO 8608 class; default 'E' (the paper's).
    seed : int, optional
        Seed of the road profile.
    plant_params : PlantParams, optional
        The true plant (must be the loop's; :func:`tceas_ctrl.closed_loop`
        checks it).
    vehicle_params : VehicleParams, optional
        Default: the documented heavy 8x8 at 30 km/h.
    n_bins, coherence, scale : optional
        See :class:`~tceas_ctrl.signals.road.RoadProfile`.
    fc, fs : float or callable, optional
        Actuator modelling errors.
    vehicle_model : {'closed_form', 'state_space'}, optional
        ``'closed_form'`` (default): :func:`road_vehicle_block`, the hull's
        steady-state motion with no states; ``'state_space'``: the road and
        the 22-state vehicle, :func:`road_block` and :func:`vehicle_block`.
        Both give the same loads to the solver's tolerance.

    Returns
    -------
    list of control.NonlinearIOSystem
        ``[road_vehicle, mount_loads]`` or ``[road, vehicle, mount_loads]``,
        for ``closed_loop(..., disturbance=road_disturbance())``.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance(seed=3))
    >>> loop.nstates
    10
    >>> blocks = tc.blocks.road_disturbance(seed=3, vehicle_model="state_space")
    >>> tc.closed_loop("ARSTC", "positioning", blocks).nstates
    32
    """
    model = check_choice("vehicle_model", vehicle_model, ("closed_form", "state_space"))
    vehicle = instance_or_default("vehicle_params", vehicle_params, VehicleParams)
    profile = RoadProfile(road_class, seed=seed, n_bins=n_bins, coherence=coherence,
                          scale=scale)
    loads = mount_load_block(plant_params, vehicle_params=vehicle, fc=fc, fs=fs)
    if model == "closed_form":
        return [road_vehicle_block(profile, vehicle_params=vehicle), loads]
    return [road_block(profile, vehicle_params=vehicle), vehicle_block(vehicle), loads]
