"""Pure control-law math: the tracking laws and the projected adaptive law.

* :mod:`~tceas_ctrl.laws.tracking`: ARSTC, ARSC and ARC;
* :mod:`~tceas_ctrl.laws.adaptation`: ``Proj(Gamma tau)``.
"""

from .adaptation import AdaptiveLaw, adaptation_function, project
from .tracking import VARIANTS, ControlLaw, LawOutput, Variant

__all__ = ["ControlLaw", "LawOutput", "Variant", "VARIANTS", "AdaptiveLaw",
           "adaptation_function", "project"]
