"""The interactive design page (Panel): sliders for the controller, live margins, quadratic
stability, the (hybrid) closed-loop response, the describing function and the spec table.

Numerics come from the library; this module only wires widgets to them and draws with
matplotlib (rendered on the server, so the page needs no plotting assets from the internet).
Frequency-domain views are recomputed on every slider move; the time simulation runs in a
worker thread with a busy indicator, and a newer request supersedes an older one.
"""

from __future__ import annotations

import io
import math
import os
import threading
import time
import zipfile
from typing import Any

import numpy as np

from frachybrid.errors import FrachybridError, ScenarioError

__all__ = ["DesignApp", "build_app", "shutdown"]

#: Sliders per parameter name: (start, end, step).
RANGES = {
    "kp": (0.0, 10.0, 0.001),
    "ki": (0.0, 50.0, 0.001),
    "kd": (0.0, 5.0, 0.001),
    "lam": (0.05, 1.95, 0.01),
    "mu": (0.05, 1.95, 0.01),
    "n": (0.1, 1000.0, 0.1),
    "alpha": (0.05, 2.0, 0.01),
    "p_reset": (0.0, 1.0, 0.01),
    "ti": (1e-6, 10.0, 1e-6),
    "gain": (0.0, 5.0, 0.001),
    "Ts": (1e-6, 1.0, 1e-6),
}


