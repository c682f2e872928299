"""The paper's study (section 4) reproduced: figures 4-15, tables 1-4, a report.

Run it with ``tceas-ctrl reproduce --out DIR`` or :func:`reproduce`. One
module per stage:

* :mod:`~tceas_ctrl.reproduction.runs`: one run;
* :mod:`~tceas_ctrl.reproduction.runner`: the study;
* :mod:`~tceas_ctrl.reproduction.figures`: figures 4-15;
* :mod:`~tceas_ctrl.reproduction.analysis`: every number of the tables and
  the report;
* :mod:`~tceas_ctrl.reproduction.report`: rendering and writing them;
* :mod:`~tceas_ctrl.reproduction.paper`: the paper's own numbers.

The names are imported on first use (PEP 562): importing one stage (the numbers)
does not import the others (the runner, the figures and matplotlib).
"""

import importlib

__all__ = ["reproduce", "study_specs", "RunSpec", "RunResult", "execute", "PAPER_TABLES",
           "TABLE_RUNS", "FIGURES", "analytic_loop", "check_claims", "table_rows"]

#: Public name -> the module defining it.
_ORIGIN = {"reproduce": ".runner", "study_specs": ".runner", "RunSpec": ".runs",
           "RunResult": ".runs", "execute": ".runs", "PAPER_TABLES": ".paper",
           "TABLE_RUNS": ".paper", "FIGURES": ".paper", "analytic_loop": "..linear.analytic",
           "check_claims": ".analysis", "table_rows": ".analysis"}


def __getattr__(name):
    if name not in _ORIGIN:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_ORIGIN[name], __name__), name)
    globals()[name] = value      # later look-ups do not come here again
    return value


def __dir__():
    return sorted({*globals(), *_ORIGIN})
