"""The ``tceas-ctrl`` command line.

* ``tceas-ctrl reproduce --out DIR``: the paper's study (figures, tables, report);
* ``tceas-ctrl linear-report --out DIR``: the linear analysis report;
* ``tceas-ctrl digital --out DIR``: the digital-implementation study, or one
  digital configuration (``--rate``, ``--encoder-bits``, ...);
* ``tceas-ctrl campaign [SPEC] --out DIR``: a Monte Carlo robustness campaign
  (resumable; local pool or a Dask cluster).

Only :mod:`argparse` is imported up front; each subcommand imports what it
needs, so ``tceas-ctrl --help`` loads no python-control, SciPy or NumPy.
"""

import argparse
import sys

__all__ = ["main"]


def _positive_float(text):
    value = float(text)
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a finite "
                                         "number > 0")
    return value


def _natural_int(text):
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be >= 0")
    return value


def _positive_int(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be >= 1")
    return value


def _parser():
    parser = argparse.ArgumentParser(
        prog="tceas-ctrl", description="Two-axis coupled electromechanical actuation "
        "system: reproduction of the paper's study, linear analysis, and the digital "
        "implementation study.")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error instead of one line")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the paper's study; write figures 4-15, "
                         "tables 1-4 and a report")
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument("--T", type=_positive_float, default=10.0,
                     help="horizon of each run, s (default 10, the paper's; 0.1 to 100; the "
                          "servo command departs from the positioning one after 3 s)")
    rep.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    rep.add_argument("--road-class", default="E", choices=list("ABCDEFGH"),
                     help="ISO 8608 road class (default E, the paper's)")
    rep.add_argument("--jobs", type=_positive_int, default=None,
                     help="worker processes (default: the available cores)")
    rep.add_argument("--calibrated", action="store_true",
                     help="also run the labelled calibrated scenario (road scaled to the "
                          "paper's table-1 ARSTC Me; needs --T 10)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    lin = sub.add_parser("linear-report", help="linear analysis at operating points: margins, "
                         "Bode, Nyquist, singular values, margin map (HTML, Markdown, CSV)")
    lin.add_argument("--out", required=True, help="output directory")
    lin.add_argument("--config", help="JSON file with any of: controller, gains {k1, k2, k2s}, "
                     "points [[qh, qa, wh, wa], ...], qh_grid, speeds, qa, "
                     "remaining_phase_margin")
    lin.add_argument("--controller", choices=["ARSTC", "ARSC", "ARC"],
                     help="controller whose loop is analysed (default ARSTC)")
    for name in ("k1", "k2", "k2s"):
        lin.add_argument(f"--{name}", type=float, nargs=2, metavar=("H", "A"),
                         help=f"gain {name} of the vertical and horizontal axis")
    lin.add_argument("--qh-grid", type=float, nargs="+", help="elevation angles of the margin "
                     "map, rad")
    lin.add_argument("--speeds", type=float, nargs="+", help="axis speeds of the margin map, "
                     "rad/s")
    lin.add_argument("--remaining-pm", type=float, help="phase margin a sampled "
                     "implementation must keep, deg (default 45)")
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
    config.add_argument("--controller", choices=["ARSTC", "ARSC", "ARC"],
                        help="one controller (default: all three)")
    config.add_argument("--reference", choices=["positioning", "servo"],
                        help="one command (default: both)")
    config.add_argument("--no-road", action="store_true", help="no road disturbance")
    dig.add_argument("--T", type=_positive_float, default=None,
                     help="horizon, s (default 10; in the full study the sweeps' horizon, "
                          "default 1.5)")
    dig.add_argument("--seed", type=_natural_int, default=0, help="road seed (default 0)")
    dig.add_argument("--jobs", type=_positive_int, default=None,
                     help="worker processes (default: the available cores)")
    dig.add_argument("--no-progress", action="store_true", help="no progress bar")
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
    camp.add_argument("--jobs", type=_positive_int, help="worker processes (default: the "
                      "available cores)")
    camp.add_argument("--scheduler", help="a Dask scheduler address, or 'local' for a Dask "
                      "LocalCluster (needs the [dask] extra); default: a local process pool")
    camp.add_argument("--no-progress", action="store_true", help="no progress bar")
    return parser


def _campaign(args, argv):
    command = "tceas-ctrl " + " ".join(argv)
    from .campaign import load_spec, run_campaign
    spec = load_spec(args.spec, draws=args.draws, T=args.T, seed=args.seed)
    summary = run_campaign(spec, args.out, jobs=args.jobs, scheduler=args.scheduler,
                           progress=not args.no_progress, command=command)
    failed = sum(1 for r in summary["rows"].values() if r["status"] != "ok")
    print(f"ran {summary['ran']} runs ({len(summary['rows'])} in runs.csv, {failed} failed) "
          f"in {summary['wall']:.1f} s; read {args.out}/summary.md")
    return 0


_CONFIGURATION = ("rate", "delay_samples", "encoder_bits", "velocity", "voltage_limit",
                  "gain_scale", "controller", "reference")


