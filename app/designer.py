"""The fiber-sorting designer's page: real fibers in a real channel → where each kind gathers.

A `Designer` is a ``param.Parameterized`` whose parameters are the page's controls, in the units an
engineer reads off a data sheet (µm, mm/s, mPa·s, kg/m³, GPa or N·m²); one to four `FiberInput` s are the
populations. *Design* hands the inputs, converted to SI, to `fibersim.designer.design` in a worker thread
(the tables answer at once; migration runs and the plane finder take seconds to minutes) and shows its
answer: the channel to scale with each plane and its band, z_m(t) in µm against s (`Design.plot`), the
table (`Design.to_dataframe`), the verdict and the warnings. Bad input shows the designer's `DesignError`
text, which names the quantity and its allowed range. No physics lives here.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections.abc import Callable
from functools import partial

import holoviews as hv
import pandas as pd
import panel as pn
import param

from fibersim.designer import PRESET_CHANNELS, PRESETS, Channel, Design, DesignError, Fiber, design
from fibersim.designer.populations import RANGES

hv.extension("bokeh", logo=False)

__all__ = ["CUSTOM", "Designer", "FiberInput"]

CUSTOM = "custom"
#: how the bending stiffness is given: Young's modulus E (GPa) or the bending rigidity EI (N·m²)
E_GPA, EI_NM2 = "E (GPa)", "EI (N·m²)"
#: said under the designer's messages, which give values in SI units
SI_NOTE = "(The designer checks in SI units: m, m/s, Pa·s, Pa, N·m²; this page's inputs are in µm, mm/s, mPa·s, GPa.)"
#: the most populations a design compares
MAX_FIBERS = 4


def _number(**kw) -> param.Number:
    """A physical input: any float (None when the field is empty); the designer checks its range."""
    return param.Number(allow_None=True, **kw)


class FiberInput(param.Parameterized):
    """One fiber population, in µm and GPa or N·m²; a preset fills it from `fibersim.designer.PRESETS`."""

    preset = param.Selector(
        default=CUSTOM, objects=[CUSTOM, *PRESETS], label="preset", doc="a real fiber with published numbers"
    )
    fiber_name = param.String("fiber", label="name", doc="the population's name (unique in a design)")
    length_um = _number(default=101.0, label="length L (µm)", doc="fiber length L in µm")
    diameter_um = _number(default=10.0, label="diameter d (µm)", doc="fiber diameter d in µm")
    stiffness = param.Selector(default=E_GPA, objects=[E_GPA, EI_NM2], doc="how the bending stiffness is given")
    youngs_modulus_gpa = _number(default=1.32e-3, label="Young's modulus E (GPa)", doc="E in GPa (EI = E·π·d⁴/64)")
    bending_rigidity = _number(default=6.48e-16, label="bending rigidity EI (N·m²)", doc="EI in N·m²")
    spread_um = _number(default=0.0, label="length spread σ_L (µm)", doc="standard deviation of L in µm")
    source = param.String("", doc="where the preset's numbers come from")

    def __init__(self, **params):
        super().__init__(**params)
        self._applying = False
        if self.preset != CUSTOM:
            self._apply_preset()

    @param.depends("preset", watch=True)
    def _apply_preset(self) -> None:
        if self.preset == CUSTOM:
            return
        f = PRESETS[self.preset]
        values = dict(fiber_name=f.name, length_um=_shown(f.length, 1e6), diameter_um=_shown(f.diameter, 1e6),
                      spread_um=_shown(f.length_spread, 1e6), source=f.source)  # fmt: skip
        if f.youngs_modulus is not None:
            values.update(stiffness=E_GPA, youngs_modulus_gpa=_shown(f.youngs_modulus, 1e-9))
        else:
            values.update(stiffness=EI_NM2, bending_rigidity=f.EI)
        self._applying = True
        try:
            self.param.update(**values)
        finally:
            self._applying = False

    @param.depends(
        "length_um", "diameter_um", "stiffness", "youngs_modulus_gpa", "bending_rigidity", "spread_um", watch=True
    )
    def _edited(self) -> None:
        if not self._applying and self.preset != CUSTOM:
            self.param.update(preset=CUSTOM, source=f"edited from {self.preset}: {self.source}")

    def fiber(self) -> Fiber:
        """The population in SI units; `DesignError` naming the quantity when an input is bad."""
        stiff = (
            {"youngs_modulus": _si(self, "youngs_modulus_gpa", "youngs_modulus", 1e9)}
            if self.stiffness == E_GPA
            else {"bending_rigidity": _si(self, "bending_rigidity", "bending_rigidity", 1.0)}
        )
        return Fiber(
            self.fiber_name, _si(self, "length_um", "length", 1e-6), _si(self, "diameter_um", "diameter", 1e-6),
            length_spread=_si(self, "spread_um", "length_spread", 1e-6), source=self.source, **stiff,
        )  # fmt: skip


def _shown(si: float, factor: float) -> float:
    """An SI value in the page's unit, without the float noise of the conversion (12 digits)."""
    return float(f"{si * factor:.12g}")


