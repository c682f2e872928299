"""One run of a campaign: a draw of the uncertain quantities, one controller.

:func:`draw_values` gives every draw its own random stream
(``numpy.random.SeedSequence(seed).spawn(draws)``), so draw ``i`` is the same
whatever the number of draws run before it, the executor or the order; all
controllers run on the same draw (a paired comparison). :func:`execute_task`
runs the loop of one (draw, controller) and returns one row of
``runs.csv``; a run that fails (invalid drawn parameters, a solver failure,
an unstable loop) returns its row with status ``failed`` and the cause.
"""

import time

import numpy as np

from ..params import AxisFriction, ControllerGains, DigitalParams, FrictionParams, PlantParams

__all__ = ["draw_values", "execute_task", "METRIC_COLUMNS", "OUTCOME_COLUMNS", "row_columns"]

#: Result columns of ``runs.csv`` (mrad; V; s).
METRIC_COLUMNS = ("Me_h", "Ae_h", "Se_h", "Me_a", "Ae_a", "Se_a", "umax_h", "umax_a")


#: What happened in the run (:mod:`tceas_ctrl.outcomes`): the share of samples at the
#: voltage limit and the peak commanded voltages (NaN for a continuous run).
OUTCOME_COLUMNS = ("limited_share", "peak_command_h", "peak_command_a")


def row_columns(spec):
    """All columns of ``runs.csv`` for `spec`, in order.

    ``status`` is the run's outcome (:data:`tceas_ctrl.outcomes.OUTCOMES`):
    'ok', 'saturated', 'limit-cycle', 'unstable' (the simulation diverged) or
    'failed' (the run could not be made); ``cause`` says why.
    """
    return ("draw", "controller", *spec.quantities, *METRIC_COLUMNS, *OUTCOME_COLUMNS,
            "wall_s", "status", "cause")


def draw_values(spec):
    """``[{quantity: value}]``, one dict per draw, reproducible from ``spec.seed``."""
    children = np.random.SeedSequence(spec.seed).spawn(spec.draws)
    draws = []
    for child in children:
        rng = np.random.default_rng(child)
        draws.append({name: spec.uncertain[name].sample(rng) for name in spec.quantities})
    return draws


def _relative(params, prefix, values):
    changes = {name.split(".", 1)[1]: getattr(params, name.split(".", 1)[1]) * (1.0 + e)
               for name, e in values.items() if name.startswith(prefix + ".")}
    return params.replace(**changes) if changes else params


def _friction(values):
    nominal = FrictionParams()
    axes = {}
    for axis in ("h", "a"):
        base = getattr(nominal, axis)
        changes = {name.rsplit(".", 1)[1]: getattr(base, name.rsplit(".", 1)[1]) * (1.0 + e)
                   for name, e in values.items() if name.startswith(f"friction.{axis}.")}
        axes[axis] = AxisFriction(**{**base.to_dict(), **changes})
    return FrictionParams(**axes)


def build(spec, values, controller):
    """The loop of one run: a closed loop, or a sampled loop for the digital implementation."""
    from ..blocks.road import road_disturbance
    from ..controllers import controller_block, is_user_controller
    from ..model.vehicle import VehicleParams
    from ..wiring import closed_loop, sampled_loop

    plant = _relative(PlantParams(), "plant", values)
    model = _relative(plant, "model", values)
    friction = _friction(values)
    vehicle = VehicleParams(speed=values["road.speed"] / 3.6) if "road.speed" in values \
        else VehicleParams()
    road = road_disturbance(values.get("road.class", "E"), seed=int(values.get("road.seed", 0)),
                            plant_params=plant, vehicle_params=vehicle)
    digital = None if spec.implementation == "continuous" else DigitalParams.from_dict(
        spec.digital)
    if is_user_controller(controller):
        # your controller gets the drawn model (if its function takes it), the true plant
        # and friction; the gain scale is the paper's controllers' (yours has its own)
        block = controller_block(controller, controller_model=model, digital=digital)
        common = dict(plant_params=plant, friction_params=friction)
        if digital is None:
            return closed_loop(block, spec.reference, road, **common)
        return sampled_loop(block, spec.reference, road, digital=digital, **common)
    common = dict(plant_params=plant, friction_params=friction, controller_model=model,
                  controller_friction=FrictionParams())
    if digital is None:
        gains = ControllerGains().scaled(spec.gain_scale) if spec.gain_scale != "design" \
            else ControllerGains()
        return closed_loop(controller, spec.reference, road, gains=gains, **common)
    if spec.gain_scale == "design":
        from ..digital.design import design_gain_scale
        scale = design_gain_scale(digital)
    else:
        scale = spec.gain_scale
    return sampled_loop(controller, spec.reference, road, digital=digital,
                        gains=ControllerGains().scaled(scale), **common)


def execute_task(task):
    """Run ``(spec, draw index, values, controller)``; return its ``runs.csv`` row (a dict)."""
    from ..execution import execute_loop

    from ..outcomes import failed, unstable
    from ..simulation import SimulationError

    spec, index, values, controller = task
    row = {"draw": index, "controller": controller, **values}
    start = time.perf_counter()
    try:
        result = execute_loop(build(spec, values, controller), spec.T, spec.dt)
    except Exception as exc:   # recorded with its cause; the campaign goes on
        outcome = unstable(exc) if isinstance(exc, SimulationError) else failed(exc)
        row.update({c: float("nan") for c in METRIC_COLUMNS + OUTCOME_COLUMNS})
        row.update(wall_s=time.perf_counter() - start, status=outcome.status,
                   cause=(f"{type(exc).__name__}: {exc}".replace("\n", " ")
                          if outcome.status == "unstable" else outcome.reason))
        return row
    extra = result.extra
    row.update({f"{m}_{a}": result.metrics[a][m] for a in "ha" for m in ("Me", "Ae", "Se")})
    row.update(umax_h=extra["uh_max"], umax_a=extra["ua_max"],
               **{c: extra.get(c, float("nan")) for c in OUTCOME_COLUMNS},
               wall_s=time.perf_counter() - start, status=extra["status"],
               cause=extra["cause"])
    return row
