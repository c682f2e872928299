"""``tceas-ctrl codegen``: generate the controller's C library, build it, verify it in the loop.

:func:`generate_controller` traces the digital controller of the chosen
configuration, writes its C library into the output directory, then (unless
told not to) compiles it with the system's ``cc`` in both precisions, runs
each as the controller of a sampled-data simulation of a road run, and
writes ``codegen_report.md``: how far the C controller's per-sample voltages
and metrics are from the simulated controller's.
"""

import tempfile
import time
from pathlib import Path

from ..outputs import writer

__all__ = ["generate_controller", "AGREEMENT", "codegen_loop"]

#: The double-precision library must give the simulated controller's per-sample
#: voltages and metrics to this relative size (issue 23).
AGREEMENT = 1e-9


def codegen_loop(controller="ARSTC", digital=None, gain_scale=1.0, road_class="E", seed=0):
    """The sampled loop whose controller is generated and verified: servo command, ISO road.

    `controller` is one of the paper's, or yours as ``"module:function"`` (a
    function of ``digital`` that returns the discrete-time controller block:
    :mod:`tceas_ctrl.controllers`; its gains are its own, `gain_scale` is refused).
    """
    from ..blocks.road import road_disturbance
    from ..controllers import controller_block, is_user_controller
    from ..params import ControllerGains, DigitalParams
    from ..wiring import sampled_loop
    digital = DigitalParams() if digital is None else digital
    road = road_disturbance(road_class, seed=seed)
    if is_user_controller(controller):
        if gain_scale != 1.0:
            raise ValueError(f"gain_scale = {gain_scale!r} is not allowed with your controller "
                             f"{controller!r}: it scales the paper's gains (yours are its own)")
        return sampled_loop(controller_block(controller, digital=digital), "servo", road,
                            digital=digital)
    return sampled_loop(controller, "servo", road, digital=digital,
                        gains=ControllerGains().scaled(gain_scale))


def _c_lines(path):
    return sum(1 for line in Path(path).read_text().splitlines() if line.strip())


def _verify(loop, step, precision, T, workdir):
    from .library import CController, build_shared, write_library
    from .pil import compare_runs
    where = Path(workdir) / precision
    write_library(step, where, precision)
    controller = CController(build_shared(where), step, precision)
    return compare_runs(loop, controller, T=T)


def _fmt(value):
    return f"{value:.4g}"


def render_report(step, description, checks, lines, precision, T, command, fmu_metrics=None):
    """``codegen_report.md``: the generated code and what the runs in the loop show."""
    d = description
    out = [f"# Generated controller: {d['loop']}", "",
           f"`{command}`", "",
           f"{d['rate']:g} Hz, {d['delay_samples']} sample(s) of delay, encoder "
           f"{'exact' if d['encoder_bits'] is None else str(d['encoder_bits']) + ' bits'}, "
           f"speed estimator {d['speed_estimator']}, voltage limit "
           f"{'none' if d['voltage_limit'] is None else ' / '.join(f'{v:g} V' for v in d['voltage_limit'])}; "
           f"written in {precision} precision: {lines} lines of C in tceas_controller.c.", ""]
    if not checks:
        out += ["Not verified (`--no-verify`).", ""]
        return "\n".join(out)
    out += ["## In the loop", "",
            f"Each library built with `cc` and run as the controller of a sampled-data "
            f"simulation: the toolbox's plant, friction and ISO road between samples, "
            f"{T:g} s of the servo command, {checks['double'].samples} samples, "
            "against `simulate_sampled` with the simulated digital controller.", "",
            "| precision | largest voltage gap (relative) | largest metric change (relative) |",
            "|---|---|---|"]
    for name, a in checks.items():
        out.append(f"| {name} | {_fmt(a.voltage_gap)} | {_fmt(a.metric_gap)} |")
    double = checks["double"]
    within = double.voltage_gap <= AGREEMENT and double.metric_gap <= AGREEMENT
    out += ["", (f"Double precision agrees with the simulated controller within {AGREEMENT:g} "
                 f"({'bitwise' if double.voltage_gap == 0 and double.metric_gap == 0 else 'not bitwise'}): "
                 f"{'yes' if within else 'NO'}."), ""]
    if fmu_metrics is not None:
        c = checks[precision].c_metrics
        gap = max(abs(fmu_metrics[a][m] - c[a][m]) / abs(c[a][m]) if c[a][m] else
                  abs(fmu_metrics[a][m]) for a in ("h", "a") for m in ("Me", "Ae", "Se"))
        out += ["## The FMU", "",
                "`tceas_controller.fmu` (FMI 2.0 co-simulation, its sources and a linux64 "
                "binary built here) validates with FMPy and, co-simulated with the toolbox's "
                f"plant (one `fmi2DoStep` per sample), gives the {precision}-precision "
                f"library's metrics to a relative {_fmt(gap)}.", ""]
    if "single" in checks:
        single = checks["single"]
        out += ["## Metrics, double and single precision (mrad)", "",
                "| metric | simulated | C, double | C, single | single against double |",
                "|---|---|---|---|---|"]
        for axis in ("h", "a"):
            for m in ("Me", "Ae", "Se"):
                sim, dbl = double.metrics[axis][m], double.c_metrics[axis][m]
                sgl = single.c_metrics[axis][m]
                change = (sgl - dbl) / dbl if dbl else float("inf")
                out.append(f"| {m} {axis} | {_fmt(sim)} | {_fmt(dbl)} | {_fmt(sgl)} | "
                           f"{100 * change:+.3g} % |")
        out += ["", "Single precision rounds each operation to 24 bits: the voltages part "
                f"from the double run's by up to {_fmt(single.voltage_gap)} of their largest "
                f"value, the metrics by up to {100 * single.metric_gap:.3g} %.", ""]
    return "\n".join(out)