def _si(obj: param.Parameterized, name: str, quantity: str, factor: float) -> float:
    """Parameter ``name`` of ``obj`` (in the page's unit, SI = value × ``factor``) in SI; `DesignError` if empty."""
    value = getattr(obj, name)
    if value is None:
        lo, hi, _ = RANGES[quantity]
        label = obj.param[name].label
        unit = label.rsplit("(", 1)[-1].rstrip(")")
        raise DesignError(
            f"{label} is empty: enter a number in {unit}; allowed: {lo / factor:.3g} … {hi / factor:.3g} {unit}"
        )
    return value * factor


def _numeric(df: pd.DataFrame) -> pd.DataFrame:
    """The table with its columns of numbers and None as floats (None → NaN), so that they show as 4 digits or –."""
    out = df.copy()
    for col in out.columns:
        if out[col].dtype == object:
            try:
                out[col] = pd.to_numeric(out[col])
            except (TypeError, ValueError):
                pass  # a column of text
    return out


class Designer(pn.viewable.Viewer):
    """The fiber-sorting designer's page: inputs in physical units, a Design button, planes, curves, verdict."""

    n_fibers = param.Integer(2, bounds=(1, MAX_FIBERS), label="populations", doc="how many populations to compare")
    channel_preset = param.Selector(default=CUSTOM, objects=[CUSTOM, *PRESET_CHANNELS], label="channel preset")
    width_um = _number(default=500.0, label="channel width H (µm)", doc="wall-to-wall distance H in µm")
    max_speed_mm_s = _number(default=300.0, label="max. speed v_m (mm/s)", doc="centreline speed in mm/s")
    viscosity_mpa_s = _number(default=1410.0, label="viscosity η (mPa·s)", doc="liquid viscosity in mPa·s")
    density_kg_m3 = _number(default=1261.0, label="density ρ (kg/m³)", doc="liquid density in kg/m³ (for Re)")
    walls = param.Boolean(True, label="walls at z = 0 and z = H", doc="the channel's walls in the model")
    migrate = param.Boolean(True, label="migration runs (channel length)", doc="run fibers from the inlet heights")
    n_inlets = param.Integer(3, bounds=(1, 10), label="starts per population", doc="inlet heights run")
    inlet = param.Range((0.05, 0.5), bounds=(0.0, 0.5), label="inlet heights (fraction of H from the wall)")
    t_end_s = _number(default=None, label="run time per start (s; empty: 10⁵ d/v_m)", doc="simulated time in s")
    design = param.Event(label="Design")
    busy = param.Boolean(False, doc="a design is running")
    status = param.String("Press **Design**.", doc="what the designer is doing, in Markdown")

    def __init__(self, **params):
        self.fibers = [FiberInput(preset="pdms-10um")] + [FiberInput(fiber_name=f"fiber {i + 1}") for i in range(1, 4)]
        long = self.fibers[1]
        long.param.update(preset="pdms-10um")
        long.param.update(fiber_name="pdms-long", length_um=202.0)
        super().__init__(**params)
        self.result: Design | None = None
        self._applying = False
        self._view: pn.Row | None = None
        self._clock = None  # the periodic callback showing the time a design has taken, while one runs
        self._doing, self._started = "", 0.0
        self._error = pn.pane.Alert("", alert_type="danger", visible=False, css_classes=["fs-design-error"],
                                    sizing_mode="stretch_width")  # fmt: skip
        self._warnings = pn.pane.Alert("", alert_type="warning", visible=False, sizing_mode="stretch_width")
        self._verdict = pn.pane.Markdown("", css_classes=["fs-verdict"], sizing_mode="stretch_width")
        self._plot = pn.pane.HoloViews(None, linked_axes=False, visible=False, css_classes=["fs-design-plot"])
        self._table = pn.pane.DataFrame(None, index=False, float_format="{:.4g}".format, na_rep="–", visible=False,
                                        css_classes=["fs-design-table"], sizing_mode="stretch_width")  # fmt: skip
        self._sources = pn.pane.Markdown("", styles={"font-size": "0.85em"}, sizing_mode="stretch_width")
        if self.channel_preset != CUSTOM:
            self._apply_channel_preset()

    # ------------------------------------------------------------------ inputs
    @param.depends("channel_preset", watch=True)
    def _apply_channel_preset(self) -> None:
        if self.channel_preset == CUSTOM:
            return
        c = PRESET_CHANNELS[self.channel_preset]
        self._applying = True
        try:
            self.param.update(width_um=_shown(c.width, 1e6), max_speed_mm_s=_shown(c.v_max, 1e3),
                              viscosity_mpa_s=_shown(c.viscosity, 1e3), density_kg_m3=c.density)  # fmt: skip
        finally:
            self._applying = False

    @param.depends("width_um", "max_speed_mm_s", "viscosity_mpa_s", "density_kg_m3", watch=True)
    def _channel_edited(self) -> None:
        if not self._applying and self.channel_preset != CUSTOM:
            self.channel_preset = CUSTOM

    def channel(self) -> Channel:
        """The channel in SI units; `DesignError` naming the quantity when an input is bad."""
        name = self.channel_preset if self.channel_preset != CUSTOM else ""
        source = PRESET_CHANNELS[name].source if name else ""
        return Channel(
            _si(self, "width_um", "width", 1e-6), max_speed=_si(self, "max_speed_mm_s", "max_speed", 1e-3),
            viscosity=_si(self, "viscosity_mpa_s", "viscosity", 1e-3),
            density=_si(self, "density_kg_m3", "density", 1.0), name=name, source=source,
        )  # fmt: skip

    def inputs(self) -> tuple[list[Fiber], Channel, dict]:
        """The populations, the channel and the options of `fibersim.designer.design`; `DesignError` if bad."""
        fibers = []
        for i, f in enumerate(self.fibers[: self.n_fibers]):
            try:
                fibers.append(f.fiber())
            except DesignError as exc:
                raise DesignError(f"population {i + 1}: {exc}") from None
        options = dict(walls=self.walls, migrate=self.migrate, n_inlets=self.n_inlets, inlet=tuple(self.inlet),
                       t_end=self.t_end_s)  # fmt: skip
        return fibers, self.channel(), options

    # ------------------------------------------------------------------ the design, off the event loop
    @param.depends("design", watch=True)
    def _on_design(self) -> None:
        self.start()

    def start(self) -> threading.Thread | None:
        """Check the inputs and run the design in a worker thread (returned); None when busy or the input is bad."""
        if self.busy:
            return None
        try:
            fibers, channel, options = self.inputs()
        except DesignError as exc:
            self._show_error(str(exc))
            return None
        self.busy = True
        runs = f", then {len(fibers)} × {self.n_inlets} migration runs" if self.migrate else ""
        self._doing = (
            f"Designing {len(fibers)} population{'s' if len(fibers) > 1 else ''}: planes from the shipped tables "
            f"(or the plane finder where they do not cover a fiber: minutes to hours){runs}…"
        )
        self._started = time.perf_counter()
        self.status = self._doing
        doc = pn.state.curdoc  # served: the answer is shown on the event loop, after this callback's own updates
        doc = doc if doc is not None and doc.session_context is not None else None
        if doc is not None:  # the time so far, once a second
            self._clock = pn.state.add_periodic_callback(self._tick, period=1000)
        thread = threading.Thread(target=self._work, args=(fibers, channel, options, doc), daemon=True)
        thread.start()
        return thread

    def _work(self, fibers: list[Fiber], channel: Channel, options: dict, doc) -> None:
        """The worker thread: run the design, then show its answer (through ``doc``'s next tick when served)."""
        t0 = time.perf_counter()
        try:
            show = partial(self._show, design(fibers, channel, **options), time.perf_counter() - t0)
        except DesignError as exc:
            show = partial(self._show_error, str(exc))
        except Exception as exc:  # a failed run: said on the page (and in the server's log), the page stays usable
            traceback.print_exc()
            show = partial(self._show_error, f"the design failed: {type(exc).__name__}: {exc}", note="")
        if doc is None:
            self._finish(show)
        else:
            doc.add_next_tick_callback(partial(self._finish, show))

    def _tick(self) -> None:
        if self.busy:
            self.status = f"{self._doing} ({time.perf_counter() - self._started:.0f} s)"

    def _finish(self, show: Callable[[], None]) -> None:
        if self._clock is not None:
            self._clock.stop()
            self._clock = None
        try:
            show()
        except Exception as exc:  # e.g. the result could not be drawn
            traceback.print_exc()
            self._show_error(f"the answer could not be shown: {type(exc).__name__}: {exc}", note="")
        finally:
            self.busy = False

    def _show_error(self, message: str, note: str = SI_NOTE) -> None:
        self._error.param.update(object=f"**Cannot design:** {message}\n\n{note}".strip(), visible=True)
        self.status = "Fix the input and press **Design** again."

    def _show(self, result: Design, seconds: float) -> None:
        self.result = result
        self._error.visible = False
        self._verdict.object = f"**Verdict.** {result.verdict}"
        notes = [f"**{p.name}**: {w}" for p in result.populations for w in p.warnings]
        self._warnings.param.update(object="\n\n".join(notes), visible=bool(notes))
        self._plot.param.update(object=result.plot(), visible=True)
        self._table.param.update(object=_numeric(result.to_dataframe()), visible=True)
        sources = [f"*{p.name}*: {p.fiber.source}" for p in result.populations if p.fiber.source]
        if result.channel.source:
            sources.append(f"*channel {result.channel.name}*: {result.channel.source}")
        self._sources.object = ("**Sources.** " + " · ".join(sources)) if sources else ""
        self.status = f"Done in {seconds:.1f} s ({result.settings.get('hydro', '')} hydrodynamics)."

    @property
    def message(self) -> str:
        """The error now shown ('' when none)."""
        return self._error.object if self._error.visible else ""

    @property
    def verdict(self) -> str:
        """The verdict now shown ('' before a design)."""
        return self._verdict.object

    # ------------------------------------------------------------------ layout
    def _fiber_card(self, i: int, f: FiberInput) -> pn.Card:
        w, sw = pn.widgets, dict(sizing_mode="stretch_width")
        return pn.Card(
            w.Select.from_param(f.param.preset, **sw),
            w.TextInput.from_param(f.param.fiber_name, **sw),
            pn.Row(w.FloatInput.from_param(f.param.length_um, width=140, css_classes=["fs-length"]),
                   w.FloatInput.from_param(f.param.diameter_um, width=140)),
            w.RadioButtonGroup.from_param(f.param.stiffness, **sw),
            w.FloatInput.from_param(f.param.youngs_modulus_gpa, visible=f.param.stiffness.rx() == E_GPA, **sw),
            w.FloatInput.from_param(f.param.bending_rigidity, visible=f.param.stiffness.rx() == EI_NM2, **sw),
            w.FloatInput.from_param(f.param.spread_um, **sw),
            title=f"population {i + 1}", visible=self.param.n_fibers.rx() > i, css_classes=[f"fs-fiber-{i + 1}"],
            **sw,
        )  # fmt: skip

    def controls(self) -> pn.Column:
        """The input column: populations, channel, migration options, the Design button and the status."""
        w, sw = pn.widgets, dict(sizing_mode="stretch_width")
        return pn.Column(
            w.IntSlider.from_param(self.param.n_fibers, **sw),
            *(self._fiber_card(i, f) for i, f in enumerate(self.fibers)),
            pn.pane.Markdown("**channel**", margin=(10, 10, 0, 10)),
            w.Select.from_param(self.param.channel_preset, css_classes=["fs-channel"], **sw),
            pn.Row(w.FloatInput.from_param(self.param.width_um, width=140, css_classes=["fs-width"]),
                   w.FloatInput.from_param(self.param.max_speed_mm_s, width=140)),
            pn.Row(w.FloatInput.from_param(self.param.viscosity_mpa_s, width=140),
                   w.FloatInput.from_param(self.param.density_kg_m3, width=140)),
            w.Checkbox.from_param(self.param.walls),
            w.Checkbox.from_param(self.param.migrate),
            w.IntSlider.from_param(self.param.n_inlets, **sw),
            w.RangeSlider.from_param(self.param.inlet, step=0.01, **sw),
            w.FloatInput.from_param(self.param.t_end_s, css_classes=["fs-t-end"], **sw),
            pn.Row(w.Button.from_param(self.param.design, color="primary", disabled=self.param.busy,
                                       css_classes=["fs-design"], width=120),
                   pn.indicators.LoadingSpinner(value=self.param.busy, size=30)),
            width=330,
        )  # fmt: skip

    def __panel__(self) -> pn.viewable.Viewable:
        if self._view is not None:
            return self._view
        status = pn.pane.Markdown(self.param.status, css_classes=["fs-design-status"], sizing_mode="stretch_width")
        results = pn.Column(status, self._error, self._verdict, self._warnings, self._plot, self._table, self._sources,
                            sizing_mode="stretch_width")  # fmt: skip
        self._view = pn.Row(self.controls(), results, sizing_mode="stretch_width")
        return self._view
