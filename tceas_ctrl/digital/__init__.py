"""The digital-implementation study: does sampling, quantization and saturation explain
the paper's magnitudes? (``tceas-ctrl digital``)

* :mod:`~tceas_ctrl.digital.design`: the gain design rule for a sample rate
  and the realistic configuration the study starts from;
* :mod:`~tceas_ctrl.digital.runs`: one sampled-data run, its specification
  and its metrics;
* :mod:`~tceas_ctrl.digital.study`: the plan of the full study, its
  execution and its results (numbers only);
* :mod:`~tceas_ctrl.digital.figures` and :mod:`~tceas_ctrl.digital.report`:
  rendering of those results.
"""

from .design import (DESIGN_PHASE_MARGIN, REALISTIC, ActuatorDesign, DesignError,
                     actuator_gain_scale, crossover_hz, design_gain_scale, phase_margins)
from .runs import DigitalRunSpec, execute_digital, metrics_rows
from .study import DigitalStudy, digital_configuration, digital_study, run_study

__all__ = ["DESIGN_PHASE_MARGIN", "REALISTIC", "ActuatorDesign", "DesignError",
           "actuator_gain_scale", "crossover_hz", "design_gain_scale", "phase_margins",
           "DigitalRunSpec",
           "execute_digital", "metrics_rows", "DigitalStudy", "run_study", "digital_study",
           "digital_configuration"]
