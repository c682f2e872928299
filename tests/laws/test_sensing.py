"""Encoder quantization, sample noise and the speed estimators (pure math)."""

import math

import numpy as np
import pytest

from tceas_ctrl.laws.sensing import (BackwardDifference, FilteredDifference, SampleNoise,
                                     TrackingObserver, quantize, speed_estimator)


def test_quantize_rounds_to_the_nearest_step():
    step = 2 * math.pi / 2**10
    for angle in (0.0, 0.1, -0.37, 1.234567, 0.5 * step, -0.49 * step):
        q = quantize(angle, 10)
        assert abs(q - angle) <= 0.5 * step + 1e-15
        assert abs(q / step - round(q / step)) < 1e-9
    np.testing.assert_allclose(quantize(np.array([0.1, -0.37]), 10),
                               [quantize(0.1, 10), quantize(-0.37, 10)])


def test_sample_noise_is_a_pure_function_of_the_sample():
    a, b = SampleNoise(1e-3, seed=4), SampleNoise(1e-3, seed=4)
    forward = [a(k) for k in (0, 5000, 3, 9000)]
    backward = [b(k) for k in (9000, 3, 5000, 0)][::-1]
    assert forward == backward
    values = np.array([a(k) for k in range(20000)])
    assert abs(values.std() - 1e-3) < 5e-5 and abs(values.mean()) < 5e-5
    assert SampleNoise(1e-3, seed=5)(0) != a(0)


def test_backward_difference_is_exact_on_a_ramp():
    Ts, w = 1e-3, 0.7
    est = BackwardDifference(Ts)
    state = est.initial(0.2, w)
    for k in range(5):
        state, w_hat = est.step(state, 0.2 + w * k * Ts, None)
        assert w_hat == pytest.approx(w, rel=1e-12)


@pytest.mark.parametrize("cls", [FilteredDifference, TrackingObserver])
def test_filtered_estimators_follow_a_constant_speed_and_reject_a_step_of_noise(cls):
    Ts, w = 1e-4, -1.3
    est = cls(Ts, 500.0)
    state = est.initial(0.0, w)
    for k in range(50):
        state, w_hat = est.step(state, w * k * Ts, None)
        assert w_hat == pytest.approx(w, rel=1e-9)
    # one quantum of angle error: the plain difference jumps by quantum / Ts
    quantum = 1e-5
    state, w_hat = est.step(state, w * 50 * Ts + quantum, None)
    assert abs(w_hat - w) < 0.5 * quantum / Ts


def test_observer_poles_are_where_designed():
    Ts, fb = 1e-4, 300.0
    obs = TrackingObserver(Ts, fb)
    roots = np.roots([1.0, -(2 - obs.alpha - obs.beta), 1 - obs.alpha])
    np.testing.assert_allclose(roots, [math.exp(-2 * math.pi * fb * Ts)] * 2, rtol=1e-6)


@pytest.mark.parametrize("kind, kwargs, match", [
    ("filtered", {"bandwidth": 6000.0}, "cutoff = 6000.0 is not allowed"),
    ("observer", {"bandwidth": -1.0}, "bandwidth = -1.0 is not allowed"),
    ("median", {}, "speed_estimator = 'median' is not allowed"),
])
def test_bad_estimators_are_refused(kind, kwargs, match):
    with pytest.raises(ValueError, match=match):
        speed_estimator(kind, 1e-4, **kwargs)