def _fmt(v: float, digits: int = 4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return f"{v:.{digits}g}"


def _spec_label(item: Any, v: Any) -> str:
    """What a spec row measures, in words: where it is evaluated (a PM at the spec's ω differs from
    the PM at the loop's own crossover in the headline), on which subsystem."""
    where = f" at ω = {_fmt(item.omega)} rad/s" if getattr(item, "omega", None) is not None else ""
    sub = f", subsystem {v.subsystem + 1}" if v.subsystem is not None else ""
    what = {
        "phase_margin": "phase margin (180° + arg L)",
        "gain_crossover": "gain |L| (0 dB: crossover)",
    }.get(v.name, v.name.replace("_", " "))
    return f"{what}{where}{sub}"


#: Parameter sets kept for undo.
UNDO_DEPTH = 50

#: Tabs drawn only while shown (each a server-rendered figure; the sliders stay fast): index -> pane.
LAZY_TABS = {3: "nyquist", 4: "nichols", 5: "closed_loop"}

#: Labels with symbols and units, per parameter.
LABELS = {
    "kp": "K_p",
    "ki": "K_i",
    "kd": "K_d",
    "lam": "λ (order of the integral)",
    "mu": "μ (order of the derivative)",
    "n": "N, derivative filter (rad/s)",
    "alpha": "α (order)",
    "p_reset": "P_reset (fraction reset)",
    "ti": "τ_i, integral time (s)",
    "gain": "K, reset value gain",
    "Ts": "T_s, sampling period (s)",
}

#: Parameters on a logarithmic slider (two decades either side of the value, 30 steps a decade):
#: a gain or a time spans decades, and a linear slider moved k_p from 0.17 to 1.28 in 40 px.
LOG_PARAMETERS = ("kp", "ki", "kd", "n", "ti", "gain", "Ts")
LOG_DECADES, LOG_STEPS = 2, 30


def _log_options(value: float) -> list[float]:
    """The logarithmic slider's values: :data:`LOG_DECADES` either side of ``value`` (``value``
    itself in the middle), :data:`LOG_STEPS` a decade."""
    k = np.arange(-LOG_DECADES * LOG_STEPS, LOG_DECADES * LOG_STEPS + 1)
    options = [float(value * 10.0 ** (j / LOG_STEPS)) for j in k]
    options[LOG_DECADES * LOG_STEPS] = float(value)
    return options


class _Parameter:
    """One controller parameter: a slider (logarithmic for gains and times, linear for orders and
    fractions) and a numeric box with the full-precision value; the box is the value."""

    def __init__(self, pn: Any, name: str, value: float, on_change: Any) -> None:
        self.pn, self.name, self._sync = pn, name, False
        self.log = name in LOG_PARAMETERS and value > 0
        label = LABELS.get(name, name)
        self.box = pn.widgets.FloatInput(
            name=label,
            value=float(value),
            format="0.[000000000]",
            css_classes=[f"fh-value-{name}"],
            width=160,
        )
        self.slider = self._slider(value)
        self.slider.param.watch(self._from_slider, "value")
        self.box.param.watch(self._from_box, "value")
        self.box.param.watch(on_change, "value")
        self.layout = pn.Column(self.box, self.slider, margin=(0, 0, 6, 0))

    def _slider(self, value: float) -> Any:
        pn = self.pn
        if self.log:
            return pn.widgets.DiscreteSlider(
                name="", options=_log_options(value), value=float(value), formatter="%.4g",
                css_classes=[f"fh-slider-{self.name}"],
            )  # fmt: skip
        start, end, step = RANGES.get(self.name, (0.0, max(10.0, 2 * abs(value)), 0.001))
        return pn.widgets.FloatSlider(
            name="", start=start, end=max(end, 2 * abs(value)), step=step, value=float(value),
            format="0.000", css_classes=[f"fh-slider-{self.name}"],
        )  # fmt: skip

    @property
    def value(self) -> float:
        return float(self.box.value)

    def set(self, value: float) -> None:
        """A new value (from tuning): the box, and a slider re-centred on it."""
        self.box.value = float(value)

    def _from_slider(self, event: Any) -> None:
        if not self._sync:
            self._sync = True
            try:
                self.box.value = float(event.new)
            finally:
                self._sync = False

    def _from_box(self, event: Any) -> None:
        if self._sync or event.new is None:
            return
        self._sync = True
        try:
            v = float(event.new)
            if self.log and v > 0:  # re-centred on the typed value
                self.slider.options, self.slider.value = _log_options(v), v
            elif not self.log:
                self.slider.end = max(self.slider.end, 2 * abs(v))
                self.slider.value = min(max(v, self.slider.start), self.slider.end)
        finally:
            self._sync = False


def pn_bokeh(pn: Any, layout: Any) -> Any:
    """A Panel pane of a Bokeh layout, full width."""
    return pn.pane.Bokeh(layout, sizing_mode="stretch_width")


#: Seconds after the last edit of a control before a new response is drawn (see
#: ``DesignApp._wait_for_quiet``).
QUIET_S = 0.35


class DesignApp:
    """The page for one scenario; ``.layout`` is the Panel object to serve."""

    def __init__(self, scenario: Any) -> None:
        import panel as pn

        from frachybrid.scenario import shipped

        self.pn = pn
        self._doc = pn.state.curdoc  # the page's document (built per session), for worker threads
        self.scenario = scenario
        self._lock = threading.Lock()
        self._pending: tuple[Any, bool] | None = None
        self._running = False
        self._sim_token = 0
        self._last_edit = -math.inf  # monotonic time of the last edit of a control
        self.choose = pn.widgets.Select(name="Scenario", options=["(current)", *shipped()], value="(current)")
        self.upload = pn.widgets.FileInput(name="Load scenario", accept=".toml,.json")
        self.plant_text = pn.widgets.TextInput(name="Plant (model string; switched: separate with ';')")
        self.ctrl_text = pn.widgets.TextInput(name="Controller (model string, for kind 'model')")
        self.error = pn.pane.Alert("", alert_type="danger", visible=False, css_classes=["fh-error"])
        self.sliders: dict[str, Any] = {}
        self.slider_box = pn.Column()
        self.sampled = pn.widgets.Checkbox(name="simulate the discrete implementation (Ts, zero-order hold)")
        self.sampled.param.watch(self._on_change, "value")
        self.memory = pn.widgets.Select(
            name="Reset memory (what a reset does to a fractional state)", css_classes=["fh-memory"]
        )
        self._loading_memory = False
        self.memory.param.watch(self._on_memory, "value")
        self.pm_text = pn.pane.Markdown("", css_classes=["fh-pm"])
        self.q_text = pn.pane.Markdown("", css_classes=["fh-quadratic"])
        self.status = pn.pane.Markdown("", css_classes=["fh-status"])
        self.bode_views = _BodeViews()
        self.phase_view = _PhaseView()
        self.bode = pn.pane.Bokeh(self.bode_views.layout, sizing_mode="stretch_width")
        self.phase = pn.pane.Bokeh(self.phase_view.figure, sizing_mode="stretch_width")
        self.df = pn.pane.Matplotlib(None, dpi=90, tight=True, format="svg", sizing_mode="stretch_width")
        self.df_note = pn.pane.Markdown("", css_classes=["fh-df-note"])
        from frachybrid.app.response import ResponseView

        self.response_view = ResponseView()
        # the figure joins the page with the first run (the first phase margin is not held up by it)
        self.response = pn.Column(sizing_mode="stretch_width")
        self._last_job: tuple[Any, bool] | None = None
        self.response_note = pn.pane.Markdown("", css_classes=["fh-response-note"])
        self.specs = pn.pane.HTML("", css_classes=["fh-specs"])
        self.busy = pn.indicators.LoadingSpinner(
            value=False, size=24, name="simulating", visible=False, css_classes=["fh-busy"]
        )
        self.tune_button = pn.widgets.Button(name="tune", button_type="primary")
        self.save = pn.widgets.FileDownload(
            callback=self._save_scenario, filename="scenario.toml", label="save scenario"
        )
        self.export = pn.widgets.FileDownload(
            callback=self._export_c, filename="controller_c.zip", label="export C"
        )
        self.export_figure = pn.widgets.FileDownload(
            callback=self._export_figure, filename="response.png", label="save figure"
        )
        self.undo_button = pn.widgets.Button(name="undo", disabled=True)
        self.undo_button.on_click(self._on_undo)
        self._history: list[dict[str, float]] = []
        self._undoing = False
        self.nyquist = pn.pane.Matplotlib(None, dpi=90, tight=True, format="svg", sizing_mode="stretch_width")
        self.nichols = pn.pane.Matplotlib(None, dpi=90, tight=True, format="svg", sizing_mode="stretch_width")
        self.closed_loop = pn.pane.Matplotlib(
            None, dpi=90, tight=True, format="svg", sizing_mode="stretch_width"
        )
        self.tabs = pn.Tabs(
            ("Bode", self.bode),
            ("Quadratic stability", self.phase),
            ("Describing function", pn.Column(self.df_note, self.df, sizing_mode="stretch_width")),
            ("Nyquist", self.nyquist),
            ("Nichols", self.nichols),
            ("Closed loop |S|, |T|", self.closed_loop),
            dynamic=True,  # only the shown tab is in the browser: a first page with one figure
        )
        self.tabs.param.watch(lambda event: self._lazy_views(), "active")
        self.choose.param.watch(self._on_choose, "value")
        self.upload.param.watch(self._on_upload, "value")
        self.plant_text.param.watch(self._on_change, "value")
        self.ctrl_text.param.watch(self._on_change, "value")
        self.tune_button.on_click(self._on_tune)
        self._load(scenario)
        self.layout = pn.Row(
            pn.Column(
                "## frachybrid design",
                self.choose,
                self.upload,
                self.plant_text,
                self.ctrl_text,
                self.error,
                self.slider_box,
                self.memory,
                self.sampled,
                pn.Row(self.tune_button, self.undo_button),
                pn.Row(self.save, self.export, self.export_figure),
                self.status,
                width=360,
            ),
            pn.Column(
                pn.Row(self.pm_text, self.q_text),
                self.tabs,
                pn.Row("### Closed-loop response", self.busy),
                self.response_note,
                self.response,
                "### Specifications",
                self.specs,
                sizing_mode="stretch_width",
            ),
            sizing_mode="stretch_width",
        )

    # ------------------------------------------------------------ scenario <-> widgets
    def _data(self) -> dict[str, Any]:
        return dict(self.scenario.model_dump(mode="json", exclude_none=True))

    def _load(self, scenario: Any) -> None:
        self.scenario = scenario
        p = scenario.plant
        self.plant_text.value = "; ".join(p.models)
        c = scenario.controller
        self.ctrl_text.value = getattr(c, "model", "") or ""
        self.ctrl_text.disabled = c.kind != "model"
        params = self._controller_params()
        if scenario.discrete is not None:
            params["Ts"] = float(scenario.discrete.Ts)
        self.sliders = {
            name: _Parameter(self.pn, name, value, self._on_change) for name, value in params.items()
        }
        self.sampled.visible = scenario.discrete is not None  # no discrete section: nothing to sample
        self._memory_options(scenario)
        self.slider_box.objects = [p.layout for p in self.sliders.values()]
        self.refresh()

    def _memory_options(self, scenario: Any) -> None:
        """The memory policies a reset controller's simulation may use (the scenario's first); an
        Oustaloup memory only with the scenario's band.  Hidden for a linear controller."""
        from frachybrid.hybrid.memory import MEMORY
        from frachybrid.scenario.schema import RESET_KINDS

        sim = scenario.simulation
        current = (sim.memory if sim is not None else None) or "restart"
        names = [m for m in MEMORY if m != "diffusive"]  # "diffusive" is "diffusive-erase"
        if sim is None or sim.oustaloup is None:
            names = [m for m in names if m not in ("oustaloup", "reset-restart")]
        self._loading_memory = True
        try:
            self.memory.options = [current, *[m for m in names if m != current]]
            self.memory.value = current
        finally:
            self._loading_memory = False
        self.memory.visible = scenario.controller.kind in RESET_KINDS and sim is not None

    def _controller_params(self) -> dict[str, float]:
        c = self.scenario.controller.model_dump()
        keys = ["kp", "ki", "kd", "lam", "mu", "n", "alpha", "p_reset", "ti"]
        out = {
            k: float(c[k])
            for k in keys
            if isinstance(c.get(k), (int, float)) and not isinstance(c.get(k), bool)
        }
        reset = c.get("reset") or {}
        if isinstance(reset.get("gain"), (int, float)):
            out["gain"] = float(reset["gain"])
        return out

    def _with_widgets(self) -> Any:
        """The scenario with the sliders' and text fields' values (validated; raises ScenarioError)."""
        from frachybrid.scenario import parse

        data = self._data()
        ctrl = dict(data["controller"])
        for name, s in self.sliders.items():
            if name == "Ts":
                data["discrete"] = {**data.get("discrete", {}), "Ts": float(s.value)}
            elif name == "gain":
                ctrl["reset"] = {**ctrl.get("reset", {}), "gain": float(s.value)}
            else:
                ctrl[name] = float(s.value)
        if ctrl.get("kind") == "model":
            ctrl["model"] = self.ctrl_text.value
        data["controller"] = ctrl
        models = [m.strip() for m in (self.plant_text.value or "").split(";") if m.strip()]
        plant = dict(data["plant"])
        if len(models) == 1 and "subsystems" not in plant:
            plant = {"model": models[0]}
        else:
            plant = {
                **{k: v for k, v in plant.items() if k not in ("model", "num", "den")},
                "subsystems": models,
            }
        data["plant"] = plant
        if self.memory.visible and "simulation" in data:
            self._with_memory(data, str(self.memory.value))
        return parse(data, "page")

    @staticmethod
    def _with_memory(data: dict[str, Any], memory: str) -> None:
        """The memory choice into the simulation, and into the discrete implementation where a
        sampled controller runs it (restart, keep and the diffusive rules)."""
        from frachybrid.discrete.reset import DISCRETE_MEMORY

        data["simulation"] = {**data["simulation"], "memory": memory}
        if "discrete" in data and memory in DISCRETE_MEMORY:
            data["discrete"] = {**data["discrete"], "memory": memory}

    # ------------------------------------------------------------ callbacks
    def _on_choose(self, event: Any) -> None:
        from frachybrid.scenario import load

        if event.new != "(current)":
            self._load(load(event.new))

    def _on_upload(self, event: Any) -> None:
        from frachybrid.scenario import files

        name = self.upload.filename or "upload.toml"
        try:
            raw = event.new or b""
            if len(raw) > files.MAX_FILE_BYTES:  # before decoding: the same budget as a file on disk
                raise ScenarioError(
                    name, [f"{len(raw)} bytes, more than MAX_FILE_BYTES = {files.MAX_FILE_BYTES}"]
                )
            text = raw.decode("utf-8")
            data = files._read(text, name.lower().endswith(".json"), name)
            self._load(files.parse(data, name))
        except (FrachybridError, UnicodeDecodeError) as exc:
            self._show_error(exc)
        except Exception as exc:
            self._show_error(ScenarioError(name, [f"could not be read ({type(exc).__name__}: {exc})"]))

    def _parameter_of(self, event: Any) -> str | None:
        """The controller parameter whose box sent ``event`` (None: another control)."""
        return next((k for k, p in self.sliders.items() if p.box is getattr(event, "obj", None)), None)

    def _on_change(self, event: Any) -> None:
        if self._parameter_of(event) is not None:
            self._last_edit = time.monotonic()  # a parameter moves: its simulation waits for quiet
        self._remember(event)
        self.refresh()

    def _on_memory(self, event: Any) -> None:
        if not self._loading_memory:
            self.refresh()

    def _remember(self, event: Any) -> None:
        """Keep the parameters before a change (one entry per value the user left), for undo."""
        if self._undoing or not hasattr(event, "old") or event.old is None:
            return
        name = self._parameter_of(event)
        if name is None:
            return
        before = {k: p.value for k, p in self.sliders.items()}
        before[name] = float(event.old)
        if not self._history or self._history[-1] != before:
            self._history.append(before)
            del self._history[:-UNDO_DEPTH]
        self.undo_button.disabled = False

    def _on_undo(self, event: Any) -> None:
        """Back to the parameters before the last change."""
        if not self._history:
            return
        values = self._history.pop()
        self._undoing = True
        try:
            for k, v in values.items():
                if k in self.sliders:
                    self.sliders[k].set(v)
        finally:
            self._undoing = False
        self.undo_button.disabled = not self._history
        self.refresh()

    def _export_figure(self) -> io.BytesIO:
        """The closed-loop response of the settings shown, as a PNG (rendered on request)."""
        job = self._last_job
        if job is None:
            return io.BytesIO(b"")
        return io.BytesIO(_simulator().submit(_response_png, *job).result() or b"")

    def _on_tune(self, event: Any) -> None:
        """Tune in a thread (the page stays live and shows "tuning..."); apply the result after."""
        try:
            s = self._with_widgets()
        except FrachybridError as exc:
            self._show_error(exc)
            return
        self.status.object = "tuning..."
        self.tune_button.disabled = True
        threading.Thread(target=self._tune, args=(s,), daemon=True).start()

    def _tune(self, s: Any) -> None:
        from frachybrid.scenario import run

        try:
            _, summary = run.tune(s)
        except FrachybridError as exc:
            failure = exc

            def failed() -> None:
                self._show_error(failure)
                self._tuned(None)

            self._in_document(failed)
            return
        self._in_document(lambda: self._tuned(summary))

    def _tuned(self, summary: dict[str, Any] | None) -> None:
        self.tune_button.disabled = False
        if summary is None:
            self.status.object = "tuning failed"
            return
        for k, v in summary["parameters"].items():
            if k in self.sliders:
                self.sliders[k].set(float(v))
        self.status.object = (
            f"tuned: {'all specs met' if summary['feasible'] else 'unmet: ' + ', '.join(summary['unmet'])}"
        )

    def _save_scenario(self) -> io.BytesIO:
        from frachybrid.scenario import dump

        return io.BytesIO(dump(self._with_widgets()).encode("utf-8"))

    def _export_c(self) -> io.BytesIO:
        from frachybrid.scenario.build import build_discrete

        s = self._with_widgets()
        files = build_discrete(s).to_c("controller", "double")
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            for name, text in files.items():
                z.writestr(name, text)
        buf.seek(0)
        return buf

    def _show_error(self, exc: BaseException) -> None:
        self.error.object = " ".join(str(exc).split())
        self.error.visible = True

    # ------------------------------------------------------------ views
    def refresh(self) -> None:
        """Recompute the frequency-domain views now and start the simulation in a thread."""
        try:
            s = self._with_widgets()
        except FrachybridError as exc:
            self._show_error(exc)
            return
        t0 = time.perf_counter()
        try:
            self._frequency_views(s)
        except FrachybridError as exc:
            self._show_error(exc)
            return
        except Exception as exc:  # a defect: say so on the page instead of showing stale results
            self._show_error(
                RuntimeError(f"internal error while updating the views ({type(exc).__name__}: {exc})")
            )
            raise
        self.error.visible = False
        self.error.object = ""
        self.status.object = f"frequency views in {1e3 * (time.perf_counter() - t0):.0f} ms"
        self._start_simulation(s)

    def _in_document(self, change: Any) -> None:
        """Apply a change to raw Bokeh models under the document's lock: on the next tick of a served
        session (a Panel callback may run unlocked, where Bokeh refuses model changes), at once
        otherwise (a notebook, a test without a server)."""
        doc = self.pn.state.curdoc or self._doc  # a worker thread has no current document: the page's
        if doc is not None and doc.session_context is not None:
            doc.add_next_tick_callback(change)
        else:
            change()

    def _frequency_views(self, s: Any) -> None:
        from frachybrid.frequency.response import bode
        from frachybrid.plotting.frequency import detached_figures
        from frachybrid.scenario.study import Study

        study = Study(s)
        plants, K, is_reset = study.plants, study.controller, study.is_reset
        with detached_figures():
            if not is_reset:
                curves = [
                    (bode(K * g), m) for g, m in zip(plants, study.margins().per_subsystem, strict=True)
                ]
                self._in_document(lambda: self.bode_views.update(curves))
                worst = study.margins().worst
                self.pm_text.object = (
                    f"**Phase margin (worst subsystem): {_fmt(worst.phase_margin, 5)}°** at "
                    f"{_fmt(worst.gain_crossover)} rad/s"
                )
                if len(plants) > 1:
                    q = study.quadratic()
                    self._in_document(lambda: self.phase_view.update(q.report))
                    verdict = "quadratically stable" if q.stable else "NOT quadratically stable"
                    if q.skipped is not None:
                        verdict = q.skipped
                    self.q_text.object = (
                        f"max phase difference {_fmt(q.max_phase_difference_deg)}° ({verdict})"
                    )
                else:
                    self._in_document(lambda: self.phase_view.update(None))
                    self.q_text.object = "one subsystem: no switching"
                self.df.object = None
                self.df_note.object = "Describing functions are for reset controllers; this one is linear."
            else:
                self._reset_views(K, plants)
            self.specs.object = self._spec_table(study)
        self._study = study
        self._lazy_views()

    def _lazy_views(self) -> None:
        """Draw the shown tab's figure when it is one of :data:`LAZY_TABS` (the others stay stale
        until shown: nothing is computed for a hidden figure)."""
        from frachybrid.plotting.frequency import detached_figures

        which = LAZY_TABS.get(int(self.tabs.active))
        study = getattr(self, "_study", None)
        if which is None or study is None:
            return
        try:
            with detached_figures():
                draw = {
                    "nyquist": self._nyquist_figure,
                    "nichols": self._nichols_figure,
                    "closed_loop": self._closed_loop_figure,
                }[which]
                fig = draw(study)
        except FrachybridError as exc:
            self._show_error(exc)
            return
        getattr(self, which).object = fig

    def _nyquist_figure(self, study: Any) -> Any:
        """The worst subsystem's Nyquist diagram (the base loop of a reset controller)."""
        from frachybrid.frequency.margins import margins
        from frachybrid.frequency.response import nyquist

        K = study.controller.base() if study.is_reset else study.controller
        loops = [K * g for g in study.plants]
        worst = min(loops, key=lambda L: margins(L).phase_margin)
        return nyquist(worst).plot(label="worst subsystem" + (" (base loop)" if study.is_reset else ""))

    def _nichols_figure(self, study: Any) -> Any:
        """Nichols chart per subsystem: open-loop gain (dB) against phase (°), the critical point
        (-180°, 0 dB) and each phase margin marked (the base loop of a reset controller)."""
        from frachybrid.frequency.margins import margins
        from frachybrid.frequency.response import bode
        from frachybrid.plotting.frequency import _figure

        K = study.controller.base() if study.is_reset else study.controller
        fig, ax = _figure(1, figsize=(10, 5))
        for k, g in enumerate(study.plants):
            b, m = bode(K * g), margins(K * g)
            color = COLORS[k % len(COLORS)]
            ax.plot(b.phase_deg, b.magnitude_db, color=color, label=f"K·G{k + 1}")
            if math.isfinite(m.phase_margin):
                ax.plot([m.phase_margin - 180.0], [0.0], "o", color=color)
                ax.annotate(f"PM {m.phase_margin:.1f}°", (m.phase_margin - 180.0, 0.0), fontsize=8,
                            xytext=(4, 4 + 10 * k), textcoords="offset points")  # fmt: skip
        ax.plot([-180.0], [0.0], "r+", markersize=12, label="critical point")
        ax.axhline(0.0, color="0.6", linewidth=0.6)
        ax.set_xlabel("phase (°)")
        ax.set_ylabel("magnitude (dB)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return fig

    def _closed_loop_figure(self, study: Any) -> Any:
        """|S| and |T| per subsystem; for a reset controller the pseudo-sensitivity against |S|."""
        from frachybrid.plotting.frequency import _figure

        w = np.geomspace(1e-3, 1e3, 400)
        if study.is_reset:
            from frachybrid.hybrid.loop import Loop
            from frachybrid.reset.closedloop import crossover_grid, pseudo_sensitivity

            w = crossover_grid(study.controller, study.plants[0], 2.0, 300)
            fig, _ = _figure(1, figsize=(10, 5))  # drawn at the page's width: a large canvas, small fonts
            return pseudo_sensitivity(Loop(study.plants[0], study.controller), w).plot(fig=fig)
        fig, ax = _figure(1, figsize=(10, 5))
        for k, g in enumerate(study.plants):
            L = (study.controller * g).freqresp(w)
            ax.semilogx(
                w, 20 * np.log10(np.abs(1 / (1 + L))), color=COLORS[k % len(COLORS)], label=f"|S| G{k + 1}"
            )
            ax.semilogx(
                w,
                20 * np.log10(np.abs(L / (1 + L))),
                "--",
                color=COLORS[k % len(COLORS)],
                label=f"|T| G{k + 1}",
            )
        ax.set_xlabel("ω (rad/s)")
        ax.set_ylabel("magnitude (dB)")
        ax.grid(True, which="major", alpha=0.35)
        ax.legend(fontsize=8)
        return fig

    def _reset_views(self, K: Any, plants: list[Any]) -> None:
        """A reset controller: the base linear loop's Bode plot and margins, and the describing
        function where it is defined (else the reason, in words, in its tab)."""
        from frachybrid.frequency.margins import margins
        from frachybrid.frequency.response import bode
        from frachybrid.reset.analysis import describing_function_margins

        self._in_document(lambda: self.phase_view.update(None))
        self.q_text.object = ""
        try:
            base = K.base()
        except FrachybridError as exc:
            base_text = f"no base transfer function ({exc})"
            self._in_document(lambda: self.bode_views.update([]))
        else:
            curves = [(bode(base * g), margins(base * g)) for g in plants]
            self._in_document(lambda: self.bode_views.update(curves))
            worst = min((m for _, m in curves), key=lambda m: m.phase_margin)
            base_text = (
                f"base linear loop (no resets): phase margin {_fmt(worst.phase_margin, 5)}° at "
                f"{_fmt(worst.gain_crossover)} rad/s"
            )
        try:
            wc, pm = describing_function_margins(K, plants[0])
        except FrachybridError as exc:
            self.pm_text.object = f"**{base_text[0].upper() + base_text[1:]}**"
            self.df_note.object = (
                "The describing function is not defined for this controller: "
                + " ".join(str(exc).split())
                + ". The Bode tab shows the base linear loop."
            )
            self.df.object = None
            return
        self.pm_text.object = f"**DF phase margin: {_fmt(pm, 5)}°** at {_fmt(wc)} rad/s; {base_text}"
        self.df_note.object = "Describing function N(ω) against −1/G(jω): crossings predict limit cycles."
        self.df.object = self._df_figure(K, plants[0], wc)

    def _df_figure(self, K: Any, G: Any, wc: float = math.nan) -> Any:
        from frachybrid.plotting.frequency import _figure
        from frachybrid.reset.describing import describing_function
        from frachybrid.reset.limitcycle import harmonic_balance

        w = np.geomspace(1e-2, 1e5, 800)
        N = describing_function(K, w)
        inv = -1.0 / G.freqresp(w)
        fig, ax = _figure(1, figsize=(10, 6))  # drawn at the page's width: a large canvas, small fonts
        ax.plot(N.real, N.imag, label="N(ω) (describing function)")
        ax.plot(inv.real, inv.imag, label="−1/G(jω)")
        ax.tick_params(labelsize=8)
        hb = harmonic_balance(K, G)
        if hb.get("predicted"):
            ax.set_title(f"limit cycle predicted near ω = {hb['omega_pi']:.4g} rad/s", fontsize=8)
        ax.set_xlabel("Re", fontsize=9)
        ax.set_ylabel("Im", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        # the window: both curves within a decade and a half of the DF crossover (each curve runs off
        # to infinity at one end, so a window over all frequencies shows nothing of the crossing)
        near = (w >= wc / 30) & (w <= wc * 30) if math.isfinite(wc) else np.ones(w.size, bool)
        pts = np.concatenate([N[near], inv[near]])
        pts = pts[np.isfinite(pts)]
        re_lo, re_hi = np.percentile(pts.real, [10, 90])
        im_lo, im_hi = np.percentile(pts.imag, [10, 90])
        half = 0.6 * max(re_hi - re_lo, im_hi - im_lo, 1e-12)
        cx, cy = 0.5 * (re_lo + re_hi), 0.5 * (im_lo + im_hi)
        ax.set_xlim(cx - half, cx + half)
        ax.set_ylim(cy - half, cy + half)
        return fig

    def _spec_table(self, study: Any) -> str:
        import html

        from frachybrid.scenario.study import spec_status

        if not study.scenario.specs:
            return "<p>no specs in this scenario</p>"
        if study.is_reset:
            return "<p>specs apply to linear controllers (the base design)</p>"
        rows = []
        for item, v in zip(study.scenario.specs, study.specs().values, strict=True):
            result = spec_status(v)
            note = f"<br><small>{html.escape(v.note)}</small>" if v.note else ""
            colour = "#1a7f37" if v.passed else "#cf222e"  # FAIL in red, pass in green
            rows.append(
                f"<tr><td>{html.escape(_spec_label(item, v))}</td><td>{_fmt(v.target)}</td>"
                f"<td>{_fmt(v.achieved)}</td><td>{html.escape(v.unit)}</td>"
                f"<td class='{'pass' if v.passed else 'fail'}' style='color:{colour};font-weight:bold'>"
                f"{result}{note}</td></tr>"
            )
        return (
            "<table class='fh-spec-table'><tr><th>spec</th><th>target</th><th>achieved</th><th>unit</th>"
            "<th>result</th></tr>" + "".join(rows) + "</table>"
        )

    def _start_simulation(self, s: Any) -> None:
        """Simulate the latest settings: while a run is in flight, newer requests replace one
        pending request (slider steps coalesce; superseded work is never queued), and only the
        latest run's figure is shown."""
        if s.simulation is None:
            self.response_view.update(_EMPTY)
            return
        sampled = bool(self.sampled.value) and s.discrete is not None
        with self._lock:
            self._pending = (s, sampled)
            if self._running:
                return
            self._running = True
        threading.Thread(target=self._run_simulations, daemon=True).start()

    def _run_simulations(self) -> None:
        """Worker thread: run the pending request until none is left; show each latest result.

        The spinner shows from the moment a run starts (not while a slider still moves: showing it
        lays the page out again, which cost the step that showed it 150-300 ms)."""
        busy = False
        while True:
            self._wait_for_quiet(starting=True)
            with self._lock:
                job, self._pending = self._pending, None
                if job is None:
                    self._running = False
                    break
            if not busy:
                busy = True
                self._in_document(lambda: self._set_busy(True))
            try:
                data, message, note = _simulator().submit(_simulate, *job).result()
                self._last_job = job
            except RuntimeError:  # the worker pool is shut down: the server is stopping
                with self._lock:
                    self._running = False
                return
            except Exception as exc:  # the worker died: say so rather than spin forever
                data, message, note = None, f"the simulation failed ({type(exc).__name__}: {exc})", ""
            if self._wait_for_quiet():
                self._in_document(
                    lambda data=data, message=message, note=note: self._show_response(data, message, note)
                )
        if busy:  # (still shown if a newer thread has started a run meanwhile)
            self._in_document(lambda: self._set_busy(self._running))

    def _wait_for_quiet(self, starting: bool = False) -> bool:
        """Wait until :data:`QUIET_S` after the last move of a parameter, then say whether to go on.

        Before a run (``starting``): the simulation starts only once the parameters are quiet, so
        that while a slider moves the two cores go to the phase margins and the browser (a run
        started on each step made every step 3-4x slower on 2 cores; ``benchmarks/app_speed.py``).
        After a run: whether to show it, not when a newer request is pending (it is superseded)
        nor while the user is still moving a control (a new response redraws in the browser)."""
        while True:
            with self._lock:
                if self._pending is not None and not starting:
                    return False
            quiet = time.monotonic() - self._last_edit
            if quiet >= QUIET_S:
                return True
            time.sleep(QUIET_S - quiet)

    def _show_response(self, data: dict[str, Any] | None, message: str, note: str = "") -> None:
        if data is not None:
            self.response_view.update(data["run"], data.get("continuous"))
            if not self.response.objects:
                self.response.objects = [pn_bokeh(self.pn, self.response_view.layout)]
        self.response_note.object = note
        if message:
            self.error.object = message
            self.error.visible = True

    def _set_busy(self, busy: bool) -> None:
        """The spinner and its label, shown only while a simulation runs."""
        self.busy.value = busy
        self.busy.visible = busy


COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


class _BodeViews:
    """Bokeh magnitude and phase plots of the open loop per subsystem, margins marked; updating
    sends only the new arrays to the browser (it draws)."""

    def __init__(self) -> None:
        from bokeh.layouts import column
        from bokeh.models import ColumnDataSource
        from bokeh.models.annotations import Span
        from bokeh.plotting import figure

        self.mag = figure(
            x_axis_type="log", height=230, sizing_mode="stretch_width", y_axis_label="magnitude (dB)"
        )
        self.ph = figure(
            x_axis_type="log",
            height=230,
            sizing_mode="stretch_width",
            x_range=self.mag.x_range,
            x_axis_label="frequency (rad/s)",
            y_axis_label="phase (deg)",
        )
        # one line pair per subsystem, made when a design first has that many (a first page with
        # two subsystems sends 2 of the 6 possible pairs: 60 fewer Bokeh models to build and draw)
        self.lines: list[Any] = []
        self._renderers: list[tuple[Any, Any]] = []  # each line pair's (magnitude, phase) renderers
        self._items: list[Any] = []
        self._legend: Any = None  # made with the first line
        self.marks = ColumnDataSource({"w": [], "y0": [], "y1": [], "text": [], "dy": []})
        self.ph.segment("w", "y0", "w", "y1", source=self.marks, color="red", line_width=2)
        # labels of crossovers close in frequency are stacked (dy, px) instead of drawn over each other
        self.ph.text(
            "w", "y1", text="text", source=self.marks, text_font_size="8pt", x_offset=4, y_offset="dy"
        )
        # gain margins: from |L| at the phase crossover up to 0 dB, on the magnitude plot
        self.gm = ColumnDataSource({"w": [], "y0": [], "y1": [], "text": [], "dy": []})
        self.mag.segment("w", "y0", "w", "y1", source=self.gm, color="purple", line_width=2)
        self.mag.text("w", "y0", text="text", source=self.gm, text_font_size="8pt", x_offset=4, y_offset="dy")
        self.mag.add_layout(Span(location=0, dimension="width", line_color="gray", line_dash="dotted"))
        self.ph.add_layout(Span(location=-180, dimension="width", line_color="gray", line_dash="dotted"))
        self.layout = column(self.mag, self.ph, sizing_mode="stretch_width")

    def _ensure_lines(self, n: int) -> None:
        """At least ``min(n, len(COLORS))`` line pairs (magnitude and phase, one source each)."""
        from bokeh.models import ColumnDataSource
        from bokeh.models.annotations import Legend, LegendItem

        while len(self.lines) < min(n, len(COLORS)):
            k = len(self.lines)
            src = ColumnDataSource({"w": [], "db": [], "deg": []})
            line: Any = self.mag.line("w", "db", source=src, color=COLORS[k], visible=False)
            self._renderers.append(
                (line, self.ph.line("w", "deg", source=src, color=COLORS[k], visible=False))
            )
            self.lines.append(src)
            # (a legend item lists its renderer even while hidden: items are kept in step in update)
            self._items.append(LegendItem(label=f"K·G{k + 1}", renderers=[line]))
            if self._legend is None:
                self._legend = Legend(items=[], location="top_right")
                self.mag.add_layout(self._legend)

    def update(self, curves: list[tuple[Any, Any]]) -> None:
        """Draw the open loop ``(bode, margins)`` of each subsystem (the first ``len(COLORS)``)."""
        self._ensure_lines(len(curves))
        marks: dict[str, list[Any]] = {"w": [], "y0": [], "y1": [], "text": [], "dy": []}
        gms: dict[str, list[Any]] = {"w": [], "y0": [], "y1": [], "text": [], "dy": []}
        for k, (src, renderers) in enumerate(zip(self.lines, self._renderers, strict=True)):
            if k < len(curves):
                b, m = curves[k]
                src.data = {"w": b.omega, "db": b.magnitude_db, "deg": b.phase_deg}
                for r in renderers:
                    r.visible = True
                if math.isfinite(m.gain_crossover) and math.isfinite(m.phase_margin):
                    marks["w"].append(m.gain_crossover)
                    marks["y0"].append(-180.0)
                    marks["y1"].append(m.phase_margin - 180.0)
                    marks["text"].append(f"PM {m.phase_margin:.1f}° (G{k + 1})")
                    marks["dy"].append(_stacked(marks["w"][:-1], m.gain_crossover))
                if math.isfinite(m.phase_crossover) and math.isfinite(m.gain_margin):
                    gms["w"].append(m.phase_crossover)
                    gms["y0"].append(-m.gain_margin)
                    gms["y1"].append(0.0)
                    gms["text"].append(f"GM {m.gain_margin:.1f} dB (G{k + 1})")
                    gms["dy"].append(_stacked(gms["w"][:-1], m.phase_crossover))
            else:
                for r in renderers:
                    r.visible = False
        shown = self._items[: len(curves)]
        if self._legend is not None and list(self._legend.items) != shown:  # only the curves drawn
            self._legend.items = shown
        self.marks.data = marks
        self.gm.data = gms


def _stacked(others: list[float], w: float) -> float:
    """Vertical offset (px) of a label at ``w``: 12 px down for each earlier label within a factor
    1.5 of it in frequency (so two close crossovers' labels do not overlap)."""
    return -12.0 * sum(1 for o in others if max(o, w) / min(o, w) < 1.5)


class _PhaseView:
    """Bokeh plot of |arg c_i - arg c_j| per pair against the 90° bound."""

    def __init__(self) -> None:
        from bokeh.models import ColumnDataSource, Range1d
        from bokeh.models.annotations import Span
        from bokeh.plotting import figure

        self.figure = figure(
            x_axis_type="log",
            height=300,
            sizing_mode="stretch_width",
            x_axis_label="frequency (rad/s)",
            y_axis_label="|arg c_i - arg c_j| (deg)",
            y_range=Range1d(start=0, end=100),  # the 90° bound stays in view (auto-fit showed 0–8° only)
        )
        self.sources = []
        for c in COLORS:
            src = ColumnDataSource({"w": [], "d": []})
            self.figure.line("w", "d", source=src, color=c)
            self.sources.append(src)
        self.figure.add_layout(Span(location=90, dimension="width", line_color="red", line_dash="dashed"))

    def update(self, q: Any) -> None:
        pairs = [] if q is None else list(q.pairs)
        for k, src in enumerate(self.sources):
            if k < len(pairs):
                src.data = {"w": pairs[k].omega, "d": pairs[k].difference_deg}
            elif len(src.data["w"]):  # an unused line already empty is left alone (no message)
                src.data = {"w": [], "d": []}


_POOL: Any = None
_POOL_LOCK = threading.Lock()


def _simulator() -> Any:
    """One worker process for the time simulations: the server's event loop (and its frequency
    views) never waits for the GIL held by a compiled simulation kernel."""
    global _POOL  # noqa: PLW0603 - one pool per server process, created on first use
    with _POOL_LOCK:
        if _POOL is None:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
            # niced: the server's own work (the frequency views, within 300 ms) goes first
            _POOL = ProcessPoolExecutor(
                max_workers=1,
                mp_context=mp.get_context(method),
                initializer=_worker_init,
                initargs=(os.getpid(),),
            )
        return _POOL


def start_worker() -> None:
    """Start the simulation worker now (:func:`serve` calls this before the server binds its port, so
    that a forked worker never holds the listening socket)."""
    _simulator().submit(os.getpid).result()


def shutdown() -> None:
    """Stop the simulation worker process (when the server stops)."""
    global _POOL
    with _POOL_LOCK:
        pool, _POOL = _POOL, None
    if pool is not None:
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        # wait: the pool's manager thread sees the terminated worker and ends, so that the
        # interpreter's exit hook does not write to its closed wake-up pipe (EBADF at exit)
        pool.shutdown(wait=True, cancel_futures=True)


def _worker_init(parent: int) -> None:
    """In the worker: a lower priority, and exit when the server's process dies."""
    from frachybrid._process import exit_with_parent

    if hasattr(os, "nice"):
        os.nice(10)
    exit_with_parent(parent, immediate=False)  # forked from a request thread: poll, no PDEATHSIG


#: An empty response (a scenario without a [simulation] section).
_EMPTY: dict[str, Any] = {
    "t": np.zeros(0), "y": np.zeros(0), "u": np.zeros(0), "r": np.zeros(0),
    "resets": {"t": [], "y": []}, "switches": [],
    "markers": {"t": [], "y": [], "text": []}, "limit_cycle": "",
}  # fmt: skip
#: The worker's continuous runs by scenario (JSON): a sampled run draws the continuous one beside it
#: without simulating it again when only the checkbox changed.
_CONTINUOUS: dict[str, dict[str, Any]] = {}


def _continuous(s: Any) -> dict[str, Any]:
    from frachybrid.app.response import response_data
    from frachybrid.scenario import run

    key = s.model_dump_json()
    if key not in _CONTINUOUS:
        if len(_CONTINUOUS) > 16:
            _CONTINUOUS.clear()
        _CONTINUOUS[key] = response_data(run.simulate(s, sampled=False)[0])
    return _CONTINUOUS[key]


def _simulate(s: Any, sampled: bool) -> tuple[dict[str, Any] | None, str, str]:
    """In the worker process: the run's data for the response view (and, for a sampled run, the
    continuous run's beside it), or the error's message; and a one-line note of the run (memory,
    resets, limit cycle)."""
    from frachybrid.app.response import response_data
    from frachybrid.scenario import run

    try:
        if sampled:
            r = run.simulate(s, sampled=True)[0]
            data = {"run": response_data(r), "continuous": _continuous(s)}
        else:
            r = run.simulate(s, sampled=False)[0]
            data = {"run": response_data(r)}
            _CONTINUOUS[s.model_dump_json()] = data["run"]
    except FrachybridError as exc:
        return None, " ".join(str(exc).split()), ""
    note = f"{'sampled' if sampled else 'continuous'} run"
    if r.settings.get("memory"):
        note += f", memory **{r.settings['memory']}**"
    note += f": {r.reset_times.size} resets, {r.switch_times.size} switches"
    if r.reset_times.size:
        note += f", limit cycle {data['run']['limit_cycle']}"
    return data, "", note


def _response_png(s: Any, sampled: bool) -> bytes | None:
    """In the worker: the response as a PNG figure (the "save figure" button)."""
    from frachybrid.plotting.frequency import detached_figures
    from frachybrid.scenario import run

    try:
        r = run.simulate(s, sampled=sampled)[0]
    except FrachybridError:
        return None
    buf = io.BytesIO()
    with detached_figures():
        fig = r.plot(
            label=s.name, y_label=s.units.output or "output y", u_label=s.units.control or "control u"
        )
        fig.savefig(buf, format="png", dpi=120)
    return buf.getvalue()


def _warm_worker(s: Any) -> None:
    """In the worker: a few steps of the scenario's simulation (and of its sampled loop) so that the
    compiled kernels are ready before the first request (errors are the first request's to show)."""
    from frachybrid.scenario import run

    if s.simulation is None:
        return
    short = s.model_copy(
        update={"simulation": s.simulation.model_copy(update={"t_final": 50 * s.simulation.dt})}
    )
    for sampled in (False, True) if s.discrete is not None else (False,):
        try:
            run.simulate(short, sampled=sampled)
        except FrachybridError:
            return


def build_app(scenario: Any) -> Any:
    """The Panel layout for a scenario (a new :class:`DesignApp` per browser session)."""
    return DesignApp(scenario).layout
