"""The ``tceas-ctrl`` command line.

* ``tceas-ctrl reproduce --out DIR``: the paper's study (figures, tables, report);
* ``tceas-ctrl linear-report --out DIR``: the linear analysis report;
* ``tceas-ctrl digital --out DIR``: the digital-implementation study, or one
  digital configuration (``--rate``, ``--encoder-bits``, ...);
* ``tceas-ctrl campaign [SPEC] --out DIR``: a Monte Carlo robustness campaign
  (resumable; local pool or a Dask cluster).

Each command has its parser builder and its handler (``_COMMANDS``). Only
:mod:`argparse` is imported up front (:mod:`os` and :mod:`sys` are loaded
already); each handler imports what it needs, so ``tceas-ctrl --help`` loads
no python-control, SciPy or NumPy.
"""

import argparse
import importlib
import os
import signal
import sys

from .outputs import finished, read_manifest, writer

__all__ = ["main"]

#: Longest horizon of ``reproduce``, s: 1e5 points of the 1 ms grid per signal.
MAX_T = 100.0
#: Shortest horizon of ``reproduce``, s: 100 points of the 1 ms grid, below which the
#: tables would be statistics of the first milliseconds of the transient.
MIN_T = 0.1


def _checked(name, convert, allowed, rule):
    """An argparse type `name`: the text converted, refused unless `allowed`, naming the `rule`."""
    def check(text):
        value = convert(text)
        if not allowed(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be {rule}")
        return value
    check.__name__ = name       # argparse names it in "invalid <name> value"
    return check


# named as argparse shows them: "invalid integer value: 'abc'"
_positive_float = _checked("number", float, lambda v: 0 < v < float("inf"),
                           "a finite number > 0")
_natural_int = _checked("integer", int, lambda v: v >= 0, ">= 0")
_positive_int = _checked("integer", int, lambda v: v >= 1, ">= 1")

# the option of three commands, word for word
_JOBS = dict(type=_positive_int, default=None, help="worker processes (default: the available "
             "cores)")


def _check_min_T(T):
    """Refuse a horizon too short for the metrics (reproduce, digital, codegen)."""
    if T < MIN_T:
        raise ValueError(f"--T {T!r} is not allowed: must be >= {MIN_T:g} s (at least "
                         f"{MIN_T / 1e-3:.0f} samples of the 1 ms grid per metric)")


def _check_ms_grid(T, most=None):
    """``--T`` a whole multiple of the runs' 1 ms output grid (and at most `most` s)."""
    if abs(T / 1e-3 - round(T / 1e-3)) > 1e-9 * T / 1e-3 or (most is not None and T > most):
        raise ValueError(f"--T {T!r} is not allowed: must be a whole multiple of the 1 ms "
                         "output grid" + ("" if most is None else f" and <= {most:g} s"))


def _reproduce_parser(sub):
    rep = sub.add_parser("reproduce", help="run the paper's study; write figures 4-15, "
                         "tables 1-4 and a report")
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument("--T", type=_positive_float, default=10.0,
                     help="horizon of each run, s (default 10, the paper's; 0.1 to 100; the "
                          "servo command departs from the positioning one after 3 s)")
    rep.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    rep.add_argument("--road-class", default="E", choices=list("ABCDEFGH"),
                     help="ISO 8608 road class (default E, the paper's)")
    rep.add_argument("--jobs", **_JOBS)
    rep.add_argument("--calibrated", action="store_true",
                     help="also run the labelled calibrated scenario (road scaled to the "
                          "paper's table-1 ARSTC Me; needs --T 10)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.add_argument("--controller", action="append", default=[], metavar="MODULE:FUNCTION",
                     help="a controller of yours, run beside the paper's three and drawn in "
                          "the tables, figures and report: a function that returns a "
                          "controller block (repeatable; MODULE is searched from the current "
                          "directory first)")


def _written(files):
    """'N files and MANIFEST.json': what a command's output directory now holds."""
    return f"{len(set(files))} files and MANIFEST.json"


def _user_modules_from_here():
    """Find MODULE of --controller MODULE:FUNCTION in the current directory, as ``python -m`` does.

    The ``tceas-ctrl`` script's own directory is first on ``sys.path``, not
    the directory it runs in.
    """
    import os
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())


