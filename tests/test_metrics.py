"""Metrics against analytic values of a known error signal."""

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc


def _response(t, eh, ea):
    y = np.vstack([eh, ea])
    return ct.TimeResponseData(t, y, output_labels=["z1h", "z1a"], issiso=False)


def test_sine_error_has_the_analytic_metrics():
    t = np.linspace(0.0, 10.0, 100001)
    amp = 2e-6
    m = tc.tracking_metrics(_response(t, amp * np.sin(2 * np.pi * t), -amp / 2 * np.ones_like(t)))
    assert m.h.Me == pytest.approx(2e-3, rel=1e-6)                 # mrad
    assert m.h.Ae == pytest.approx(2e-3 * 2 / np.pi, rel=1e-4)
    assert m.h.Se == pytest.approx(2e-3 / np.sqrt(2), rel=1e-4)
    assert m.a.Me == pytest.approx(1e-3) and m.a.Ae == pytest.approx(1e-3)
    assert m.a.Se == pytest.approx(0.0, abs=1e-15)
    assert m.dt == pytest.approx(1e-4)


def test_standard_deviation_is_the_population_one():
    t = np.array([0.0, 1.0])
    m = tc.tracking_metrics(_response(t, np.array([1e-6, -1e-6]), np.zeros(2)))
    assert m.h.Se == pytest.approx(1e-3)          # ddof = 0; ddof = 1 would give 1.41e-3


def test_window_selects_the_samples():
    t = np.linspace(0.0, 4.0, 4001)
    e = np.where(t < 2.0, 1e-3, 1e-6)
    m = tc.tracking_metrics(_response(t, e, e), window=(2.0, 4.0))
    assert m.h.Me == pytest.approx(1e-3) and m.window == (2.0, 4.0)
    assert "Me" in str(m) and set(m.to_dict()) == {"h", "a"}


def test_relative_change():
    t = np.linspace(0, 1, 11)
    a = tc.tracking_metrics(_response(t, np.sin(t), np.cos(t)))
    b = tc.tracking_metrics(_response(t, 1.01 * np.sin(t), np.cos(t)))
    assert b.relative_change(a) == pytest.approx(0.01, rel=1e-9)


@pytest.mark.parametrize("make, window, pattern", [
    (lambda: _response(np.array([0.0, 0.1, 0.3]), np.zeros(3), np.zeros(3)), None,
     "not uniform"),
    (lambda: _response(np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)), (0.5, 0.55),
     "holds 1 grid point"),
    (lambda: _response(np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)), (0.5, 0.2),
     "t_end must be > t_start"),
    (lambda: _response(np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)), 3.0,
     "must be a pair"),
    (lambda: _response(np.linspace(0, 1, 11), np.zeros(11), np.zeros(11)), (0.5, 6.0),
     r"must lie in the run \[0, 1\] s"),
    (lambda: _response(np.linspace(0, 1, 3), [0, np.nan, 0], [0, 0, 0]), None, "non-finite"),
    (lambda: ct.TimeResponseData(np.linspace(0, 1, 3), np.zeros((1, 3)), output_labels=["y"],
                                 issiso=False),
     None, "no output 'z1h'"),
])
def test_bad_responses(make, window, pattern):
    with pytest.raises(ValueError, match=pattern):
        tc.tracking_metrics(make(), window=window)
