"""The lab's page: widgets, interactive Bokeh plots, the computed headline and the tables.

:class:`LabApp` is one session: its own widgets, its own plots and its own two
:class:`~tceas_ctrl.lab.latest.LatestOnly` workers (the runs, and the linear
panel, each computing only the newest setting), so two browser sessions
share nothing. Under the Panel server the workers hand their results to the
session's Bokeh document (``add_next_tick_callback``, which holds the
document lock); in a notebook, where no server loop runs, a change is
computed and shown in the callback itself.

What the page shows is computed by :mod:`~tceas_ctrl.lab.runs`,
:mod:`~tceas_ctrl.lab.linear_panel` and :mod:`~tceas_ctrl.lab.headlines`; this
module only draws it.
"""

import html
import math
from functools import partial

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Span
from bokeh.plotting import figure

from ..controllers import is_user_controller
from ..params import THETA_NAMES, FrictionParams
from .headlines import AXES, headline
from .latest import LatestOnly
from .linear_panel import linear_view
from .runs import run_setting
from .settings import PAPER_CONTROLLERS, LabSettings
from .widgets import OPTIONAL, make_widgets, settings_from

__all__ = ["LabApp", "app", "format_metric", "COLORS"]

#: Line colours of the elevation (h) and azimuth (a) axes.
COLORS = {"h": "#1f77b4", "a": "#d62728"}
_THETA_COLORS = ("#1f77b4", "#17becf", "#9467bd", "#d62728", "#ff7f0e", "#8c564b")
_TOOLS = "pan,wheel_zoom,box_zoom,reset,save,hover"


def format_metric(value):
    """A metric as the page prints it (4 significant digits)."""
    return f"{value:.4g}"


def _figure(title, y_label, x_label="t (s)", **kw):
    fig = figure(title=title, height=260, sizing_mode="stretch_width", tools=_TOOLS,
                 x_axis_label=x_label, y_axis_label=y_label, **kw)
    fig.toolbar.logo = None
    return fig


def _lines(fig, source, columns, labels, colors, dash="solid"):
    for column, label, color in zip(columns, labels, colors):
        fig.line("t", column, source=source, color=color, legend_label=label,
                 line_dash=dash, line_width=1.6)
    fig.legend.location = "top_right"
    fig.legend.click_policy = "hide"