def _reproduce(args, command):
    if args.T > MAX_T:       # the values, checked before the first run
        raise ValueError(f"--T {args.T!r} is not allowed: must be <= {MAX_T:g} s (memory: each "
                         "run keeps its signals on the 1 ms grid; split a longer study)")
    _check_min_T(args.T)
    from .reproduction.paper import PAPER_HORIZON   # the calibrated scale fits a 10 s Me
    if args.calibrated and args.T != PAPER_HORIZON:
        raise ValueError(f"--calibrated with --T {args.T:g} is not allowed: the calibrated "
                         f"scale fits the paper's table-1 Me, which is taken over the paper's "
                         f"{PAPER_HORIZON:g} s; use --T {PAPER_HORIZON:g}")
    _check_ms_grid(args.T)
    if args.T <= 3.0:
        print(f"tceas-ctrl: warning: --T {args.T:g} s ends by 3 s, where the servo command "
              "departs from the positioning one: tables 3 and 4 will repeat tables 1 and 2 "
              "(the report says so)", file=sys.stderr)
    from pathlib import Path

    from .reproduction import reproduce
    if args.controller:
        _user_modules_from_here()
    summary = reproduce(args.out, T=args.T, seed=args.seed, road_class=args.road_class,
                        jobs=args.jobs, calibrated=args.calibrated,
                        progress=not args.no_progress, command=command,
                        controllers=args.controller)
    print(f"wrote {_written(summary['files'])} to {args.out} in {summary['wall']:.1f} s")
    print((Path(args.out) / "table_1.md").read_text())
    return 0


def _linear_parser(sub):
    lin = sub.add_parser("linear-report", help="linear analysis at operating points: margins, "
                         "Bode, Nyquist, singular values, margin map (HTML, Markdown, CSV)")
    lin.add_argument("--out", required=True, help="output directory")
    lin.add_argument("--config", help="JSON file with any of: controller, gains {k1, k2, k2s}, "
                     "points [[qh, qa, wh, wa], ...], qh_grid, speeds, qa, "
                     "remaining_phase_margin")
    lin.add_argument("--controller", metavar="{ARSTC,ARSC,ARC,MODULE:FUNCTION}",
                     help="controller whose loop is analysed (default ARSTC), or yours: a "
                          "function that returns a controller block (MODULE is searched from "
                          "the current directory first)")
    for name in ("k1", "k2", "k2s"):
        lin.add_argument(f"--{name}", type=float, nargs=2, metavar=("H", "A"),
                         help=f"gain {name} of the vertical and horizontal axis")
    lin.add_argument("--qh-grid", type=float, nargs="+", help="elevation angles of the margin "
                     "map, rad")
    lin.add_argument("--speeds", type=float, nargs="+", help="axis speeds of the margin map, "
                     "rad/s")
    lin.add_argument("--remaining-pm", type=float, help="phase margin a sampled "
                     "implementation must keep, deg (default 45)")
    lin.add_argument("--no-progress", action="store_true", help="no progress bar")


def _linear(args, command):
    from .linear.report_numbers import LinearReportConfig
    from .params import ControllerGains
    if args.config and not os.path.isfile(args.config):
        raise ValueError(f"--config {args.config!r} is not allowed: no such file")
    _user_modules_from_here()           # a controller of yours, as MODULE:FUNCTION
    cfg = LinearReportConfig.from_file(args.config) if args.config else LinearReportConfig()
    gains = {n: getattr(args, n) for n in ("k1", "k2", "k2s") if getattr(args, n)}
    changes = {"controller": args.controller, "qh_grid": args.qh_grid, "speeds": args.speeds,
               "remaining_phase_margin": args.remaining_pm}
    data = cfg.to_dict()
    data.update({k: v for k, v in changes.items() if v is not None})
    data["gains"] = ControllerGains.from_dict({**data["gains"], **gains})
    from .linear.report import linear_report
    summary = linear_report(args.out, LinearReportConfig(**data), command=command,
                            progress=not args.no_progress)
    print(f"wrote {_written(summary['files'])} to {args.out}; open {args.out}/report.html")
    return 0


