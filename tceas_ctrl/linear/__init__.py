"""Linear analysis of the loop: operating points, linearization, loops and margins.

* :mod:`~tceas_ctrl.linear.points`: static equilibria and frozen-time points;
* :mod:`~tceas_ctrl.linear.linearize`: linear blocks, the linear closed loop,
  loop transfers broken at a plant input;
* :mod:`~tceas_ctrl.linear.margins`: margins on the state-space model, the
  sample rate a zero-order hold needs;
* :mod:`~tceas_ctrl.linear.analytic`: the exact-cancellation loop of spec
  section 12;
* :mod:`~tceas_ctrl.linear.maps` and :mod:`~tceas_ctrl.linear.plots`:
  margin maps over operating points and the plots;
* :mod:`~tceas_ctrl.linear.report`: ``tceas-ctrl linear-report``.
"""

from .analytic import analytic_loop, analytic_loop_system
from .linearize import (linear_blocks, linear_loop, linear_plant, loop_transfer,
                        loop_transfer_matrix)
from .margins import DEFAULT_OMEGA, LoopMargins, loop_margins, zoh_sample_rate
from .maps import MarginMap, friction_slope, margin_map
from .report import LinearReportConfig, linear_report
from .points import (LoopPoint, OperatingPointError, frozen_point, points_from_response,
                     static_equilibrium)

__all__ = ["analytic_loop", "analytic_loop_system", "linear_blocks", "linear_loop",
           "linear_plant", "loop_transfer", "loop_transfer_matrix", "LoopMargins",
           "loop_margins", "zoh_sample_rate", "DEFAULT_OMEGA", "LoopPoint",
           "OperatingPointError", "frozen_point", "points_from_response",
           "static_equilibrium", "MarginMap", "margin_map", "friction_slope",
           "LinearReportConfig", "linear_report"]
