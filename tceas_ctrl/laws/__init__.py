"""Pure control-law math: the tracking laws and the projected adaptive law.

* :mod:`~tceas_ctrl.laws.tracking`: ARSTC, ARSC and ARC;
* :mod:`~tceas_ctrl.laws.adaptation`: ``Proj(Gamma tau)`` and its projected
  discrete step;
* :mod:`~tceas_ctrl.laws.sensing`: encoder quantization, sample noise and the
  speed estimators of the digital controller.
"""

from .adaptation import AdaptiveLaw, adaptation_function, project
from .sensing import (BackwardDifference, ExactSpeed, FilteredDifference, SampleNoise,
                      TrackingObserver, quantize, speed_estimator)
from .tracking import VARIANTS, ControlLaw, LawOutput, Variant

__all__ = ["ControlLaw", "LawOutput", "Variant", "VARIANTS", "AdaptiveLaw",
           "adaptation_function", "project", "quantize", "SampleNoise", "ExactSpeed",
           "BackwardDifference", "FilteredDifference", "TrackingObserver", "speed_estimator"]
