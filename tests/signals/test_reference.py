"""Reference signals: analytic derivatives, the servo switch, user signals."""

import numpy as np
import pytest

from tceas_ctrl.signals import (CallableReference, PositioningReference, SampledReference,
                                ServoReference, as_reference)


def _check_derivatives(signal, times, h=1e-6, rtol=1e-6, atol=1e-8):
    for t in times:
        xp, vp, _ = signal(t + h)
        xm, vm, _ = signal(t - h)
        _, v, a = signal(t)
        np.testing.assert_allclose((xp - xm) / (2 * h), v, rtol=rtol, atol=atol)
        np.testing.assert_allclose((vp - vm) / (2 * h), a, rtol=rtol, atol=atol)


def test_positioning_values_and_derivatives():
    ref = PositioningReference()
    xd, vd, ad = ref(0.0)
    assert xd.tolist() == [0.0, 0.0] and vd.tolist() == [0.0, 0.0]
    np.testing.assert_allclose(ad, [0.2, 1.2])
    np.testing.assert_allclose(ref(10.0)[0], [0.1, 0.6])
    _check_derivatives(ref, np.linspace(0.05, 4, 17))


def test_servo_derivatives_on_both_sides_of_the_switch():
    ref = ServoReference()
    _check_derivatives(ref, list(np.linspace(0.1, 2.9, 8)) + list(np.linspace(3.01, 9.9, 12)))


def test_servo_is_c1_with_the_acceleration_jump_of_the_spec():
    ref = ServoReference()
    before, after = ref(3.0 - 1e-12), ref(3.0 + 1e-12)
    np.testing.assert_allclose(before[0], after[0], atol=1e-10)
    np.testing.assert_allclose(before[1], after[1], atol=1e-10)
    np.testing.assert_allclose(after[2] - before[2], [0.064, 0.128], rtol=1e-6)


def test_servo_equals_positioning_before_the_switch():
    for t in (0.5, 2.0, 2.999):
        np.testing.assert_array_equal(np.concatenate(ServoReference()(t)),
                                      np.concatenate(PositioningReference()(t)))


def test_array_evaluation_shape():
    xd, vd, ad = ServoReference()(np.linspace(0, 10, 11))
    assert xd.shape == vd.shape == ad.shape == (2, 11)


def test_sampled_reference_reproduces_a_smooth_curve():
    truth = ServoReference(t_switch=100.0)     # smooth positioning over the sampled span
    t = np.linspace(0, 5, 501)
    ref = SampledReference(t, truth(t)[0])
    for tq in (0.33, 1.7, 4.2):
        for got, want in zip(ref(tq), truth(tq)):
            np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-6)
    _check_derivatives(ref, [0.5, 2.5], h=1e-5, rtol=1e-4, atol=1e-6)
    # at the first sample it already moves (the initial state takes that speed)
    np.testing.assert_allclose(ref(0.0)[1], truth(0.0)[1], atol=1e-6)
    # outside the samples: held, at rest
    x, v, a = ref(6.0)
    np.testing.assert_allclose(x, truth(5.0)[0])
    assert v.tolist() == a.tolist() == [0.0, 0.0]


def test_callable_reference():
    ref = as_reference(lambda t: ((t, 2 * t), (1.0, 2.0), (0.0, 0.0)))
    assert isinstance(ref, CallableReference)
    assert ref.evaluate(0.5) == (0.5, 1.0, 1.0, 2.0, 0.0, 0.0)


@pytest.mark.parametrize("build, error, pattern", [
    (lambda: as_reference("ramp"), ValueError, r"reference = 'ramp' is not allowed"),
    (lambda: as_reference(3.0), TypeError, r"reference = 3\.0 is not allowed"),
    (lambda: CallableReference(lambda t: (0.0, 0.0)), ValueError, r"must return three pairs"),
    (lambda: CallableReference(lambda t: ((np.nan, 0), (0, 0), (0, 0))), ValueError, "finite"),
    (lambda: SampledReference([0, 1, 2], [[0, 0]] * 3), ValueError, "at least 6 samples"),
    (lambda: SampledReference([0, 1, 1, 2, 3, 4], [[0, 0]] * 6), ValueError,
     "strictly increasing"),
    (lambda: SampledReference(range(6), [[0, 0, 0]] * 6), ValueError, r"x has shape"),
    (lambda: ServoReference(omega=-1.0), ValueError, r"omega = -1\.0"),
])
def test_bad_references(build, error, pattern):
    with pytest.raises(error, match=pattern):
        build()


def test_vectorized_references_equal_the_scalar_ones():
    from tceas_ctrl.signals.reference import (CallableReference, PositioningReference,
                                              SampledReference, ServoReference)

    class Shifted(PositioningReference):
        """A subclass that changes evaluate only: its vectorized form must follow it."""

        def evaluate(self, t):
            return super().evaluate(t + 1.0)

    servo = ServoReference()
    t_switch = servo.t_switch
    times = np.concatenate([np.linspace(-1.0, 12.0, 301),
                            [t_switch, np.nextafter(t_switch, 0), np.nextafter(t_switch, 9)]])
    grid = np.linspace(0.0, 10.0, 40)
    signals = [PositioningReference(), servo, Shifted(),
               SampledReference(grid, np.c_[np.sin(grid), np.cos(grid)]),
               CallableReference(lambda t: ((0.1 * t, 0.0), (0.1, 0.0), (0.0, 0.0)))]
    for signal in signals:
        many = signal.evaluate_many(times)
        one = np.array([signal.evaluate(float(t)) for t in times]).T
        np.testing.assert_allclose(many, one, rtol=1e-14, atol=1e-15,
                                   err_msg=type(signal).__name__)