def _digital_parser(sub):
    dig = sub.add_parser(
        "digital", help="the controller as it runs on hardware: the full study (no "
        "configuration option), or one configuration (any of --rate ... --gain-scale)",
        description="Without configuration options: the full study (stability.csv, "
        "sweeps.csv, tables and claims under a realistic implementation, figures, "
        "digital_report.md). With any of them: that one configuration on the paper's "
        "runs, written to metrics.csv.")
    dig.add_argument("--out", required=True, help="output directory")
    config = dig.add_argument_group("one configuration")
    config.add_argument("--rate", type=_positive_float, help="sample rate, Hz (default 10000)")
    config.add_argument("--delay-samples", type=_natural_int,
                        help="computation delay, whole samples (default 0)")
    config.add_argument("--encoder-bits", type=_positive_int,
                        help="encoder bits per revolution (omitted: exact angles)")
    config.add_argument("--velocity", choices=["exact", "difference", "filtered", "observer"],
                        help="speed estimator (default exact)")
    config.add_argument("--voltage-limit", type=_positive_float, nargs=2, metavar=("VH", "VA"),
                        help="voltage limit per axis, V (omitted: none)")
    config.add_argument("--gain-scale", type=_positive_float,
                        help="k1, k2 and k2s all multiplied by S (default 1)")
    config.add_argument("--controller", metavar="{ARSTC,ARSC,ARC,MODULE:FUNCTION}",
                        help="one controller (default: all three), or yours: a function of "
                             "digital that returns the discrete-time controller block (MODULE "
                             "is searched from the current directory first)")
    config.add_argument("--reference", choices=["positioning", "servo"],
                        help="one command (default: both)")
    config.add_argument("--no-road", action="store_true", help="no road disturbance")
    dig.add_argument("--T", type=_positive_float, default=None,
                     help="horizon, s (default 10; in the full study the sweeps' horizon, "
                          "default 1.5)")
    dig.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    dig.add_argument("--jobs", **_JOBS)
    dig.add_argument("--no-progress", action="store_true", help="no progress bar")


_CONFIGURATION = ("rate", "delay_samples", "encoder_bits", "velocity", "voltage_limit",
                  "gain_scale", "controller", "reference")


def _digital(args, command):
    if args.T is not None:
        _check_min_T(args.T)
    if not any(getattr(args, name) is not None for name in _CONFIGURATION) and not args.no_road:
        from .digital import digital_study
        summary = digital_study(args.out, T_sweep=args.T or 1.5, seed=args.seed,
                                jobs=args.jobs, progress=not args.no_progress, command=command)
        print(f"wrote {_written(summary['files'])} to {args.out} in {summary['wall']:.1f} s; "
              f"read {args.out}/digital_report.md")
        return 0
    from pathlib import Path

    from .digital import digital_configuration
    from .params import DigitalParams
    if args.controller and ":" in args.controller:
        _user_modules_from_here()
    T = args.T or 10.0
    _check_ms_grid(T, most=MAX_T)
    digital = DigitalParams(
        rate=args.rate if args.rate is not None else 10000.0,
        delay_samples=args.delay_samples or 0, encoder_bits=args.encoder_bits,
        speed_estimator=args.velocity or "exact",
        voltage_limit=tuple(args.voltage_limit) if args.voltage_limit else None)
    if T < digital.Ts:
        raise ValueError(f"--T {T!r} is not allowed: shorter than one sample period "
                         f"({digital.Ts!r} s)")
    summary = digital_configuration(
        args.out, digital, controllers=(args.controller,) if args.controller else
        ("ARSTC", "ARSC", "ARC"), references=(args.reference,) if args.reference else
        ("positioning", "servo"), gain_scale=args.gain_scale or 1.0, T=T,
        seed=args.seed, road=not args.no_road, jobs=args.jobs,
        progress=not args.no_progress, command=command)
    not_ok = [r for r in summary["results"] if r.extra["status"] != "ok"]
    for r in not_ok:
        print(f"{r.spec.controller} {r.spec.reference}: {r.extra['status']}: "
              f"{r.extra['cause']}", file=sys.stderr)
    print(f"wrote {args.out}/metrics.csv ({len(summary['results'])} runs, {len(not_ok)} not "
          f"ok) in {summary['wall']:.1f} s")
    print((Path(args.out) / "metrics.csv").read_text())
    return 0