def _verify_fmu(loop, step, path, T):
    from fmpy.validation import validate_fmu

    from ..metrics import tracking_metrics
    from .pil import FMUController, fmu_run
    problems = validate_fmu(path)
    if problems:
        raise ValueError(f"the FMU {path} does not validate: {'; '.join(problems)}")
    controller = FMUController(path, step)
    try:
        return tracking_metrics(fmu_run(loop, controller, T=T)).to_dict()
    finally:
        controller.close()


@writer
def generate_controller(out, controller="ARSTC", digital=None, gain_scale=1.0,
                        precision="double", verify=True, T=10.0, seed=0, fmu=False,
                        command="tceas-ctrl codegen"):
    """Write the C library of a digital controller into `out`, and verify it in the loop.

    Parameters
    ----------
    out : str or path
    controller : {'ARSTC', 'ARSC', 'ARC'} or str
        One of the paper's, or yours as ``"module:function"`` (see :func:`codegen_loop`).
    digital : DigitalParams, optional
        Rate, delay, encoder, estimator, limits (the defaults if omitted;
        no encoder noise).
    gain_scale : float, optional
        ``k1, k2, k2s`` multiplied by it.
    precision : {'double', 'single'}
        Of the library written.
    verify : bool, optional
        Build both precisions with ``cc`` and run each in the loop (a 10 s
        road run at 10 kHz takes about 10 s per precision).
    T : float, optional
        Horizon of the runs in the loop, s.
    seed : int, optional
        Road seed.
    fmu : bool, optional
        Also write ``tceas_controller.fmu`` (FMI 2.0 co-simulation, built here;
        needs the ``[fmu]`` extra), and with `verify` validate it with FMPy and
        co-simulate it with the toolbox's plant.

    Returns
    -------
    dict
        ``files`` (written), ``checks`` (precision -> Agreement), ``fmu_metrics``
        (of the FMU's co-simulation, or None), ``step``, ``wall`` (s).

    Raises
    ------
    ValueError
        For a configuration that cannot be generated, or (with `verify`) a
        double-precision library that does not agree within :data:`AGREEMENT`.
    OSError
        Without a C compiler, or if the build reports a warning.
    """
    from .._validation import check_choice
    from ..outputs import finish, prepare
    from .c_code import PRECISIONS
    from .library import SOURCE, write_library
    from .step import digital_step

    start = time.perf_counter()
    precision = check_choice("precision", precision, tuple(PRECISIONS))
    loop = codegen_loop(controller, digital, gain_scale, seed=seed)
    step = digital_step(loop)
    if verify:          # the runs that verify it must fit, before a file is written
        from .._validation import check_range
        from ..hybrid import check_samples
        check_samples(loop.params.rate, check_range("T", T, 0.0, low_open=True, unit="s"))
    out = prepare(out, command)
    files = list(write_library(step, out, precision, command))
    checks, fmu_metrics = {}, None
    if fmu:
        from .fmu import FMU_NAME, write_fmu
        path = write_fmu(step, out, precision)
        files.append(FMU_NAME)
    if verify:
        with tempfile.TemporaryDirectory(prefix="tceas-codegen-") as work:
            for name in ("double", "single"):
                checks[name] = _verify(loop, step, name, T, work)
        if fmu:
            fmu_metrics = _verify_fmu(loop, step, path, T)
    report = render_report(step, step.description, checks, _c_lines(Path(out) / SOURCE),
                           precision, T, command, fmu_metrics)
    (Path(out) / "codegen_report.md").write_text(report)
    files.append("codegen_report.md")
    if checks and not (checks["double"].voltage_gap <= AGREEMENT
                       and checks["double"].metric_gap <= AGREEMENT):
        raise ValueError(f"the generated double-precision controller departs from the "
                         f"simulated one by {checks['double'].voltage_gap:.3g} (voltages): "
                         f"see {out}/codegen_report.md")
    finish(out, files)
    return {"files": files, "checks": checks, "fmu_metrics": fmu_metrics, "step": step,
            "wall": time.perf_counter() - start}
