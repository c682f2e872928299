"""The ``tceas-ctrl`` command line.

* ``tceas-ctrl reproduce --out DIR``: the paper's study (figures, tables, report);
* ``tceas-ctrl linear-report --out DIR``: the linear analysis report.

Only :mod:`argparse` is imported up front; each subcommand imports what it
needs, so ``tceas-ctrl --help`` loads no python-control, SciPy or NumPy.
"""

import argparse
import sys

__all__ = ["main"]


def _positive_float(text):
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be > 0")
    return value


def _positive_int(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be >= 1")
    return value


def _parser():
    parser = argparse.ArgumentParser(
        prog="tceas-ctrl", description="Two-axis coupled electromechanical actuation "
        "system: reproduction of the paper's study and linear analysis.")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser("reproduce", help="run the paper's study; write figures 4-15, "
                         "tables 1-4 and a report")
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument("--T", type=_positive_float, default=10.0,
                     help="horizon of each run, s (default 10, the paper's)")
    rep.add_argument("--seed", type=int, default=0, help="road seed (default 0)")
    rep.add_argument("--road-class", default="E", choices=list("ABCDEFGH"),
                     help="ISO 8608 road class (default E, the paper's)")
    rep.add_argument("--jobs", type=_positive_int, default=None,
                     help="worker processes (default: the available cores)")
    rep.add_argument("--calibrated", action="store_true",
                     help="also run the labelled calibrated scenario (road scaled to the "
                          "paper's table-1 ARSTC Me)")
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    lin = sub.add_parser("linear-report", help="linear analysis at operating points: margins, "
                         "Bode, Nyquist, singular values, margin map (HTML, Markdown, CSV)")
    lin.add_argument("--out", required=True, help="output directory")
    lin.add_argument("--config", help="JSON file with any of: controller, gains {k1, k2, k2s}, "
                     "points [[qh, qa, wh, wa], ...], qh_grid, speeds, qa, "
                     "remaining_phase_margin")
    lin.add_argument("--controller", choices=["ARSTC", "ARSC", "ARC"])
    for name in ("k1", "k2", "k2s"):
        lin.add_argument(f"--{name}", type=float, nargs=2, metavar=("H", "A"),
                         help=f"gain {name} of the vertical and horizontal axis")
    lin.add_argument("--qh-grid", type=float, nargs="+", help="elevation angles of the margin "
                     "map, rad")
    lin.add_argument("--speeds", type=float, nargs="+", help="axis speeds of the margin map, "
                     "rad/s")
    lin.add_argument("--remaining-pm", type=float, help="phase margin a sampled "
                     "implementation must keep, deg (default 45)")
    return parser


def _linear_config(args):
    from .linear.report import LinearReportConfig
    from .params import ControllerGains
    cfg = LinearReportConfig.from_file(args.config) if args.config else LinearReportConfig()
    gains = {n: getattr(args, n) for n in ("k1", "k2", "k2s") if getattr(args, n)}
    changes = {"controller": args.controller, "qh_grid": args.qh_grid, "speeds": args.speeds,
               "remaining_phase_margin": args.remaining_pm}
    data = cfg.to_dict()
    data.update({k: v for k, v in changes.items() if v is not None})
    data["gains"] = ControllerGains.from_dict({**data["gains"], **gains})
    return LinearReportConfig(**data)


def main(argv=None):
    """Entry point of ``tceas-ctrl`` and ``python -m tceas_ctrl``."""
    argv = sys.argv[1:] if argv is None else argv
    args = _parser().parse_args(argv)
    if args.command == "reproduce":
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
        try:
            config = _linear_config(args)
        except (TypeError, ValueError) as exc:
            print(f"tceas-ctrl linear-report: error: {exc}", file=sys.stderr)
            return 2
        summary = linear_report(args.out, config, command="tceas-ctrl " + " ".join(argv))
        print(f"wrote {len(summary['files'])} files to {args.out}; open "
              f"{args.out}/report.html")
    return 0


if __name__ == "__main__":
    sys.exit(main())
