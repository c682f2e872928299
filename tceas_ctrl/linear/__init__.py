"""Linear analysis of the loop: operating points, linearization, loops and margins.

* :mod:`~tceas_ctrl.linear.points`: static equilibria and frozen-time points;
* :mod:`~tceas_ctrl.linear.linearize`: linear blocks, the linear closed loop,
  loop transfers broken at a plant input;
* :mod:`~tceas_ctrl.linear.margins`: margins on the state-space model,
  sensitivity peaks, disk margins and bandwidth, the sample rate a
  zero-order hold needs, the stability of discrete poles;
* :mod:`~tceas_ctrl.linear.sampled`: the sampled-data loop in discrete time
  (zero-order-hold plant, digital controller with its delay), its poles,
  margins and critical sample rate;
* :mod:`~tceas_ctrl.linear.analytic`: the exact-cancellation loop of spec
  section 12;
* :mod:`~tceas_ctrl.linear.maps` and :mod:`~tceas_ctrl.linear.plots`:
  margin maps over operating points and the plots;
* :mod:`~tceas_ctrl.linear.report_numbers` and :mod:`~tceas_ctrl.linear.report`:
  ``tceas-ctrl linear-report``, as analysis (:func:`analyse_linear`) and
  rendering (:func:`render_linear_report`).
"""

from .analytic import analytic_loop, analytic_loop_system
from .linearize import (linear_blocks, linear_loop, linear_plant, loop_transfer,
                        loop_transfer_matrix)
from .margins import (DEFAULT_OMEGA, NOISE_GAIN, LoopMargins, LoopRobustness,
                      disk_gain_interval, is_stable, loop_margins, loop_robustness,
                      zoh_sample_rate)
from .maps import MarginMap, friction_slope, margin_map
from .report import linear_report, render_linear_report
from .report_numbers import LinearAnalysis, LinearReportConfig, analyse_linear
from .sampled import (SampledPoint, critical_sample_rate, sampled_linear_loop,
                      sampled_loop_transfer, sampled_margins, sampled_point, sampled_poles,
                      simulated_critical_rate)
from .points import (LoopPoint, OperatingPointError, frozen_point, points_from_response,
                     static_equilibrium)

__all__ = ["analytic_loop", "analytic_loop_system", "linear_blocks", "linear_loop",
           "linear_plant", "loop_transfer", "loop_transfer_matrix", "LoopMargins",
           "loop_margins", "zoh_sample_rate", "DEFAULT_OMEGA", "NOISE_GAIN", "LoopRobustness",
           "loop_robustness", "disk_gain_interval", "LoopPoint",
           "OperatingPointError", "frozen_point", "points_from_response",
           "static_equilibrium", "MarginMap", "margin_map", "friction_slope",
           "LinearReportConfig", "linear_report", "LinearAnalysis", "analyse_linear",
           "render_linear_report", "SampledPoint", "sampled_point",
           "sampled_linear_loop", "sampled_poles", "sampled_loop_transfer", "sampled_margins",
           "critical_sample_rate", "simulated_critical_rate", "is_stable"]