def _campaign_parser(sub):
    camp = sub.add_parser(
        "campaign", help="Monte Carlo robustness campaign over model error, friction and "
        "roads (resumable: run the same command again)",
        description="Runs every draw of SPEC (a JSON or TOML file; the documented default "
        "spec if omitted) with every controller, appends runs.csv as runs finish, and "
        "writes summary.md, summary.csv and figures. Re-running the same command resumes.")
    camp.add_argument("spec", nargs="?", help="spec file (.json or .toml)")
    camp.add_argument("--out", required=True, help="output directory")
    camp.add_argument("--draws", type=_positive_int, help="number of draws (overrides the spec)")
    camp.add_argument("--T", type=_positive_float, help="horizon of each run, s")
    camp.add_argument("--seed", type=_natural_int, help="seed of the draws")
    camp.add_argument("--jobs", **_JOBS)
    camp.add_argument("--scheduler", help="a Dask scheduler address, or 'local' for a Dask "
                      "LocalCluster (needs the [dask] extra); default: a local process pool")
    camp.add_argument("--no-progress", action="store_true", help="no progress bar")


def _campaign(args, command):
    from .campaign import load_spec, run_campaign
    _user_modules_from_here()           # "module:function" controllers of the spec
    spec = load_spec(args.spec, draws=args.draws, T=args.T, seed=args.seed)
    summary = run_campaign(spec, args.out, jobs=args.jobs, scheduler=args.scheduler,
                           progress=not args.no_progress, command=command)
    failed = sum(1 for r in summary["rows"].values() if r["status"] != "ok")
    print(f"ran {summary['ran']} runs ({len(summary['rows'])} in runs.csv, {failed} not ok) "
          f"in {summary['wall']:.1f} s; read {args.out}/summary.md")
    return 0


