"""The requirements search: the cheapest configuration that reaches a target, or 'not reachable'."""

import math

import pytest

from tceas_ctrl.digital import DigitalRunSpec, execute_digital
from tceas_ctrl.digital.requirements import (COST_ORDER, RequirementGrid, cost_key,
                                             search_requirements, write_requirements)
from tceas_ctrl.params import DigitalParams

#: Two configurations: 20-bit encoders reach about 3 mrad at the actuator's gains, 18-bit
#: ones (cheaper, so tried first) about 10 (measured; the test reruns what it finds)
SMALL = RequirementGrid(rates=(10000.0,), bits=(18, 20), estimators=("observer",),
                        delays=(1,), voltages=(1200.0,))


def test_the_cheapest_feasible_configuration_reruns_to_the_target(tmp_path):
    search = search_requirements(5.0, axes=("h",), grid=SMALL, count=1, T=1.5, jobs=1)
    assert search.reachable
    best = search.feasible[0]
    assert [r["encoder_bits"] for r in search.evaluated] == [18, 20]    # cheapest first
    assert not search.evaluated[0]["feasible"] and best["encoder_bits"] == 20
    # rerun it as the search ran it: ok, and the target met
    digital = DigitalParams(rate=best["rate_hz"], encoder_bits=20, speed_estimator="observer",
                            delay_samples=1, voltage_limit=(1200.0, 1200.0))
    for reference in ("positioning", "servo"):
        run = execute_digital(DigitalRunSpec("ARSTC", reference, digital=digital,
                                             gain_scale=best["gain_scale"], T=1.5))
        assert run.extra["status"] == "ok" and run.metrics["h"]["Me"] <= 5.0
    assert min(best["pm_h"], best["pm_a"]) >= 45.0
    assert "The cheapest configuration that reaches Me <= 5 mrad on the vertical axis: " \
        "20-bit encoders, 10000 Hz, 1200 V" in search.answer()
    files = write_requirements(search, tmp_path)
    assert (tmp_path / "requirements.md").read_text().count("| 20 | 1e+04 | 1200 |") == 2
    assert files == ["requirements.csv", "requirements.md"]


def test_an_impossible_target_is_not_reachable():
    search = search_requirements(1e-6, grid=SMALL, T=0.5, jobs=1)
    assert not search.reachable and search.untried == 0
    assert search.answer().startswith("Not reachable with these grids: no configuration of "
                                      "the 2 tried")


def test_the_search_stops_when_it_holds_the_cheapest():
    grid = RequirementGrid(rates=(10000.0,), bits=(20, 22), estimators=("observer",),
                           delays=(1,), voltages=(1200.0,))
    search = search_requirements(5.0, axes=("h",), grid=grid, count=1, T=1.5, jobs=1)
    assert [r["encoder_bits"] for r in search.evaluated] == [20] and search.untried == 1


def test_the_cost_order_is_documented_and_can_be_changed():
    grid = RequirementGrid(rates=(5000.0, 10000.0), bits=(18, 20), estimators=("observer",),
                           delays=(1,), voltages=(600.0,))
    by_bits = [(c.encoder_bits, c.rate) for c in grid.configurations()]
    assert by_bits == [(18, 5000.0), (18, 10000.0), (20, 5000.0), (20, 10000.0)]
    by_rate = [(c.encoder_bits, c.rate) for c in grid.configurations(("rate", "encoder_bits"))]
    assert by_rate == [(18, 5000.0), (20, 5000.0), (18, 10000.0), (20, 10000.0)]
    assert COST_ORDER[0] == "encoder_bits"
    with pytest.raises(ValueError, match=r"order = \['price'\] is not allowed"):
        cost_key(DigitalParams(), ("price",))
    with pytest.raises(ValueError, match=r"target_me = 0\.0 is not allowed"):
        search_requirements(0.0, grid=SMALL)
    with pytest.raises(ValueError, match=r"estimators\[\] = 'magic' is not allowed"):
        RequirementGrid(estimators=("magic",))
    assert math.isinf(cost_key(DigitalParams(encoder_bits=None))[2])   # no limit: dearest
