"""The docs' parameter tables, written at build time from :mod:`tceas_ctrl.params`.

Values are the dataclasses' defaults, meanings are the first sentence of each
attribute's numpydoc entry; so the page cannot drift from the code. Units:
the plant's come from ``PlantParams._UNITS`` (the table its validation uses);
the others are listed below, and :func:`parameters_rst` refuses a field
without one, so a new parameter cannot be published without its unit.
"""

import dataclasses
import re

from numpydoc.docscrape import ClassDoc

from tceas_ctrl.params import (THETA_NAMES, AdaptationParams, AxisFriction, ControllerGains,
                               FrictionParams, PlantParams)
from tceas_ctrl.reporting import format_number

__all__ = ["FRICTION_UNITS", "GAIN_UNITS", "parameters_rst"]

#: Units of the friction model of one axis (spec section 5).
FRICTION_UNITS = {"fs1": "N m", "fs2": "s/rad", "fs3": "s/rad", "fc1": "N m", "fc2": "s/rad",
                  "fb1": "N m s/rad"}

#: Units of the controller gains (spec section 7).
GAIN_UNITS = {"k1": "1/s", "k2": "1/s", "k2s": "1/s", "robust": "-", "eps": "rad^2/s^3",
              "delta_d": "rad/s^2"}

#: Units of each friction amplitude theta_i (the estimated quantities).
_THETA_UNITS = {"fs1": "N m", "fc1": "N m", "fb1": "N m s/rad"}

#: Gamma_ii has the unit theta_i^2 s^2/rad^2: V2 = z'z/2 + theta~' Gamma^-1 theta~/2 is in
#: rad^2/s^2 (spec section 8).
_GAMMA_UNITS = {"N m": "(N m s/rad)^2", "N m s/rad": "(N m s^2/rad^2)^2"}

_DIGITS = 6


def _meanings(cls):
    """Attribute name -> first sentence of its numpydoc description."""
    out = {}
    for entry in ClassDoc(cls, config={"show_class_members": False})["Attributes"]:
        text = " ".join(entry.desc).strip()
        if not entry.type:          # a paragraph numpydoc read as an attribute
            continue
        sentence = _first_sentence(text)
        for name in entry.name.split(","):
            out[name.strip()] = sentence
    return out


def _first_sentence(text):
    """Up to the first '.', ';' or ':' that ends a clause outside parentheses."""
    depth = 0
    for i, char in enumerate(text):
        depth += {"(": 1, "[": 1, ")": -1, "]": -1}.get(char, 0)
        if depth == 0 and char in ".;:" and (i + 1 == len(text) or text[i + 1] == " "):
            return text[:i]
    return text


def _strip_unit(sentence, unit):
    """'Coulomb amplitude, N m (...)' -> 'Coulomb amplitude (...)': the unit has its column."""
    return re.sub(rf", {re.escape(unit)}(?= \(|$)", "", sentence, count=1)


def _cell(value):
    if value is None:
        return "not used"
    if isinstance(value, str):
        return f"``{value!r}``"
    return format_number(float(value), _DIGITS)


def _list_table(title, header, rows, widths):
    lines = [f".. list-table:: {title}", "   :header-rows: 1", f"   :widths: {widths}", ""]
    # a lone '-' would be read as a bullet list: a dimensionless unit says so
    rows = [[("none" if cell == "-" else cell) for cell in row] for row in rows]
    for row in [header] + rows:
        lines.append(f"   * - {row[0]}")
        lines.extend(f"     - {cell}" for cell in row[1:])
    return lines + [""]


def _check_units(cls, units):
    names = [f.name for f in dataclasses.fields(cls)]
    missing = [n for n in names if n not in units]
    if missing:
        raise ValueError(f"the docs' parameter table has no unit for {cls.__name__} "
                         f"field(s) {missing}: add them to docs/parameter_tables.py")
    return names


