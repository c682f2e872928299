"""One digital run: its result, its failure, its metrics rows."""

import math

from tceas_ctrl.digital import DigitalRunSpec, execute_digital, metrics_rows
from tceas_ctrl.outcomes import SATURATED_SHARE
from tceas_ctrl.params import DigitalParams


def test_a_completed_run_has_metrics_and_voltages():
    spec = DigitalRunSpec("ARC", "positioning", digital=DigitalParams(
        rate=5000, voltage_limit=(100.0, 500.0)), gain_scale=0.1, T=0.2)
    result = execute_digital(spec)
    # the start of the positioning command needs some 830 V on the azimuth: at 500 V the
    # run finishes, saturated
    assert result.extra["status"] == "saturated"
    assert result.extra["limited_share"] > SATURATED_SHARE
    assert result.extra["ua_max"] <= 500.0 and result.extra["uh_max"] <= 100.0
    rows = metrics_rows(result)
    assert [r["axis"] for r in rows] == ["h", "a"]
    assert all(math.isfinite(r["Me"]) and r["status"] == "saturated" for r in rows)
    assert rows[1]["umax"] == result.extra["ua_max"]
    assert rows[1]["peak_command"] > 500.0 and "at its limit" in rows[1]["cause"]


def test_an_unstable_run_is_recorded_with_its_cause():
    spec = DigitalRunSpec("ARSTC", "positioning", digital=DigitalParams(rate=1000), T=1.0,
                          road=False)
    result = execute_digital(spec)
    assert result.extra["status"] == "unstable"
    assert "unstable" in result.extra["cause"] or "raised" in result.extra["cause"]
    rows = metrics_rows(result)
    assert all(r["status"] == "unstable" and math.isnan(r["Me"]) for r in rows)


def test_below_its_critical_rate_a_limited_loop_is_a_limit_cycle_not_ok():
    # 10 kHz with one sample of delay: below the paper's gains' critical rate (about
    # 14 kHz), and the 1200 V limit holds the oscillation bounded
    digital = DigitalParams(rate=10_000, delay_samples=1, voltage_limit=(1200.0, 1200.0))
    below = execute_digital(DigitalRunSpec("ARSTC", "positioning", digital=digital, T=1.0))
    assert below.extra["status"] == "limit-cycle", below.extra["cause"]
    assert below.extra["tail_limited_share"] >= 0.5
    assert below.extra["samples_per_reversal"] <= 50
    # twice the rate, the same limit: the loop works
    above = execute_digital(DigitalRunSpec("ARSTC", "positioning", T=1.0, digital=DigitalParams(
        rate=20_000, delay_samples=1, voltage_limit=(1200.0, 1200.0))))
    assert above.extra["status"] == "ok" and above.extra["limited_share"] == 0.0


def test_a_digital_configuration_runs_your_controller(tmp_path):
    import tceas_ctrl as tc
    from tceas_ctrl.digital import digital_configuration
    digital = tc.DigitalParams(rate=10_000.0, encoder_bits=18)
    summary = digital_configuration(tmp_path, digital, controllers=("ARSC",
                                                                    "user_controllers:make_pd"),
                                    references=("positioning",), T=0.2, road=False, jobs=1,
                                    progress=False)
    text = (tmp_path / "metrics.csv").read_text()
    assert text.count("user_controllers:make_pd") == 2            # one row per axis
    assert all(r.extra["status"] == "ok" for r in summary["results"])
    import pytest
    with pytest.raises(ValueError, match=r"gain_scale = 0\.5 is given with the controller"):
        digital_configuration(tmp_path / "b", digital, controllers=("user_controllers:make_pd",),
                              gain_scale=0.5, T=0.2, progress=False)