def _requirements_parser(sub):
    req = sub.add_parser(
        "requirements", help="the cheapest digital hardware (encoder, rate, bus voltage, speed "
        "estimator, delay) that reaches a target error on the road",
        description="Walks a grid of digital configurations from the cheapest up (fewest "
        "encoder bits, then the lowest rate, then the lowest bus voltage, then the simplest "
        "speed estimator, then the most delay; see --order), designs the gains that keep the "
        "voltage inside its limit at each, and reports the cheapest whose runs are ok and "
        "reach the target: requirements.md and requirements.csv.")
    req.add_argument("--out", required=True, help="output directory")
    req.add_argument("--target-me", type=_positive_float, required=True,
                     help="the largest peak error Me allowed, mrad")
    req.add_argument("--axis", choices=["h", "a", "both"], default="both",
                     help="the axis the target is for (default both)")
    req.add_argument("--road-class", default="E", choices=list("ABCDEFGH"),
                     help="ISO 8608 road class (default E, the paper's)")
    req.add_argument("--speed", type=_positive_float, default=30.0,
                     help="vehicle speed, km/h (default 30, the paper's)")
    req.add_argument("--rates", type=_positive_float, nargs="+",
                     help="sample rates searched, Hz (default 5000 10000 20000)")
    req.add_argument("--bits", type=_positive_int, nargs="+",
                     help="encoder bits searched (default 16 18 20 22)")
    req.add_argument("--estimators", nargs="+", choices=["difference", "filtered", "observer",
                                                         "exact"],
                     help="speed estimators searched (default difference filtered observer)")
    req.add_argument("--delays", type=_natural_int, nargs="+",
                     help="samples of computation delay searched (default 1)")
    req.add_argument("--voltages", type=_positive_float, nargs="+",
                     help="bus voltages searched, V (default 600 1200)")
    req.add_argument("--order", help="cost order, comma-separated (default "
                     "encoder_bits,rate,voltage,estimator,delay)")
    req.add_argument("--count", type=_positive_int, default=3,
                     help="how many feasible configurations to find (default 3)")
    req.add_argument("--T", type=_positive_float, default=1.5,
                     help="horizon of the design's and the evaluation's runs, s (default 1.5)")
    req.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    req.add_argument("--jobs", **_JOBS)
    req.add_argument("--scheduler", help="a Dask scheduler address, or 'local' for a Dask "
                     "cluster on this machine (needs the dask extra)")
    req.add_argument("--no-progress", action="store_true", help="no progress bar")


@writer          # the directory as it was if the search refuses its grids
def _requirements(args, command):
    from .digital.requirements import (COST_ORDER, RequirementGrid, search_requirements,
                                       write_requirements)
    from .outputs import prepare
    prepare(args.out, command)          # a bad --out is said before the search, not after
    defaults = RequirementGrid()
    grid = RequirementGrid(
        rates=tuple(args.rates or defaults.rates), bits=tuple(args.bits or defaults.bits),
        estimators=tuple(args.estimators or defaults.estimators),
        delays=tuple(args.delays or defaults.delays),
        voltages=tuple(args.voltages or defaults.voltages))
    order = tuple(args.order.split(",")) if args.order else COST_ORDER
    search = search_requirements(args.target_me, ("h", "a") if args.axis == "both"
                                 else (args.axis,), grid, order=order, count=args.count,
                                 T=args.T, seed=args.seed, road_class=args.road_class,
                                 road_speed=args.speed, jobs=args.jobs,
                                 scheduler=args.scheduler, progress=not args.no_progress)
    files = write_requirements(search, args.out, command)
    print(search.answer())
    print(f"wrote {_written(files)} to {args.out}; read {args.out}/requirements.md")
    return 0


#: Command -> (its parser builder, its handler ``(args, command line) -> exit status``).
_port = _checked("integer", int, lambda v: 1 <= v <= 65535, "a TCP port, 1 to 65535")


def _lab_parser(sub):
    lab = sub.add_parser(
        "lab", help="the interactive lab in the browser: move gains, friction, disturbance, "
        "sampling, and see the loop change (needs the [lab] extra)",
        description="Serves the lab on 127.0.0.1 (this machine only) and opens it in the "
        "browser; Ctrl-C stops it. The same app shows in Jupyter: tceas_ctrl.lab.app().")
    lab.add_argument("--port", type=_port, help="TCP port (default: a free one)")
    lab.add_argument("--no-browser", action="store_true", help="print the URL, open no browser")
    lab.add_argument("--controller", action="append", default=[], metavar="MODULE:FUNCTION",
                     help="a controller of yours offered beside the paper's (repeatable; "
                     "MODULE is found in the current directory too)")