def _plant_rows():
    units = PlantParams._UNITS
    meanings = _meanings(PlantParams)
    default = PlantParams()
    return [[f"``{name}``", _cell(getattr(default, name)), units[name],
             _strip_unit(meanings[name], units[name])]
            for name in _check_units(PlantParams, units)]


def _friction_rows():
    friction = FrictionParams()
    meanings = _meanings(AxisFriction)
    return [[f"``{name}``", _cell(getattr(friction.h, name)), _cell(getattr(friction.a, name)),
             FRICTION_UNITS[name], _strip_unit(meanings[name], FRICTION_UNITS[name])]
            for name in _check_units(AxisFriction, FRICTION_UNITS)]


def _gain_rows():
    gains = ControllerGains()
    meanings = _meanings(ControllerGains)
    rows = []
    for name in _check_units(ControllerGains, GAIN_UNITS):
        value = getattr(gains, name)
        h, a = (value if isinstance(value, tuple) else (value, value))
        rows.append([f"``{name}``", _cell(h), _cell(a), GAIN_UNITS[name],
                     _strip_unit(meanings[name], GAIN_UNITS[name])])
    return rows


def _adaptation_rows():
    adaptation = AdaptationParams()
    rows = []
    for i, theta in enumerate(THETA_NAMES):
        unit = _THETA_UNITS[theta[:3]]
        rows.append([f"``{theta}``", _cell(adaptation.gamma[i]), _GAMMA_UNITS[unit],
                     _cell(adaptation.theta_min[i]), _cell(adaptation.theta_max[i]), unit])
    return rows


def parameters_rst():
    """The reStructuredText of the four parameter tables (plant, friction, gains, adaptation).

    Returns
    -------
    str
        Four ``list-table`` directives with the defaults of
        :class:`~tceas_ctrl.params.PlantParams`, :class:`~tceas_ctrl.params.FrictionParams`,
        :class:`~tceas_ctrl.params.ControllerGains` and
        :class:`~tceas_ctrl.params.AdaptationParams`.

    Raises
    ------
    ValueError
        If a field of one of those classes has no unit here.
    """
    _check_units(AdaptationParams, {"gamma": 0, "theta_min": 0, "theta_max": 0,
                                    "theta_hat0": 0})
    theta_hat0 = AdaptationParams().theta_hat0
    lines = [".. This file is written by docs/parameter_tables.py at every build; do not edit.",
             ""]
    lines += _list_table("Plant (:class:`~tceas_ctrl.params.PlantParams`)",
                         ["name", "default", "unit", "meaning"], _plant_rows(), "12 14 14 60")
    lines += _list_table("Friction (:class:`~tceas_ctrl.params.FrictionParams`, "
                         "one :class:`~tceas_ctrl.params.AxisFriction` per axis)",
                         ["name", "h axis", "a axis", "unit", "meaning"], _friction_rows(),
                         "10 12 12 14 52")
    lines += _list_table("Gains (:class:`~tceas_ctrl.params.ControllerGains`)",
                         ["name", "h axis", "a axis", "unit", "meaning"], _gain_rows(),
                         "10 12 12 14 52")
    lines += _list_table("Adaptation (:class:`~tceas_ctrl.params.AdaptationParams`): "
                         "the diagonal of Gamma and the box of theta",
                         ["theta", "Gamma", "unit of Gamma", "theta_min", "theta_max",
                          "unit of theta"], _adaptation_rows(), "12 12 22 14 14 26")
    lines += [f"``theta_hat0`` (the initial estimate): "
              f"{'theta_min' if theta_hat0 is None else theta_hat0} by default. "
              "A diagonal entry of Gamma has the unit of its theta squared times "
              "s\\ :sup:`2`/rad\\ :sup:`2`, so that the Lyapunov function "
              ":math:`V_2 = z^T z/2 + \\tilde\\theta^T \\Gamma^{-1} \\tilde\\theta/2` has one "
              "unit (spec section 8).", ""]
    return "\n".join(lines)
