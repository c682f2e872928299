"""The docs' parameter tables are written from tceas_ctrl.params (docs/parameter_tables.py)."""

import dataclasses
import sys

import pytest
from docs_site import REPO

pytest.importorskip("numpydoc", reason="the tables read numpydoc docstrings; numpydoc comes "
                    "with the docs extra: pip install '.[docs]'")
sys.path.insert(0, str(REPO / "docs"))
import parameter_tables  # noqa: E402

from tceas_ctrl.params import PlantParams  # noqa: E402


def rows(rst):
    """Each list-table row as its list of cells."""
    out, row = [], None
    for line in rst.splitlines():
        if line.startswith("   * - "):
            row = [line[7:]]
            out.append(row)
        elif line.startswith("     - ") and row is not None:
            row.append(line[7:])
    return out


def test_every_plant_field_has_its_default_and_unit():
    table = {r[0]: r for r in rows(parameter_tables.parameters_rst())}
    for f in dataclasses.fields(PlantParams):
        name, value, unit, meaning = table[f"``{f.name}``"]
        assert float(value) == pytest.approx(getattr(PlantParams(), f.name), rel=1e-5)
        assert unit == PlantParams._UNITS[f.name].replace("-", "none") and meaning


def test_friction_gains_and_adaptation_are_per_axis_or_per_theta():
    table = {r[0]: r for r in rows(parameter_tables.parameters_rst())}
    assert table["``fs1``"][1:4] == ["42", "90", "N m"]
    assert table["``k1``"][1:4] == ["5000", "8500", "1/s"]
    assert table["``fb1a``"][1:] == ["4", "(N m s^2/rad^2)^2", "0", "500", "N m s/rad"]


def test_a_field_without_a_unit_is_refused(monkeypatch):
    units = dict(parameter_tables.FRICTION_UNITS)
    del units["fc2"]
    monkeypatch.setattr(parameter_tables, "FRICTION_UNITS", units)
    with pytest.raises(ValueError, match=r"no unit for AxisFriction field\(s\) \['fc2'\]"):
        parameter_tables.parameters_rst()
