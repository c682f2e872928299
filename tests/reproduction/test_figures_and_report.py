"""Issue 12: difference panels, scaled units, estimates against the truth, the ideal
figures, captions that fit, a report rendered from computed numbers, the bounds check."""

import dataclasses

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from tceas_ctrl.model.vehicle import VehicleParams
from tceas_ctrl.params import AdaptationParams, FrictionParams, THETA_NAMES
from tceas_ctrl.plotting import error_unit
from tceas_ctrl.reproduction import check_claims
from tceas_ctrl.reproduction.figures import figure, figure_runs, scaled_unit, write_figure
from tceas_ctrl.reproduction.paper import FIGURES
from tceas_ctrl.reproduction.analysis import (BOUNDS_SLACK, THETA_UNITS, _prediction,
                                              analyse_report, estimate_bounds, figure_stem,
                                              largest_difference)
from tceas_ctrl.reproduction.report import render_reproduction_report
from tceas_ctrl.simulation import DEFAULT_SOLVER

ESTIMATES_CLAIM = "the estimates stay in [theta_min, theta_max]"


@pytest.fixture(scope="module")
def study(short_run):
    return short_run


@pytest.fixture(scope="module")
def results(study):
    return study[1]["results"]


def _meta(results):
    return {"command": "test", "version": "0", "T": 0.3, "dt": 1e-3, "seed": 0,
            "road_class": "E", "jobs": 1, "runs": len(results), "wall": 1.0,
            "sim_wall": 2.0, "solver": {**DEFAULT_SOLVER, "atol": dict(DEFAULT_SOLVER["atol"])}}


def _drawn(fig):
    FigureCanvasAgg(fig).draw()
    return fig


def _scaled(results, name, factor):
    """`results` with signal `name` of every run multiplied by `factor`."""
    return {k: dataclasses.replace(r, signals={**r.signals, name: factor * r.signals[name]})
            for k, r in results.items()}


def test_scaled_unit_picks_the_prefix_from_the_data():
    assert scaled_unit([6e-13, -2e-13], "rad") == (1e12, "prad")
    assert scaled_unit([-0.004], "V") == (1e3, "mV")
    assert scaled_unit([50.0], "V") == (1.0, "V")
    assert scaled_unit([0.0], "V") == (1.0, "V")
    scale, unit = scaled_unit([3e-19], "rad")                 # below femto: still femto
    assert unit == "frad" and scale == pytest.approx(1e15)


@pytest.mark.parametrize("number", [n for n, f in FIGURES.items() if f[0] == "errors"])
def test_error_figures_have_a_difference_panel_equal_to_the_data(results, number):
    _, reference, axis, _ = FIGURES[number]
    fig = _drawn(figure(number, results))
    top, bottom = fig.axes
    diff = (results[("road", reference, "ARSTC")].signal(f"z1{axis}")
            - results[("road", reference, "ARSC")].signal(f"z1{axis}"))
    scale, unit = scaled_unit(diff, "rad")
    np.testing.assert_array_equal(bottom.lines[0].get_ydata(), scale * diff)
    assert f"({unit})" in bottom.get_ylabel()
    largest, _ = largest_difference(results, "road", reference, f"z1{axis}")
    title = bottom.get_title().replace("\n", " ")               # wrapped to the figure
    assert largest == np.max(np.abs(diff)) and f"{scale * largest:.3g} {unit}" in title
    assert "ARSTC - ARSC" in fig.get_suptitle().replace("\n", " ")
    run = results[("road", reference, "ARSTC")]
    moved = max(np.max(np.abs(run.signal(f"thetahat[{i}]") - run.signal(f"thetahat[{i}]")[0]))
                for i in range(6))
    assert f"estimates move by at most {moved:.2g} in the run" in title


def test_inputs_figure_has_a_difference_panel_per_voltage(results):
    fig = figure(10, results)
    assert len(fig.axes) == 4
    for ax, name in zip(fig.axes[1::2], ("uh", "ua")):
        diff = (results[("road", "positioning", "ARSTC")].signal(name)
                - results[("road", "positioning", "ARSC")].signal(name))
        scale, unit = scaled_unit(diff, "V")
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), scale * diff)
        assert f"({unit})" in ax.get_ylabel()


@pytest.mark.parametrize("factor", [1.0, 1e4, 1e7])
def test_error_axes_take_their_unit_from_the_data_and_have_no_offset(results, factor):
    scaled = _scaled(_scaled(results, "z1h", factor), "z1a", factor)
    for number in (4, 6):                                      # tracking and errors figures
        fig = _drawn(figure(number, scaled))
        ax = fig.axes[1] if number == 4 else fig.axes[0]
        errors = np.concatenate([scaled[k].signal("z1h") for k in figure_runs(number)])
        assert f"({error_unit(errors)[1]})" in ax.get_ylabel()
        for each in fig.axes:
            assert each.yaxis.get_offset_text().get_text() == "", (number, each.get_ylabel())


