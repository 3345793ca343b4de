"""The explorer's layout: the control column and the plots beside it, laid out from an `Explorer`'s parameters
and streams (no state of their own, no physics).
"""

from __future__ import annotations

import math
from functools import partial

import panel as pn
import param
from bokeh.models import Button as BokehButton
from bokeh.models import CustomJS, CustomJSTickFormatter, Div


def log_slider(
    obj: param.Parameterized, name: str, label: str, lo: float, hi: float, digits: int
) -> pn.widgets.FloatSlider:
    """A slider over log10 of the number parameter ``name`` of ``obj`` (lo … hi), linked both ways."""
    code = f"return (10 ** tick).toPrecision({digits})"
    slider = pn.widgets.FloatSlider(
        label=label, start=math.log10(lo), end=math.log10(hi), step=0.01, value=math.log10(getattr(obj, name)),
        format=CustomJSTickFormatter(code=code), sizing_mode="stretch_width",
    )  # fmt: skip

    def to_param(event):
        value = float(f"{10**event.new:.3g}")
        b0, b1 = obj.param[name].get_soft_bounds()  # the slider's range: softbounds where declared, else bounds
        setattr(obj, name, min(max(value, b0), b1))

    def to_widget(event):
        v = math.log10(event.new)
        if abs(v - slider.value) > 2e-3:
            slider.value = v

    slider.param.watch(to_param, "value")
    obj.param.watch(to_widget, name)
    return slider


def slider_and_input(ex, name: str, label: str, step: float) -> tuple[pn.widgets.FloatSlider, pn.widgets.FloatInput]:
    """A slider over the parameter's softbounds and a box to type any value, both bound to ``ex.param[name]``."""
    w = pn.widgets
    slider = w.FloatSlider.from_param(ex.param[name], label=label, step=step, sizing_mode="stretch_width")
    box = w.FloatInput.from_param(ex.param[name], name="", step=step, width=90, margin=(0, 10, 5, 10))
    return slider, box


def control_column(
    ex, model_keys
) -> tuple[pn.Column, pn.widgets.FileDownload, pn.widgets.FileDownload, pn.widgets.FloatSlider]:
    """The control column of explorer ``ex``, its two NetCDF downloads (renamed when ``model_keys`` change) and
    its time slider (the explorer sets its range and follows it: `Explorer.seek`)."""
    w = pn.widgets
    sw = dict(sizing_mode="stretch_width")
    actions = (("play", "success", ex.start), ("pause", "warning", ex.stop),
               ("step", "primary", ex.request_step), ("reset", "default", ex.restart))  # fmt: skip
    buttons = []
    for key, kind, fn in actions:
        button = w.Button(label=ex.param[key].label, color=kind, width=64, margin=(5, 4), css_classes=[f"fs-{key}"])
        button.on_click(lambda event, fn=fn: fn())
        buttons.append(button)
    download = w.FileDownload(
        callback=partial(ex.netcdf_bytes, 0), filename=ex.filename(0), label="⬇ trajectory (NetCDF)",
        color="primary", css_classes=["fs-netcdf"], **sw,
    )  # fmt: skip
    twin_download = w.FileDownload(
        callback=partial(ex.netcdf_bytes, 1), filename=ex.filename(1), label="⬇ twin trajectory (NetCDF)",
        color="primary", visible=ex.side_by_side, **sw,
    )  # fmt: skip

    def names(*_):
        download.filename = ex.filename(0)
        twin_download.filename = ex.filename(1)

    ex.param.watch(names, list(model_keys))
    # a Bokeh button with its JavaScript on the model itself (Panel's js_on_click keeps a process-wide registry)
    png_button = BokehButton(label="⬇ plots (PNG)", button_type="primary", css_classes=["fs-png"], width=290)
    png_button.js_on_event("button_click", CustomJS(code=PNG_JS))
    png = pn.pane.Bokeh(png_button)
    time_slider = w.FloatSlider(
        label="time shown (t0): back through what is computed", start=0.0, end=1.0, value=0.0, step=1.0,
        format="0", css_classes=["fs-scrub"], **sw,
    )  # fmt: skip
    column = pn.Column(
        w.Select.from_param(ex.param.preset, label="preset: the paper's cases", **sw),
        pn.Row(*buttons),
        time_slider,
        w.IntSlider.from_param(ex.param.N, label="beads N", css_classes=["fs-n"], **sw),
        log_slider(ex, "A", "bending stiffness A", *ex.param.A.softbounds, 3),
        *slider_and_input(ex, "z0", "initial height z0", 0.1),
        *slider_and_input(ex, "tilt", "initial tilt (degrees)", 0.5),
        w.Checkbox.from_param(ex.param.walls, label="walls at z = 0 and z = h = 50"),
        pn.pane.Markdown("hydrodynamics", margin=(0, 10)),
        w.RadioButtonGroup.from_param(ex.param.hydrodynamics, **sw),
        w.Checkbox.from_param(ex.param.side_by_side, label="walls and no walls, side by side"),
        log_slider(ex, "speed", "speed (t0 per second)", 10.0, 20000.0, 2),
        pn.pane.Markdown("**physical channel** (readouts)", margin=(10, 10, 0, 10)),
        pn.Row(
            w.FloatInput.from_param(ex.param.channel_um, label="h (µm)", width=130),
            w.FloatInput.from_param(ex.param.vmax_mm_s, label="v_m (mm/s)", width=130),
        ),
        download,
        twin_download,
        png,
        width=310,
    )
    return column, download, twin_download, time_slider


