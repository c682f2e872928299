"""The lab's widgets, built from the tables of :mod:`tceas_ctrl.lab.settings`.

Every number gets a slider bounded by its :class:`~tceas_ctrl.lab.settings.Bound`
(a discrete slider on a 1-1.5-2-3-5-7 ladder for a range that spans decades),
every choice a selector of its :data:`~tceas_ctrl.lab.settings.CHOICES`, so
nothing the toolbox would refuse can be entered. Needs Panel (``[lab]``).
"""

import math

import numpy as np
import panel as pn

from .settings import BOUNDS, CHOICES, LabSettings

__all__ = ["ladder", "make_widgets", "settings_from", "OPTIONAL"]

#: Settings that may be None, with the checkbox that says so: (label, True means None).
OPTIONAL = {"encoder_bits": ("exact angles", True), "voltage_limit": ("limit the voltage", False)}

_MANTISSAS = (1.0, 1.5, 2.0, 3.0, 5.0, 7.0)


def ladder(low, high, anchor=1.0):
    """Values ``anchor x m x 10^k`` (m in 1, 1.5, 2, 3, 5, 7) within ``[low, high]``, ends included.

    Examples
    --------
    >>> ladder(0.1, 1.0)
    [0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.0]
    """
    values = {float(low), float(high)}
    for k in range(math.floor(math.log10(low / anchor)) - 1,
                   math.ceil(math.log10(high / anchor)) + 1):
        for m in _MANTISSAS:
            v = float(f"{anchor * m * 10.0 ** k:.6g}")
            if low <= v <= high:
                values.add(v)
    return sorted(values)


def _label(name, bound):
    text = bound.label or name
    return f"{text} ({bound.unit})" if bound.unit else text


def _number_widget(name, value, bound):
    label = _label(name, bound)
    if bound.log:
        anchor = value if value is not None else 1.0
        options = ladder(bound.low, bound.high, anchor if bound.low <= anchor else 1.0)
        value = min(options, key=lambda v: abs(math.log(v / value)))
        return pn.widgets.DiscreteSlider(label=label, options={f"{v:g}": v for v in options},
                                         value=value, width=280)
    if bound.integer:
        return pn.widgets.IntSlider(label=label, start=int(bound.low), end=int(bound.high),
                                    step=int(bound.step or 1), value=int(value), width=280)
    return pn.widgets.FloatSlider(label=label, start=bound.low, end=bound.high,
                                  step=bound.step, value=value, width=280)


def make_widgets(settings, controllers):
    """``{setting: widget}`` for every field of `settings`, plus the checkboxes of :data:`OPTIONAL`.

    Parameters
    ----------
    settings : LabSettings
        The values the widgets start at.
    controllers : sequence of str
        The controllers offered: the paper's, then yours (``"module:function"``).
    """
    w = {}
    w["controller"] = pn.widgets.Select(label="controller", options=list(controllers),
                                        value=settings.controller, width=280)
    w["compare"] = pn.widgets.Select(label="compare with", options=["none", *controllers],
                                     value=settings.compare, width=280)
    for name, choices in CHOICES.items():
        if name in w:
            continue
        value = getattr(settings, name)
        if len(choices) <= 4:
            w[name] = pn.widgets.RadioButtonGroup(label=name.replace("_", " "),
                                                  options=list(choices), value=value,
                                                  width=280)
        else:
            w[name] = pn.widgets.Select(label=name.replace("_", " "), options=list(choices),
                                        value=value, width=280)
    for name, bound in BOUNDS.items():
        value = getattr(settings, name)
        default = getattr(LabSettings, name)
        w[name] = _number_widget(name, value if value is not None else
                                 (default if default is not None else bound.high), bound)
    for name, (label, none_when) in OPTIONAL.items():
        w[name + "_none"] = pn.widgets.Checkbox(
            label=label, value=(getattr(settings, name) is None) == none_when)
    for name, widget in w.items():       # a handle for the page's tests and stylesheets
        widget.css_classes = [f"tceas-w-{name}"]
    return w


def settings_from(widgets):
    """The :class:`LabSettings` the widgets hold (raises ValueError as LabSettings does)."""
    values = {}
    for name in LabSettings.__dataclass_fields__:
        value = widgets[name].value
        if isinstance(value, np.generic):
            value = value.item()
        values[name] = value
    for name, (_, none_when) in OPTIONAL.items():
        if widgets[name + "_none"].value == none_when:
            values[name] = None
    return LabSettings(**values)