class LabApp:
    """One session of the lab.

    Parameters
    ----------
    settings : LabSettings, optional
        Where the widgets start (the paper's setting, servo command, 6 s).
    controllers : sequence of str, optional
        Controllers of yours offered beside the paper's, ``"module:function"``
        (:mod:`tceas_ctrl.controllers`).
    threaded : bool, optional
        Compute on worker threads (the server); None: when a server session
        runs the page.
    """

    def __init__(self, settings=None, controllers=(), threaded=None):
        settings = LabSettings() if settings is None else settings
        self.controllers = tuple(PAPER_CONTROLLERS) + tuple(
            c for c in controllers if c not in PAPER_CONTROLLERS)
        self.widgets = make_widgets(settings, self.controllers)
        self._build_plots()
        self._build_layout()
        self._doc = pn.state.curdoc
        if threaded is None:
            threaded = bool(self._doc is not None and self._doc.session_context is not None)
        self.threaded = threaded
        self._current = None            # the settings on the page
        self.headline_text = ""
        self._run_result = self._linear_result = None
        self.runs = LatestOnly(self._compute_runs, partial(self._deliver, "runs"),
                               name="tceas-lab-runs")
        self.linear = LatestOnly(self._compute_linear, partial(self._deliver, "linear"),
                                 name="tceas-lab-linear")
        for name, widget in self.widgets.items():
            widget.param.watch(self._changed, "value")
        if self._doc is not None and threaded:
            pn.state.on_session_destroyed(lambda context: self.close())
        self._show_groups()
        if self._doc is not None and threaded:
            # the first run once the page is drawn: while the browser loads Bokeh's scripts
            # the server serves them, not a run (the page comes up about a second sooner)
            pn.state.onload(self._changed)
        else:
            self._changed()

    # ------------------------------------------------------------------ layout
    def _build_plots(self):
        self.sources = {
            "errors": ColumnDataSource(dict(t=[], z1h=[], z1a=[]), name="tceas-errors"),
            "compare": ColumnDataSource(dict(t=[], z1h=[], z1a=[]), name="tceas-compare"),
            "difference": ColumnDataSource(dict(t=[], z1h=[], z1a=[]), name="tceas-difference"),
            "voltages": ColumnDataSource(dict(t=[], uh=[], ua=[]), name="tceas-voltages"),
            "estimates": ColumnDataSource(dict(t=[], true=[], **{n: [] for n in THETA_NAMES}),
                                          name="tceas-estimates"),
            "bode": ColumnDataSource(dict(f=[], mag_uh=[], mag_ua=[], ph_uh=[], ph_ua=[]),
                                     name="tceas-bode"),
        }
        s = self.sources
        self.errors = _figure("Tracking errors z1", "mrad")
        _lines(self.errors, s["errors"], ("z1h", "z1a"), ("elevation", "azimuth"),
               (COLORS["h"], COLORS["a"]))
        self.errors_compared = [
            self.errors.line("t", c, source=s["compare"], color=COLORS[c[-1]],
                             line_dash="dashed", line_width=1.2,
                             legend_label=f"compared, {AXES[c[-1]]}") for c in ("z1h", "z1a")]
        self.difference = _figure("Difference from the compared controller", "mrad",
                                  x_range=self.errors.x_range)
        _lines(self.difference, s["difference"], ("z1h", "z1a"), ("elevation", "azimuth"),
               (COLORS["h"], COLORS["a"]))
        self.voltages = _figure("Voltages (applied)", "V", x_range=self.errors.x_range)
        _lines(self.voltages, s["voltages"], ("uh", "ua"), ("uh", "ua"),
               (COLORS["h"], COLORS["a"]))
        self.limits = [Span(location=v, dimension="width", line_color="black",
                            line_dash="dotted", line_width=1.5, visible=False)
                       for v in (1.0, -1.0)]
        for span in self.limits:
            self.voltages.add_layout(span)
        self.estimates = _figure("Friction estimates / the paper's friction", "ratio",
                                 x_range=self.errors.x_range)
        _lines(self.estimates, s["estimates"], THETA_NAMES, THETA_NAMES, _THETA_COLORS)
        self.estimates.line("t", "true", source=s["estimates"], color="black",
                            line_dash="dashed", line_width=1.5, legend_label="true friction")
        self.bode_mag = _figure("Loop broken at uh, ua: magnitude", "dB", "f (Hz)",
                                x_axis_type="log")
        self.bode_phase = _figure("Phase", "deg", "f (Hz)", x_axis_type="log",
                                  x_range=self.bode_mag.x_range)
        for fig, kind in ((self.bode_mag, "mag"), (self.bode_phase, "ph")):
            for at, axis in (("uh", "h"), ("ua", "a")):
                fig.line("f", f"{kind}_{at}", source=s["bode"], color=COLORS[axis],
                         legend_label=f"L at {at}", line_width=1.6)
            fig.legend.location = "bottom_left"
        self.bode_mag.add_layout(Span(location=0.0, dimension="width", line_color="gray"))
        self.bode_phase.add_layout(Span(location=-180.0, dimension="width",
                                        line_color="gray"))

    def _build_layout(self):
        w = self.widgets
        self.headline = pn.pane.HTML("", sizing_mode="stretch_width",
                                     styles={"font-size": "1.15em", "font-weight": "600"})
        self.metrics = pn.pane.HTML("")
        self.margins = pn.pane.HTML("")
        self.status = pn.pane.HTML("", styles={"color": "#666"})
        self.groups = {
            "per axis": pn.Column(*(w[n] for n in ("k1h", "k1a", "k2h", "k2a", "k2sh",
                                                   "k2sa"))),
            "scale": pn.Column(w["gain_scale"]),
            "pulses": pn.Column(w["pulse_torque"]),
            "road": pn.Column(w["road_class"], w["road_speed"], w["road_seed"]),
            "digital": pn.Column(w["rate"], w["delay_samples"], w["encoder_bits_none"],
                                 w["encoder_bits"], w["speed_estimator"],
                                 w["voltage_limit_none"], w["voltage_limit"]),
        }
        sidebar = pn.Column(
            "### Controller", w["controller"], w["compare"],
            "### Command", w["command"], w["T"],
            "### Gains", w["gain_mode"], self.groups["scale"], self.groups["per axis"],
            w["gamma_scale"],
            "### Friction", w["friction_scale"], w["friction_rate_scale"],
            w["estimate_share"],
            "### Disturbance", w["disturbance"], self.groups["pulses"], self.groups["road"],
            "### Implementation", w["implementation"], self.groups["digital"],
            width=320, scroll=True, height=900)
        plots = pn.Column(
            self.headline, self.metrics,
            pn.pane.Bokeh(self.errors), pn.pane.Bokeh(self.difference),
            pn.pane.Bokeh(self.voltages), pn.pane.Bokeh(self.estimates),
            "### Linear analysis at the command's end point",
            pn.Row(pn.Column(pn.pane.Bokeh(self.bode_mag), pn.pane.Bokeh(self.bode_phase),
                             sizing_mode="stretch_width"), self.margins,
                   sizing_mode="stretch_width"),
            self.status, sizing_mode="stretch_width")
        self.layout = pn.Row(sidebar, plots, sizing_mode="stretch_width")

    def _show_groups(self):
        w = self.widgets
        self.groups["scale"].visible = w["gain_mode"].value == "scale"
        self.groups["per axis"].visible = w["gain_mode"].value == "per axis"
        self.groups["pulses"].visible = w["disturbance"].value == "pulses"
        self.groups["road"].visible = w["disturbance"].value == "road"
        self.groups["digital"].visible = w["implementation"].value == "digital"
        for name, (_, none_when) in OPTIONAL.items():
            w[name].disabled = w[name + "_none"].value == none_when
        self.difference.visible = w["compare"].value != "none"
        # a controller of yours has its own gains: the paper's gains and Gamma do not apply
        theirs = is_user_controller(w["controller"].value)
        for name in ("gain_mode", "gain_scale", "k1h", "k1a", "k2h", "k2a", "k2sh", "k2sa",
                     "gamma_scale", "estimate_share"):
            w[name].disabled = theirs

    def __panel__(self):
        return self.layout

    def servable(self, title="tceas-ctrl lab"):
        return self.layout.servable(title=title)

    # ------------------------------------------------------------------ computing
    def _changed(self, *events):
        self._show_groups()
        try:
            settings = settings_from(self.widgets)
        except ValueError as exc:          # the widgets' bounds make this rare
            self._set_headline(f"setting refused: {exc}")
            return
        self._current = settings
        self._set_status("computing ...")
        if self.threaded:
            self.runs.submit(settings)
            self.linear.submit(settings)
        else:
            self._apply("runs", *self._compute_runs(settings))
            self._apply("linear", *self._compute_linear(settings))

    @staticmethod
    def _compute_runs(settings):
        main = run_setting(settings)
        other = run_setting(settings, settings.compare) if settings.compare != "none" else None
        return settings, (main, other)

    @staticmethod
    def _compute_linear(settings):
        return settings, linear_view(settings)

    def _deliver(self, kind, generation, result):
        if isinstance(result, Exception):            # a bug: shown, the lab goes on
            settings, result = self._current, result
        else:
            settings, result = result
        if self._doc is not None and self.threaded:
            self._doc.add_next_tick_callback(partial(self._apply, kind, settings, result))
        else:
            self._apply(kind, settings, result)

    def _apply(self, kind, settings, result):
        if settings != self._current:                 # a newer change came in meanwhile
            return
        try:
            self._show(kind, settings, result)
        except Exception as exc:                      # a bug: shown in the page, the lab goes on
            self._set_headline(f"internal error while drawing: {type(exc).__name__}: {exc}")

    def _show(self, kind, settings, result):
        if kind == "runs":
            self._run_result = (settings, result)
            if not isinstance(result, Exception):
                self._draw_runs(*result)
        else:
            self._linear_result = (settings, result)
            if not isinstance(result, Exception):
                self._draw_linear(result)
        self._write_headline()

    def _write_headline(self):
        runs = self._run_result
        if runs is None or runs[0] != self._current:
            return
        if isinstance(runs[1], Exception):
            text = f"internal error: {type(runs[1]).__name__}: {runs[1]}"
        else:
            lin = self._linear_result
            linear = lin[1] if lin is not None and lin[0] == self._current and not isinstance(
                lin[1], Exception) else None
            text = headline(runs[1][0], runs[1][1], linear)
            pending = lin is None or lin[0] != self._current
            self._set_status("linear panel: computing ..." if pending else
                             f"run {runs[1][0].wall_time:.2f} s")
        self._set_headline(text)

    def _set_headline(self, text):
        self.headline_text = text
        self.headline.object = f'<span class="tceas-headline">{html.escape(text)}</span>'

    def _set_status(self, text):
        self.status.object = f'<span class="tceas-status">{html.escape(text)}</span>'

    # ------------------------------------------------------------------ drawing
    def _draw_runs(self, run, other):
        s = self.sources
        empty_t = dict(t=[], z1h=[], z1a=[])
        if run.ran:
            s["errors"].data = dict(t=run.time, z1h=run.signals["z1h"], z1a=run.signals["z1a"])
            s["voltages"].data = dict(t=run.time, uh=run.signals["uh"], ua=run.signals["ua"])
            paper = FrictionParams().theta
            if run.estimates:
                t = run.estimates_time
                s["estimates"].data = dict(
                    t=t, true=np.full(t.size, run.settings.friction_scale),
                    **{n: run.estimates[f"thetahat[{i}]"] / paper[i]
                       for i, n in enumerate(THETA_NAMES)})
            else:
                s["estimates"].data = dict(t=[], true=[], **{n: [] for n in THETA_NAMES})
        else:
            s["errors"].data = empty_t
            s["voltages"].data = dict(t=[], uh=[], ua=[])
            s["estimates"].data = dict(t=[], true=[], **{n: [] for n in THETA_NAMES})
        self.estimates.title.text = (
            "Friction estimates / the paper's friction (dashed: the true friction)"
            if run.estimates else f"{run.controller} has no friction estimates")
        for renderer in self.errors_compared:
            renderer.visible = other is not None and other.ran
        limit = run.settings.voltage_limit if run.settings.digital else None
        for span, sign in zip(self.limits, (1.0, -1.0)):
            span.visible = limit is not None
            span.location = sign * (limit or 1.0)
        if other is not None and other.ran and run.ran:
            s["compare"].data = dict(t=other.time, z1h=other.signals["z1h"],
                                     z1a=other.signals["z1a"])
            s["difference"].data = dict(t=run.time, z1h=run.signals["z1h"] - other.signals["z1h"],
                                        z1a=run.signals["z1a"] - other.signals["z1a"])
        else:
            s["compare"].data = empty_t
            s["difference"].data = empty_t
        self.metrics.object = self._metrics_table([r for r in (run, other) if r is not None])

    @staticmethod
    def _metrics_table(runs):
        head = ("<tr><th>controller</th><th>status</th>"
                + "".join(f"<th>{m} {AXES[a]} (mrad)</th>" for a in AXES
                          for m in ("Me", "Ae", "Se")) + "</tr>")
        rows = []
        for run in runs:
            cells = [html.escape(run.controller), html.escape(run.status)]
            for a in AXES:
                for m in ("Me", "Ae", "Se"):
                    cells.append(format_metric(run.metrics[a][m]) if run.ran else "-")
            rows.append("<tr>" + "".join(
                f'<td class="tceas-{i}">{c}</td>' for i, c in enumerate(cells)) + "</tr>")
        return ('<table class="tceas-metrics-table" style="border-collapse:collapse">'
                + head + "".join(rows) + "</table>")

    def _draw_linear(self, view):
        s = self.sources["bode"]
        if not view.ok:
            s.data = dict(f=[], mag_uh=[], mag_ua=[], ph_uh=[], ph_ua=[])
            self.margins.object = ('<span class="tceas-linear-failed">'
                                   + html.escape(f"linear analysis failed: {view.cause}")
                                   + "</span>")
            return
        uh, ua = view.loops["uh"], view.loops["ua"]
        s.data = dict(f=uh.frequency_hz, mag_uh=uh.magnitude_db, mag_ua=ua.magnitude_db,
                      ph_uh=uh.phase_deg, ph_ua=ua.phase_deg)
        qh, qa, wh, wa = view.point
        rows = "".join(f"<tr><td>{html.escape(label)}</td><td>{html.escape(a)}</td>"
                       f"<td>{html.escape(b)}</td></tr>"
                       for (label, a), (_, b) in zip(uh.rows(), ua.rows()))
        crit = view.critical_rate
        crit_text = f"{crit:.0f} Hz" if math.isfinite(crit) else "none up to 1 MHz"
        self.margins.object = (
            f'<table class="tceas-margins-table"><tr><th></th><th>at uh</th><th>at ua</th></tr>'
            f"{rows}<tr><td>critical sample rate</td>"
            f'<td colspan="2" class="tceas-critical">{crit_text}</td></tr></table>'
            f"<p>at qh = {qh:.3g} rad, qa = {qa:.3g} rad, wh = {wh:.3g} rad/s, "
            f"wa = {wa:.3g} rad/s; the critical rate at rest at qh = "
            f"{view.critical_point[0]:.2f}, qa = {view.critical_point[1]:.2f} rad, "
            f"{self._current.delay_samples} samples of delay</p>")

    # ------------------------------------------------------------------ life
    def wait(self, timeout=30.0):
        """Block until both workers are idle (for tests and scripts)."""
        return self.runs.wait(timeout) and self.linear.wait(timeout)

    def close(self):
        """Stop the session's workers."""
        self.runs.close()
        self.linear.close()


def app(settings=None, controllers=()):
    """The lab as a Panel object: shows inline in Jupyter, or serves as a page.

    Parameters
    ----------
    settings : LabSettings, optional
        Where the widgets start.
    controllers : sequence of str, optional
        Your controllers, ``"module:function"``, offered beside the paper's.

    Returns
    -------
    panel.layout.Row

    Examples
    --------
    In a notebook cell::

        import tceas_ctrl.lab
        tceas_ctrl.lab.app()
    """
    pn.extension()
    return LabApp(settings, controllers).layout
