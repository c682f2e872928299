"""What happened in a run, from its samples: the rules of tceas_ctrl.outcomes."""

import numpy as np
import pytest

from tceas_ctrl.outcomes import (CYCLE_SAMPLES, SATURATED_SHARE, classify_samples, failed,
                                 unstable)

N = 4000


def _samples(ua, limit=1200.0, uh=None):
    uh = np.zeros(N) if uh is None else uh
    applied = {k: np.clip(v, -limit, limit) for k, v in (("uh", uh), ("ua", ua))}
    return {"uh": applied["uh"], "ua": applied["ua"], "uh_cmd": uh, "ua_cmd": ua,
            "sat_h": (np.abs(uh) > limit).astype(float),
            "sat_a": (np.abs(ua) > limit).astype(float)}


def test_a_voltage_inside_its_limit_is_ok():
    outcome = classify_samples(_samples(500.0 * np.sin(np.linspace(0, 20, N))))
    assert outcome.status == "ok" and outcome.limited_share == 0.0 and outcome.reason == ""
    assert outcome.peak_command_a == pytest.approx(500.0, rel=1e-3)


def test_a_start_at_the_limit_is_saturated_not_a_cycle():
    ua = np.where(np.arange(N) < 200, 3000.0, 100.0)          # 5 % of the run, at the start
    outcome = classify_samples(_samples(ua))
    assert outcome.status == "saturated" and outcome.limited_share == pytest.approx(0.05)
    assert outcome.peak_command_a == 3000.0


def test_a_slow_swing_at_the_limit_is_saturated_and_a_fast_one_a_limit_cycle():
    t = np.arange(N)
    # at the limit three quarters of the time, reversing every 400 samples (25 Hz at 10 kHz)
    slow = classify_samples(_samples(2400.0 * np.sign(np.sin(np.pi * t / 400))))
    assert slow.status == "saturated" and slow.samples_per_reversal > CYCLE_SAMPLES
    # the same, reversing every 3 samples
    fast = classify_samples(_samples(2400.0 * np.sign(np.sin(np.pi * (t + 0.5) / 3))))
    assert fast.status == "limit-cycle" and fast.samples_per_reversal <= CYCLE_SAMPLES
    assert "horizontal voltage is at its limit" in fast.reason


def test_the_shares_are_the_stated_thresholds():
    just_below = np.where(np.arange(N) < SATURATED_SHARE * N, 3000.0, 0.0)
    assert classify_samples(_samples(just_below)).status == "ok"
    above = np.where(np.arange(N) < SATURATED_SHARE * N + 1, 3000.0, 0.0)
    assert classify_samples(_samples(above)).status == "saturated"


def test_runs_that_did_not_finish():
    assert unstable("qh = 26 rad at t = 0.01 s").status == "unstable"
    outcome = failed(ValueError("bad\nthing"))
    assert outcome.status == "failed" and outcome.reason == "ValueError: bad thing"


def test_a_cycle_on_one_axis_is_found_while_the_other_is_pinned():
    t = np.arange(N)
    pinned = 5000.0 * np.ones(N)                            # vertical at its limit throughout
    cycling = 2400.0 * np.sign(np.sin(np.pi * (t + 0.5) / 3))
    outcome = classify_samples(_samples(cycling, uh=pinned))
    assert outcome.status == "limit-cycle" and "horizontal voltage" in outcome.reason
