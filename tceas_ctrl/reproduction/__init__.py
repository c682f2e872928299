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
"""

from .paper import FIGURES, PAPER_TABLES, TABLE_RUNS
from ..linear.analytic import analytic_loop
from .analysis import check_claims, table_rows
from .runner import reproduce, study_specs
from .runs import RunResult, RunSpec, execute

__all__ = ["reproduce", "study_specs", "RunSpec", "RunResult", "execute", "PAPER_TABLES",
           "TABLE_RUNS", "FIGURES", "analytic_loop", "check_claims", "table_rows"]
