"""The headline says what the numbers show, and only that."""

import threading
import time

import numpy as np
import pytest

from tceas_ctrl.lab.headlines import headline, me_gaps
from tceas_ctrl.lab.latest import LatestOnly
from tceas_ctrl.lab.linear_panel import LinearView, linear_view
from tceas_ctrl.lab.runs import LabRun, run_setting
from tceas_ctrl.lab.settings import LabSettings


def _run(controller="ARSTC", me=(1.0, 2.0), moved=0.0, status="ok", cause="", **settings):
    s = LabSettings(**settings)
    metrics = {a: {"Me": v, "Ae": v / 2, "Se": v / 3} for a, v in zip("ha", me)}
    estimates = {"thetahat[0]": np.array([1.0, 1.0 + moved])}
    return LabRun(controller, s, status, cause, metrics=metrics, estimates=estimates,
                  extra={"limited_share": 0.25})


def test_the_papers_gamma_ties_arstc_and_arsc():
    s = LabSettings(T=3.0, compare="ARSC")
    line = headline(run_setting(s), run_setting(s, "ARSC"))
    # with numba and CVODE within 0.01 %; the Python engine's LSODA resolves these errors
    # (0.05 nrad on azimuth) to 0.2 %: then the line says the solver's resolution
    assert line.startswith("estimates move by ")
    assert "in 3 s: ARSTC and ARSC coincide (Me within" in line


def test_a_known_friction_makes_arstc_better_than_arsc():
    s = LabSettings(T=3.0, compare="ARSC", estimate_share=1.0)
    run, other = run_setting(s), run_setting(s, "ARSC")
    gaps = me_gaps(run, other)
    assert all(g < -0.9 for g in gaps.values())
    ratio = other.metrics["h"]["Me"] / run.metrics["h"]["Me"]
    assert headline(run, other).startswith(f"ARSTC's Me is {ratio:.3g} times lower on elevation")


@pytest.mark.parametrize("me, words", [
    ((0.5, 1.5), "50 % lower on elevation and 25 % lower on azimuth than ARSC's"),
    ((1.0005, 4.0), "no different on elevation and 100 % higher on azimuth"),
    ((0.01, 30.0), "100 times lower on elevation and 15 times higher on azimuth"),
])
def test_comparison_words(me, words):
    line = headline(_run(me=me, moved=3e-7, compare="ARSC"),
                    _run("ARSC", me=(1.0, 2.0), compare="ARSC"))
    assert words in line and line.endswith("(estimates move by 3e-07 in 6 s)")


def test_below_the_critical_rate():
    s = LabSettings(implementation="digital", rate=4000.0, T=1.0)
    view = linear_view(s)
    line = headline(run_setting(s), linear=view)
    assert line.startswith(f"ARSTC: below the critical rate (4000 Hz < {view.critical_rate:.0f} "
                           "Hz): unstable: ")


def test_an_unstable_run_above_the_critical_rate_says_so():
    run = _run(status="unstable", cause="it diverged", implementation="digital", rate=8000.0)
    view = LinearView((0, 0, 0, 0), {}, 6000.0)
    assert headline(run, linear=view) == ("ARSTC: unstable: it diverged; 8000 Hz is above the "
                                          "critical rate 6000 Hz")


def test_saturation():
    run = _run(status="saturated", me=(0.1, 70.0), implementation="digital", voltage_limit=500.0)
    assert headline(run) == ("ARSTC: saturated: the 500 V limit holds the voltage on 25 % of "
                             "the samples; Me up to 70 mrad")


def test_a_compared_run_that_failed():
    line = headline(_run(compare="ARC"), _run("ARC", status="failed", cause="ValueError: x"))
    assert line == "ARC (compared): failed: ValueError: x"


def test_alone():
    assert headline(_run(moved=2e-9)) == ("ARSTC: Me 1 mrad on elevation, 2 mrad on azimuth; "
                                          "estimates move by 2e-09 in 6 s")


def test_latest_only_delivers_the_newest_and_skips_the_stale():
    release = threading.Event()
    delivered = []

    def compute(x):
        if x == 0:
            release.wait(5)          # the first is running while the others come in
        return x

    runner = LatestOnly(compute, lambda g, r: delivered.append((g, r)))
    for x in range(5):
        runner.submit(x)
    time.sleep(0.05)
    release.set()
    assert runner.wait(5)
    assert delivered == [(5, 4)]
    assert runner.counts == {"submitted": 5, "dropped": 1, "skipped": 3, "delivered": 1}
    runner.close()


def test_latest_only_delivers_an_exception_as_the_result():
    got = []
    runner = LatestOnly(lambda x: 1 / x, lambda g, r: got.append(r))
    runner.submit(0)
    assert runner.wait(5) and isinstance(got[0], ZeroDivisionError)
    runner.close()


def test_a_difference_below_the_solvers_resolution_is_no_difference():
    run, other = _run(me=(1.0, 2.01), compare="ARSC"), _run("ARSC", me=(1.0, 2.0))
    assert "0.5 % higher on azimuth" in headline(run, other)
    run.extra["angle_tolerance"] = 1e-3 * 0.02 / 10        # Me resolved to 0.02 mrad
    assert headline(run, other).endswith("coincide (Me within 0.5 %, the solver's resolution)")