def _lab(args, command):
    from .controllers import is_user_controller
    _user_modules_from_here()
    for name in args.controller:
        if not is_user_controller(name):
            raise ValueError(f"--controller {name!r} is not allowed: must be MODULE:FUNCTION "
                             "(the paper's ARSTC, ARSC and ARC are always offered)")
    import importlib.util
    if importlib.util.find_spec("panel") is None:       # found, not imported: serve() does
        from .lab import MISSING_PANEL
        raise OSError(MISSING_PANEL)
    from .controllers import controller_block
    from .lab.server import serve
    for name in args.controller:       # a bad module or function: refused now, not in the page
        controller_block(name)

    def ready(url):
        print(f"tceas-ctrl lab: serving {url} (Ctrl-C stops it)", flush=True)

    from .parallel import Interrupted
    try:
        serve(port=args.port, open_browser=not args.no_browser, controllers=args.controller,
              ready=ready)
    except (KeyboardInterrupt, Interrupted):
        pass
    return 0


def _codegen_parser(sub):
    gen = sub.add_parser(
        "codegen", help="the digital controller as a C99 library (and an FMU), generated from "
        "the kernels it simulates and verified in the loop",
        description="Writes tceas_controller.h/.c, a Makefile and a README into OUT; then "
        "builds the library with cc in double and single precision, runs each as the "
        "controller of a sampled-data road run, and writes codegen_report.md.")
    gen.add_argument("--out", required=True, help="output directory")
    gen.add_argument("--controller", default="ARSTC",
                     metavar="{ARSTC,ARSC,ARC,MODULE:FUNCTION}",
                     help="the controller (default ARSTC), or yours: a function of digital "
                     "that returns the discrete-time controller block (MODULE is searched "
                     "from the current directory first)")
    gen.add_argument("--rate", type=_positive_float, default=10000.0,
                     help="sample rate, Hz (default 10000)")
    gen.add_argument("--delay-samples", type=_natural_int, default=0,
                     help="computation delay, whole samples (default 0)")
    gen.add_argument("--encoder-bits", type=_positive_int,
                     help="encoder bits per revolution (omitted: exact angles)")
    gen.add_argument("--velocity", choices=["exact", "difference", "filtered", "observer"],
                     default="exact", help="speed estimator (default exact)")
    gen.add_argument("--voltage-limit", type=_positive_float, nargs=2, metavar=("VH", "VA"),
                     help="voltage limit per axis, V (omitted: none)")
    gen.add_argument("--gain-scale", type=_positive_float, default=1.0,
                     help="k1, k2 and k2s all multiplied by S (default 1)")
    gen.add_argument("--precision", choices=["double", "single"], default="double",
                     help="floating point type of the library (default double)")
    gen.add_argument("--T", type=_positive_float, default=10.0,
                     help="horizon of the verification runs, s (default 10)")
    gen.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    gen.add_argument("--fmu", action="store_true",
                     help="also write tceas_controller.fmu, an FMI 2.0 co-simulation FMU "
                     "(needs the [fmu] extra)")
    gen.add_argument("--no-verify", action="store_true",
                     help="write the library only: no build, no run in the loop")


def _codegen(args, command):
    from .codegen.command import generate_controller
    from .params import DigitalParams
    if ":" in args.controller:
        _user_modules_from_here()
    elif args.controller not in ("ARSTC", "ARSC", "ARC"):
        raise ValueError(f"--controller {args.controller!r} is not allowed: must be one of "
                         "ARSTC, ARSC, ARC, or MODULE:FUNCTION")
    _check_min_T(args.T)
    _check_ms_grid(args.T, most=MAX_T)
    from . import symbolic
    if not symbolic.available():        # before the directory is touched
        raise OSError("codegen needs CasADi, which traces the controller's kernels into the "
                      "C code: pip install 'tceas-ctrl[fast]'")
    digital = DigitalParams(rate=args.rate, delay_samples=args.delay_samples,
                            encoder_bits=args.encoder_bits, speed_estimator=args.velocity,
                            voltage_limit=tuple(args.voltage_limit) if args.voltage_limit
                            else None)
    summary = generate_controller(args.out, args.controller, digital, args.gain_scale,
                                  args.precision, verify=not args.no_verify, T=args.T,
                                  seed=args.seed, fmu=args.fmu, command=command)
    checks = summary["checks"]
    verified = (f"; in the loop, double precision within {checks['double'].voltage_gap:.3g} "
                f"of the simulated voltages, single within {checks['single'].voltage_gap:.3g}"
                if checks else "")
    print(f"wrote {_written(summary['files'])} to {args.out} in {summary['wall']:.1f} s"
          f"{verified}; read {args.out}/README.md and {args.out}/codegen_report.md")
    return 0


