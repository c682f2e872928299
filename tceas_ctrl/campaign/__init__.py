"""Robustness campaigns: Monte Carlo over model error, friction and roads
(``tceas-ctrl campaign``).

* :mod:`~tceas_ctrl.campaign.spec`: the spec file, checked field by field;
* :mod:`~tceas_ctrl.campaign.runs`: the draws (one random stream each) and
  one run of a draw and a controller;
* :mod:`~tceas_ctrl.campaign.runner`: the runs in a local pool or on a Dask
  cluster, appended to ``runs.csv``, resumable;
* :mod:`~tceas_ctrl.campaign.summary`: paired differences, bootstrap
  intervals, the probability that ARSTC is better, worst draws, sensitivity.
"""

from .runner import read_runs, run_campaign
from .runs import draw_values, execute_task
from .spec import DEFAULT_SPEC, CampaignSpec, Distribution, SpecError, load_spec
from .summary import summarize, write_summary

__all__ = ["CampaignSpec", "Distribution", "DEFAULT_SPEC", "SpecError", "load_spec",
           "draw_values", "execute_task", "run_campaign", "read_runs", "summarize",
           "write_summary"]
