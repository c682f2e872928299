"""Collection of the whole tree (the doctests of tceas_ctrl included).

The lab's page modules import Panel, an optional extra (``[lab]``): without it
their doctests are not collected (the lab's model, which needs no Panel, is).
"""

import importlib.util

collect_ignore = []
if importlib.util.find_spec("panel") is None:
    collect_ignore += [f"tceas_ctrl/lab/{name}.py" for name in ("page", "server", "widgets")]