def test_units_differ_with_the_data(results):
    small = figure(6, results).axes[0].get_ylabel()
    large = figure(6, _scaled(results, "z1h", 1e7)).axes[0].get_ylabel()
    assert small != large and "mrad" in large


@pytest.mark.parametrize("number", [8, 9])
def test_estimate_figures_show_estimates_against_the_true_values(results, number):
    axis = FIGURES[number][2]
    run = results[("road", "positioning", "ARSTC")]
    truth = FrictionParams().theta
    fig = figure(number, results)
    for k, ax in enumerate(fig.axes):
        i = (0 if axis == "h" else 3) + k
        estimate, true_line = ax.lines
        np.testing.assert_array_equal(estimate.get_ydata(), run.signal(f"thetahat[{i}]"))
        assert set(true_line.get_ydata()) == {truth[i]}
        assert THETA_NAMES[i] in ax.get_ylabel()
        assert f"({THETA_UNITS[THETA_NAMES[i][:3]]})" in ax.get_ylabel()
        low, high = ax.get_ylim()
        assert low <= min(run.signal(f"thetahat[{i}]")) and high >= truth[i]


def test_every_caption_and_panel_title_fits_its_figure(results):
    for scenario in ("road", "ideal"):
        for number in FIGURES:
            fig = figure(number, results, scenario)
            canvas = FigureCanvasAgg(fig)
            canvas.draw()
            renderer = canvas.get_renderer()
            title = next(t for t in fig.texts if t.get_text() == fig.get_suptitle())
            for text in [title, *(ax.title for ax in fig.axes)]:
                box = text.get_window_extent(renderer)
                assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (scenario, number,
                                                                   text.get_text())
                assert box.y1 <= fig.bbox.height


def test_ideal_figures_are_written_and_listed(study):
    out, summary = study
    for number in FIGURES:
        for fmt in ("png", "svg"):
            name = f"{figure_stem(number, 'ideal')}.{fmt}"
            assert (out / name).exists() and name in summary["files"]
    report = (out / "report.md").read_text()
    assert "`figure_04_ideal` ... `figure_15_ideal` (no disturbance)" in report
    assert figure_stem(6, "ideal") == "figure_06_ideal" and figure_stem(6) == "figure_06"


def test_write_figure_lays_out_once_and_leaves_the_figure_as_it_was(results, tmp_path):
    fig = figure(6, results)
    engine, canvas, dpi = fig.get_layout_engine(), fig.canvas, fig.dpi
    assert write_figure(fig, tmp_path, "f") == ["f.png", "f.svg"]
    assert fig.get_layout_engine() is engine and fig.canvas is canvas and fig.dpi == dpi
    # the files have the constrained layout: the panels moved in from the defaults
    fresh = figure(6, results)
    assert fig.axes[0].get_position().x0 != fresh.axes[0].get_position().x0


def test_report_numbers_come_from_the_dataclass(results):
    numbers = analyse_report(results, _meta(results))
    vehicle = VehicleParams()
    assert numbers.speed_kmh == pytest.approx(30.0)
    assert numbers.vehicle_mass == vehicle.sprung_mass + 8 * vehicle.unsprung_mass
    assert numbers.operating_point == (0.1, 0.6)
    text = render_reproduction_report(numbers).markdown()
    for fragment in (f"{numbers.harmonics} harmonics per track",
                     f"over {numbers.band[0]:g}-{numbers.band[1]:g} cycles/m",
                     f"coherence {numbers.coherence:g}", f"at {numbers.speed_kmh:g} km/h",
                     f"k1 = ({numbers.gains['k1'][0]:g}, {numbers.gains['k1'][1]:g})",
                     f"{numbers.vehicle_mass / 1e3:g} t",
                     f"stable only from {numbers.critical_rates[0] / 1e3:.3g} kHz"):
        assert fragment in text, fragment
    # the renderer prints what it is given, not a number of its own
    changed = dataclasses.replace(numbers, harmonics=123, speed_kmh=47.0,
                                  band=(0.5, 7.0), gains={**numbers.gains, "k1": (11, 22)},
                                  operating_point=(0.25, 0.75), paper_T=12.0)
    other = render_reproduction_report(changed).markdown()
    for fragment in ("123 harmonics per track", "at 47 km/h", "over 0.5-7 cycles/m",
                     "k1 = (11, 22)", "q = (0.25, 0.75) rad", "the paper's is 12 s"):
        assert fragment in other and fragment not in text, fragment


def test_report_prose_numbers_equal_the_computed_ones(study):
    out, summary = study
    report = (out / "report.md").read_text()
    results = summary["results"]
    numbers = analyse_report(results, {**_meta(results), "T": 0.3})
    lo, hi = numbers.ratio_range
    assert f"Why our errors are {1 / hi:.2g} to {1 / lo:.2g} times smaller" in report
    assert f"Gamma must grow by about {numbers.gamma_factor:.1g}" in report
    assert ("z1 = +D / (k1 (k2 + k2s))" in report
            and numbers.M11 == next(r.mean_M for r in numbers.prediction
                                    if (r.reference, r.axis) == ("positioning", "h")))


