"""The interactive lab: move a gain, see the loop change, in the browser or in Jupyter.

``tceas-ctrl lab`` serves it on 127.0.0.1; :func:`app` shows it inline in a
notebook. It needs the ``[lab]`` extra (Panel, with Bokeh for the plots).

The parts, one concept each:

* :mod:`~tceas_ctrl.lab.settings`: what can be moved (:class:`LabSettings`),
  with the bounds and choices the widgets are built from;
* :mod:`~tceas_ctrl.lab.runs`: settings -> loop -> :class:`LabRun`;
* :mod:`~tceas_ctrl.lab.linear_panel`: the loop broken at ``uh`` and ``ua``,
  margins, disk margin, critical sample rate;
* :mod:`~tceas_ctrl.lab.headlines`: the one line that says what the setting shows;
* :mod:`~tceas_ctrl.lab.latest`: only the newest change is computed;
* :mod:`~tceas_ctrl.lab.widgets`, :mod:`~tceas_ctrl.lab.page`,
  :mod:`~tceas_ctrl.lab.server`: the page (Panel), and its server.

The model (settings, runs, linear view, headline, latest) needs no Panel:
it is tested, and usable, without the extra.
"""

import importlib

# the model: light (what the toolbox needs is imported when a run is made); bound here, so
# that a name is the function even after its module of the same name is imported
from .headlines import headline
from .latest import LatestOnly
from .linear_panel import LinearView, linear_view
from .runs import LabRun, run_setting
from .settings import BOUNDS, CHOICES, LabSettings

# the model's names; app, serve and LabApp (the page, which needs Panel) are imported on
# first use, and left out of __all__ so that a star import works without Panel
__all__ = ["LabSettings", "LabRun", "run_setting", "linear_view", "LinearView", "headline",
           "LatestOnly", "BOUNDS", "CHOICES"]

_ORIGIN = {"app": ".page", "LabApp": ".page", "serve": ".server"}

#: What to install when Panel is missing.
MISSING_PANEL = ("the lab needs Panel: pip install \"tceas-ctrl[lab]\" "
                 "(or, in a source tree, pip install \".[lab]\")")


def __getattr__(name):
    if name not in _ORIGIN:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    try:
        import panel  # noqa: F401
    except ImportError as exc:
        raise ImportError(MISSING_PANEL) from exc
    value = getattr(importlib.import_module(_ORIGIN[name], __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(list(globals()) + list(_ORIGIN))