def _digital(args, argv):
    from .params import DigitalParams
    command = "tceas-ctrl " + " ".join(argv)
    if not any(getattr(args, name) is not None for name in _CONFIGURATION) and not args.no_road:
        from .digital import digital_study
        summary = digital_study(args.out, T_sweep=args.T or 1.5, seed=args.seed,
                                jobs=args.jobs, progress=not args.no_progress, command=command)
        print(f"wrote {len(summary['files'])} files to {args.out} in {summary['wall']:.1f} s; "
              f"read {args.out}/digital_report.md")
        return 0
    from .digital import digital_configuration
    T = args.T or 10.0
    if abs(T / 1e-3 - round(T / 1e-3)) > 1e-9 * T / 1e-3 or T > MAX_T:
        raise ValueError(f"--T {T!r} is not allowed: must be a whole multiple of the 1 ms "
                         f"output grid and <= {MAX_T:g} s")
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
    failed = [r for r in summary["results"] if r.extra["status"] != "ok"]
    for r in failed:
        print(f"{r.spec.controller} {r.spec.reference}: failed: {r.extra['cause']}",
              file=sys.stderr)
    print(f"wrote {args.out}/metrics.csv ({len(summary['results'])} runs, {len(failed)} "
          f"failed) in {summary['wall']:.1f} s")
    print((__import__("pathlib").Path(args.out) / "metrics.csv").read_text())
    return 0


def _linear_config(args):
    from .linear.report_numbers import LinearReportConfig
    from .params import ControllerGains
    if args.config and not __import__("os").path.isfile(args.config):
        raise ValueError(f"--config {args.config!r} is not allowed: no such file")
    cfg = LinearReportConfig.from_file(args.config) if args.config else LinearReportConfig()
    gains = {n: getattr(args, n) for n in ("k1", "k2", "k2s") if getattr(args, n)}
    changes = {"controller": args.controller, "qh_grid": args.qh_grid, "speeds": args.speeds,
               "remaining_phase_margin": args.remaining_pm}
    data = cfg.to_dict()
    data.update({k: v for k, v in changes.items() if v is not None})
    data["gains"] = ControllerGains.from_dict({**data["gains"], **gains})
    return LinearReportConfig(**data)


#: Longest horizon of ``reproduce``, s: 1e5 points of the 1 ms grid per signal.
MAX_T = 100.0
#: Shortest horizon of ``reproduce``, s: 100 points of the 1 ms grid, below which the
#: tables would be statistics of the first milliseconds of the transient.
MIN_T = 0.1


def _check_reproduce(args):
    """The reproduction's values, checked before the first run."""
    if args.T > MAX_T:
        raise ValueError(f"--T {args.T!r} is not allowed: must be <= {MAX_T:g} s (memory: each "
                         "run keeps its signals on the 1 ms grid; split a longer study)")
    if args.T < MIN_T:
        raise ValueError(f"--T {args.T!r} is not allowed: must be >= {MIN_T:g} s (at least "
                         f"{MIN_T / 1e-3:.0f} samples of the 1 ms grid per metric)")
    from .reproduction.paper import PAPER_HORIZON   # the calibrated scale fits a 10 s Me
    if args.calibrated and args.T != PAPER_HORIZON:
        raise ValueError(f"--calibrated with --T {args.T:g} is not allowed: the calibrated "
                         f"scale fits the paper's table-1 Me, which is taken over the paper's "
                         f"{PAPER_HORIZON:g} s; use --T {PAPER_HORIZON:g}")
    if abs(args.T / 1e-3 - round(args.T / 1e-3)) > 1e-9 * args.T / 1e-3:
        raise ValueError(f"--T {args.T!r} is not allowed: must be a whole multiple of the "
                         "1 ms output grid")
    if args.T <= 3.0:
        print(f"tceas-ctrl: warning: --T {args.T:g} s ends by 3 s, where the servo command "
              "departs from the positioning one: tables 3 and 4 will repeat tables 1 and 2 "
              "(the report says so)", file=sys.stderr)


def main(argv=None):
    """Entry point of ``tceas-ctrl`` and ``python -m tceas_ctrl``.

    Errors in the values given are reported as ``tceas-ctrl: error: ...`` with
    exit status 2 (``--debug`` shows the traceback); Ctrl-C and SIGTERM stop
    the workers, leave the output directory marked incomplete
    (``MANIFEST.json``) and exit with status 130.
    """
    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    from .parallel import Interrupted, terminate_as_interrupt
    try:
        with terminate_as_interrupt():
            return _run(args, argv)
    except (KeyboardInterrupt, Interrupted) as exc:
        print(f"tceas-ctrl: interrupted ({exc or 'Ctrl-C'}); the workers are stopped; "
              f"{getattr(args, 'out', 'the output directory')} is marked incomplete in its "
              "MANIFEST.json (the files already written are kept)", file=sys.stderr)
        return 130
    except (ValueError, TypeError, OSError) as exc:
        if args.debug:
            raise
        print(f"tceas-ctrl: error: {exc}", file=sys.stderr)
        return 2


def _run(args, argv):
    if args.command == "reproduce":
        _check_reproduce(args)
        from pathlib import Path

        from .reproduction import reproduce
        summary = reproduce(args.out, T=args.T, seed=args.seed, road_class=args.road_class,
                            jobs=args.jobs, calibrated=args.calibrated,
                            progress=not args.no_progress,
                            command="tceas-ctrl " + " ".join(argv))
        print(f"wrote {len(summary['files'])} files to {args.out} in {summary['wall']:.1f} s")
        print((Path(args.out) / "table_1.md").read_text())
    elif args.command == "linear-report":
        from .linear.report import linear_report
        config = _linear_config(args)
        summary = linear_report(args.out, config, command="tceas-ctrl " + " ".join(argv))
        print(f"wrote {len(summary['files'])} files to {args.out}; open "
              f"{args.out}/report.html")
    elif args.command == "digital":
        return _digital(args, argv)
    elif args.command == "campaign":
        return _campaign(args, argv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