def test_quasi_static_sign_is_the_one_the_runs_follow(results):
    for row in _prediction(results, "road"):
        assert row.residual_plus < 0.5 < row.residual_minus, row


def _with_estimate(results, index, values_at):
    """`results` with estimate `index` of road/positioning/ARSTC changed by `values_at`."""
    key = ("road", "positioning", "ARSTC")
    run = results[key]
    name = f"adaptation_thetahat[{index}]"
    states = {**run.states, name: values_at(run.states[name].copy())}
    return {**results, key: dataclasses.replace(run, states=states)}


def test_bounds_check_passes_on_the_runs(results):
    box = estimate_bounds(results)
    adaptive = [k for k, r in results.items() if k[0] == "road" and r.states]
    assert len(adaptive) == 4                                  # ARSTC and ARC adapt
    assert box["inside"] and box["runs"] == 4
    assert box["samples"] == sum(6 * results[k].time.size for k in adaptive)
    claim = next(c for c in check_claims(results) if c["claim"] == ESTIMATES_CLAIM)
    assert claim["ours"] == "yes" and f"{box['samples']} stored values" in claim["detail"]


def test_bounds_check_catches_one_sample_above_the_box(results):
    top = AdaptationParams().theta_max[2]

    def spike(x):
        x[len(x) // 2] = top + 1.0
        return x
    bad = _with_estimate(results, 2, spike)
    box = estimate_bounds(bad)
    assert not box["inside"] and box["above"] == pytest.approx(1.0)
    key, name, t = box["worst"]
    assert key == ("road", "positioning", "ARSTC") and name == THETA_NAMES[2]
    assert t == bad[key].time[len(bad[key].time) // 2]
    claim = next(c for c in check_claims(bad) if c["claim"] == ESTIMATES_CLAIM)
    assert claim["ours"] == "no" and "fb1h" in claim["detail"]


def test_bounds_check_catches_an_estimate_outside_that_never_moves(results):
    """A largest-change check would pass this: the estimate is constant, below the box."""
    bad = _with_estimate(results, 4, lambda x: np.full_like(x, -0.5))
    box = estimate_bounds(bad)
    assert not box["inside"] and box["below"] == pytest.approx(0.5)
    assert box["worst"][1] == THETA_NAMES[4]


def test_bounds_check_tolerates_only_the_slack(results):
    within = _with_estimate(results, 0, lambda x: np.full_like(x, -0.5 * BOUNDS_SLACK))
    assert estimate_bounds(within)["inside"]
    beyond = _with_estimate(results, 0, lambda x: np.full_like(x, -2 * BOUNDS_SLACK))
    assert not estimate_bounds(beyond)["inside"]


def test_bounds_check_with_no_estimates_says_nothing_was_checked(results):
    none_stored = {k: dataclasses.replace(r, states={}) for k, r in results.items()}
    box = estimate_bounds(none_stored)
    assert box["runs"] == 0 and not box["inside"]
    claim = next(c for c in check_claims(none_stored) if c["claim"] == ESTIMATES_CLAIM)
    assert claim["ours"] == "no" and "nothing was checked" in claim["detail"]


def test_bounds_check_on_estimates_stored_on_another_grid(results):
    """Sampled runs store their estimates at the samples: no time is invented for them."""
    key = ("road", "positioning", "ARSTC")
    run = results[key]
    longer = {n: np.append(v, v[-1]) for n, v in run.states.items()}
    name = "adaptation_thetahat[1]"
    longer[name] = np.append(longer[name][:-1], -1.0)
    box = estimate_bounds({key: dataclasses.replace(run, states=longer)})
    assert not box["inside"] and box["worst"][1] == THETA_NAMES[1]
    assert np.isnan(box["worst"][2])



def test_servo_figures_say_why_they_resemble_the_positioning_ones(results):
    caption = figure(13, results).get_suptitle().replace("\n", " ")
    assert "repeats figure 6" in caption and "its sine starts at t = 3 s" in caption


def test_servo_note_past_the_switch_gives_the_command_added():
    from tceas_ctrl.reproduction import RunSpec, execute
    from tceas_ctrl.reproduction.figures import _servo_note
    from tceas_ctrl.signals.reference import PositioningReference, ServoReference
    run = execute(RunSpec("ARSTC", "servo", scenario="ideal", T=3.5))
    t = run.time
    added = np.max(np.abs(np.asarray(ServoReference().evaluate_many(t))[:2]
                          - np.asarray(PositioningReference().evaluate_many(t))[:2]))
    assert added > 1e-4
    note = _servo_note({("ideal", "servo", "ARSTC"): run}, "ideal", 14)
    assert note == (f". The servo command is the positioning one until t = 3 s and adds at "
                    f"most {added:.3g} rad after, so this figure resembles figure 7.")
