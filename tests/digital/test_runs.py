"""One digital run: its result, its failure, its metrics rows."""

import math

from tceas_ctrl.digital import DigitalRunSpec, execute_digital, metrics_rows
from tceas_ctrl.params import DigitalParams


def test_a_completed_run_has_metrics_and_voltages():
    spec = DigitalRunSpec("ARC", "positioning", digital=DigitalParams(
        rate=5000, voltage_limit=(100.0, 500.0)), gain_scale=0.1, T=0.2)
    result = execute_digital(spec)
    assert result.extra["status"] == "ok"
    assert result.extra["ua_max"] <= 500.0 and result.extra["uh_max"] <= 100.0
    rows = metrics_rows(result)
    assert [r["axis"] for r in rows] == ["h", "a"]
    assert all(math.isfinite(r["Me"]) and r["status"] == "ok" for r in rows)
    assert rows[1]["umax"] == result.extra["ua_max"]


def test_an_unstable_run_is_recorded_with_its_cause():
    spec = DigitalRunSpec("ARSTC", "positioning", digital=DigitalParams(rate=1000), T=1.0,
                          road=False)
    result = execute_digital(spec)
    assert result.extra["status"] == "failed"
    assert "unstable" in result.extra["cause"] or "raised" in result.extra["cause"]
    rows = metrics_rows(result)
    assert all(r["status"] == "failed" and math.isnan(r["Me"]) for r in rows)