def page_heartbeat(doc) -> Div:
    """A hidden model in Bokeh Document ``doc`` whose ``tags`` the page sets to the time every 2 s, from when
    the page is shown (Bokeh's ``document_ready`` event): a served explorer hears from it while its page is open."""
    beat = Div(visible=False, name="fs-heartbeat")
    doc.add_root(beat)
    tick = "beat.tags = [Date.now()]; setInterval(() => { beat.tags = [Date.now()] }, 2000)"
    doc.js_on_event("document_ready", CustomJS(args={"beat": beat}, code=tick))
    return beat


def fiber_views(figures, slot: int) -> list:
    """The shape and channel views of ``slot`` as panes (none while the twin's are not made)."""
    if slot >= len(figures.shape):
        return []
    return [pn.pane.Bokeh(fig, margin=2) for fig in (figures.shape[slot], figures.channel[slot])]


def plots_view(ex, info: pn.Column) -> tuple[pn.FlexBox, pn.Row]:
    """The plots of explorer ``ex`` around its ``info`` column (alerts, explanation, readout), and the twin's row.

    A wrapping box: the plots flow onto more rows where the page (or a notebook's cell) is narrower.
    """
    f = ex.figures
    bokeh = partial(pn.pane.Bokeh, margin=2)
    fibers = [pn.Row(*fiber_views(f, s)) for s in range(2)]
    planes = ex.planes
    note = pn.pane.Markdown(
        "Γ diagram: modes 1, 2, 3 (blue, green, orange) between the lines `z = h/2 − Γ·A` with "
        f"Γ0 = {planes.gamma0:.0f} and Γ1 = {planes.gamma1:.0f} (measured: fibersim.planes.shipped); "
        "□ the paper's planes (N = 10, walls); ● solid / ▲ dashed: the shipped z_c(A) for this N and level, "
        "with / without walls (hollow: unstable), ▼ leaves the channel. "
        f"{planes.message[:1].upper()}{planes.message[1:]}.",
        styles={"font-size": "0.85em"},
        width=400,
    )
    main = pn.FlexBox(
        fibers[0], fibers[1], info, pn.Column(bokeh(f.zm), bokeh(f.kappa)), pn.Column(bokeh(f.phase), note),
        bokeh(f.tau), sizing_mode="stretch_width",
        styles={"flex": "1 1 0%", "min-width": "470px"},  # beside the controls while the widest plot row fits
    )  # fmt: skip
    return main, fibers[1]


#: client side: draw every Bokeh canvas of the page into one PNG, where it is on the screen, and download it
PNG_JS = """
const canvases = [];
function collect(root) {
  for (const el of root.querySelectorAll('*')) {
    if (el.shadowRoot) collect(el.shadowRoot);
    if (el.tagName === 'CANVAS' && el.width > 0 && el.height > 0) canvases.push(el);
  }
}
collect(document);
if (canvases.length === 0) return;
const rects = canvases.map(c => c.getBoundingClientRect()).filter(r => r.width > 0);
const x0 = Math.min(...rects.map(r => r.left)), y0 = Math.min(...rects.map(r => r.top));
const x1 = Math.max(...rects.map(r => r.right)), y1 = Math.max(...rects.map(r => r.bottom));
const s = window.devicePixelRatio || 1;
const out = document.createElement('canvas');
out.width = Math.ceil((x1 - x0) * s); out.height = Math.ceil((y1 - y0) * s);
const ctx = out.getContext('2d');
ctx.fillStyle = 'white'; ctx.fillRect(0, 0, out.width, out.height);
canvases.forEach(c => {
  const r = c.getBoundingClientRect();
  if (r.width > 0) ctx.drawImage(c, (r.left - x0) * s, (r.top - y0) * s, r.width * s, r.height * s);
});
const a = document.createElement('a');
a.download = 'fibersim_plots.png';
a.href = out.toDataURL('image/png');
document.body.appendChild(a); a.click(); a.remove();
"""