#: Modules each command imports first, before its work (signals during them: see main).
_IMPORTS = {"reproduce": ("control", "tceas_ctrl.reproduction"),
            "linear-report": ("control", "tceas_ctrl.linear"),
            "digital": ("control", "tceas_ctrl.digital"),
            "campaign": ("control", "tceas_ctrl.campaign"),
            "requirements": ("control", "tceas_ctrl.digital"),
            "codegen": ("control", "tceas_ctrl.codegen")}

_COMMANDS = {"reproduce": (_reproduce_parser, _reproduce),
             "linear-report": (_linear_parser, _linear),
             "digital": (_digital_parser, _digital),
             "campaign": (_campaign_parser, _campaign),
             "requirements": (_requirements_parser, _requirements),
             "lab": (_lab_parser, _lab),
             "codegen": (_codegen_parser, _codegen)}


def _parser():
    parser = argparse.ArgumentParser(
        prog="tceas-ctrl", description="Two-axis coupled electromechanical actuation "
        "system: reproduction of the paper's study, linear analysis, and the digital "
        "implementation study.")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error instead of one line")
    sub = parser.add_subparsers(dest="command", required=True)
    for build, _ in _COMMANDS.values():
        build(sub)
    return parser


def _left_on_disk(out):
    """What an interrupted command leaves in `out`, as its message says it."""
    if not out or not os.path.isdir(out):
        return "no output directory was written"
    try:
        manifest = read_manifest(out)
    except ValueError:
        manifest = None
    if manifest is None:
        return f"nothing was marked in {out} (it has no MANIFEST.json)"
    if manifest.get("complete"):
        return f"{out} is as it was: complete, from an earlier run"
    return (f"{out} is marked incomplete in its MANIFEST.json (the files already written are "
            "kept)")


def main(argv=None):
    """Entry point of ``tceas-ctrl`` and ``python -m tceas_ctrl``.

    Errors in the values given are reported as ``tceas-ctrl: error: ...`` with
    exit status 2 (``--debug`` shows the traceback); Ctrl-C and SIGTERM stop
    the workers, leave the output directory marked incomplete
    (``MANIFEST.json``) and exit with status 130.
    """
    program = argv is None            # run as the program, not called from Python
    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    handler = _COMMANDS[args.command][1]
    from .parallel import Interrupted, check_interrupted, end_line, terminate_as_interrupt
    try:
        with terminate_as_interrupt():
            # the command's heavy imports first: a signal during them is recorded (the
            # handler raises nothing inside importlib), and honoured right after them
            for module in _IMPORTS.get(args.command, ()):
                importlib.import_module(module)
            check_interrupted()
            status = handler(args, "tceas-ctrl " + " ".join(argv))
        if program:
            # the work is done: a signal now would only kill Python in its shutdown, with
            # the output complete; it is ignored, and the status says the work was done
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        return status
    except (KeyboardInterrupt, Interrupted) as exc:
        out = getattr(args, "out", None)
        if finished(out):
            print(f"\ntceas-ctrl: the stop ({str(exc) or 'Ctrl-C'}) came after the work was "
                  f"done: {out} is complete", file=sys.stderr)
            return 0
        marked = _left_on_disk(out)
        # on a line of its own: a progress bar may hold the current one
        print(f"\ntceas-ctrl: interrupted ({str(exc) or 'Ctrl-C'}); the workers are stopped; "
              f"{marked}", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as exc:
        if args.debug:
            raise
        end_line()                      # a progress bar may hold the current line
        print(f"tceas-ctrl: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
