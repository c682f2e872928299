"""Processor in the loop: the generated C as the controller of a sampled-data simulation.

:func:`c_controller_loop` puts a :class:`~tceas_ctrl.codegen.library.CController`
where the digital diagram of a :class:`~tceas_ctrl.SampledLoop` was: the
toolbox's plant, friction and disturbance between samples, its reference
block giving the command, and at each sample one ``tceas_step`` of the
compiled library. :func:`compare_runs` runs both loops and measures how far
the C controller's per-sample voltages and metrics are from the simulated
controller's.
"""

from dataclasses import dataclass

import control as ct
import numpy as np

__all__ = ["c_controller_loop", "compare_runs", "Agreement", "FMUController",
           "fmu_controller_loop", "fmu_run"]


def c_controller_loop(loop, controller):
    """`loop` with its digital controller replaced by the compiled `controller`.

    Parameters
    ----------
    loop : SampledLoop
        The loop `controller` was generated from.
    controller : CController

    Returns
    -------
    SampledLoop
        Its digital diagram: the loop's reference block and a block that
        calls ``tceas_step`` (states: the C state, in the order of the
        simulated controller's).
    """
    from ..wiring import SampledLoop, blocks_by_role

    step = controller.step_info
    reference = [b for b, *_ in blocks_by_role(loop.digital, "reference")]
    if len(reference) != 1:
        raise ValueError(f"{loop.name!r} has {len(reference)} reference blocks, not one")
    n = len(step.state_labels)
    last = {}

    def call(t, x, u):
        key = (float(t), np.asarray(x, float).tobytes(), np.asarray(u, float).tobytes())
        if last.get("key") != key:       # python-control asks for outputs, then the update
            k = len(step.input_labels)
            last["key"], last["value"] = key, controller.step(x, u[:k], u[k:])
        return last["value"]

    block = ct.nlsys(lambda t, x, u, params: call(t, x, u)[0],
                     lambda t, x, u, params: call(t, x, u)[1],
                     inputs=list(step.input_labels + step.reference_labels),
                     outputs=list(controller.output_labels), states=n, dt=step.Ts,
                     name="c_controller")
    digital = ct.interconnect([reference[0], block], inputs=list(loop.digital.input_labels),
                              outputs=list(loop.digital.output_labels),
                              name=f"{loop.digital.name}_in_c")
    return SampledLoop(digital, loop.continuous, loop.params, f"{loop.name}_c")


@dataclass(frozen=True)
class Agreement:
    """How far the C controller's run is from the simulated controller's.

    Attributes
    ----------
    voltage_gap : float
        Largest ``|u_C - u| / max |u|`` of the per-sample voltages ``uh, ua``
        (each axis against its own largest voltage).
    metric_gap : float
        Largest relative difference of the six metrics Me, Ae, Se.
    samples : int
    metrics, c_metrics : dict
        Of the simulated and of the C controller (mrad).
    """

    voltage_gap: float
    metric_gap: float
    samples: int
    metrics: dict
    c_metrics: dict


def compare_runs(loop, controller, T=10.0, dt=1e-3):
    """Simulate `loop` and its C controller's loop over `T`; an :class:`Agreement`."""
    from ..hybrid import simulate_sampled
    from ..metrics import tracking_metrics
    from ..wiring import sampled_initial_state

    X0 = sampled_initial_state(loop)
    resp = simulate_sampled(loop, T=T, dt=dt, X0=X0)
    c_resp = simulate_sampled(c_controller_loop(loop, controller), T=T, dt=dt, X0=X0)
    gaps = []
    for name in ("uh", "ua"):
        a = resp.sampled.outputs[resp.sampled.output_labels.index(name)]
        b = c_resp.sampled.outputs[c_resp.sampled.output_labels.index(name)]
        gaps.append(float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(a))), 1e-300)))
    m, c = tracking_metrics(resp), tracking_metrics(c_resp)
    return Agreement(max(gaps), c.relative_change(m), int(resp.sampled.time.size),
                     m.to_dict(), c.to_dict())


class FMUController:
    """The FMU of the generated controller, driven through FMPy, one ``fmi2DoStep`` per sample.

    Parameters
    ----------
    path : str
        The ``.fmu`` (:func:`tceas_ctrl.codegen.fmu.write_fmu`).
    step : DigitalStep
        What it was generated from (its signals name the FMU's variables).
    """

    def __init__(self, path, step):
        import shutil

        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        from .library import _outputs
        self.step_info, self.output_labels = step, _outputs(step)
        md = read_model_description(path)
        self._unzipped = extract(path)
        self._cleanup = lambda: shutil.rmtree(self._unzipped, ignore_errors=True)
        refs = {v.name: v.valueReference for v in md.modelVariables}
        self._in = [refs[s] for s in step.input_labels + step.reference_labels]
        self._out = [refs[s] for s in self.output_labels]
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self._unzipped,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName="tceas_controller")
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self._last = None

    def outputs_at(self, t, u):
        """The outputs of the sample at `t` from inputs `u` (plant signals, then command).

        The first call at a time runs ``fmi2DoStep(t, Ts)``; another at the same
        time must bring the same inputs, and times must not go back.
        """
        u = [float(v) for v in u]
        if self._last is not None and self._last[0] == t:
            if self._last[1] != u:
                raise RuntimeError(f"the FMU was asked twice at t = {t!r} s with other inputs")
            return self._last[2]
        if self._last is not None and t < self._last[0]:
            raise RuntimeError(f"the FMU cannot go back from t = {self._last[0]!r} to {t!r} s")
        self.slave.setReal(self._in, u)
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=self.step_info.Ts)
        y = np.array(self.slave.getReal(self._out), dtype=float)
        self._last = (t, u, y)
        return y

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        self._cleanup()


def fmu_controller_loop(loop, controller):
    """`loop` with its digital controller replaced by the FMU `controller` (an FMUController).

    The FMU keeps its state inside: the digital diagram has no states.
    """
    from ..wiring import SampledLoop, blocks_by_role

    step = controller.step_info
    reference = [b for b, *_ in blocks_by_role(loop.digital, "reference")]
    block = ct.nlsys(None, lambda t, x, u, params: controller.outputs_at(float(t), u),
                     inputs=list(step.input_labels + step.reference_labels),
                     outputs=list(controller.output_labels), dt=step.Ts,
                     name="fmu_controller")
    digital = ct.interconnect([reference[0], block], inputs=list(loop.digital.input_labels),
                              outputs=list(loop.digital.output_labels),
                              name=f"{loop.digital.name}_fmu")
    return SampledLoop(digital, loop.continuous, loop.params, f"{loop.name}_fmu")


def fmu_run(loop, controller, T=10.0, dt=1e-3):
    """Co-simulate `loop`'s plant with the FMU `controller`: the response."""
    from ..hybrid import simulate_sampled
    from ..wiring import sampled_initial_state
    xc, _ = sampled_initial_state(loop)
    return simulate_sampled(fmu_controller_loop(loop, controller), T=T, dt=dt,
                            X0=(xc, np.zeros(0)))
