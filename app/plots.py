"""The explorer's plots: HoloViews DynamicMaps on the session's streams.

A HoloViews refresh costs a few milliseconds *per layer* of an overlay, so the
live plots are kept to one layer per stream and per fiber, and their options
live on prototype elements that the callbacks `clone` (a clone keeps its
options, so nothing is re-styled per frame). What does not move with the fiber
— walls, the flow profile, the known planes, the mode regions of the Γ diagram,
Jeffery's line — is drawn once per model by Bokeh hooks, which read the
session's ``model`` stream.
"""

from __future__ import annotations

import inspect
import weakref
from functools import partial

import holoviews as hv
import numpy as np
from bokeh.models import BoxAnnotation, ColumnDataSource, Span

from fibersim.observables import jeffery_frequency, poiseuille_shear_rate
from fibersim.reference import paper_points_n10

from . import tables

#: colours of the two fibers: slot 0 (the chosen system), slot 1 (its twin when side by side)
SLOT_COLOURS = ("#1f77b4", "#e66100")
#: the shipped z_c(A) curves of the Γ diagram: (colour, dash, marker) for walls / no walls
TABLE_STYLE = {True: ("#222222", "solid", "circle"), False: ("#777777", "dashed", "triangle")}
MODE_COLOURS = ("#cfe2f3", "#d9ead3", "#fce5cd")
#: options of every plot: a toolbar with the PNG save tool, and the 2D canvas rather than WebGL (which a
#: browser without a GPU emulates in software, at several times the cost per frame)
TOOLBAR = dict(
    toolbar="above",
    default_tools=["save", "pan", "wheel_zoom", "box_zoom", "reset"],
    backend_opts={"plot.output_backend": "canvas"},
)


def _empty(proto):
    return proto.clone(([], []))


# ---------------------------------------------------------------------- hooks (static decorations)
# A hook lives in HoloViews' process-wide option store (Store.custom_options) as long as its element, and the
# element as long as the session's plots: a hook holding the session's Pipe (or the explorer) strongly would
# keep every closed session alive. Hooks therefore hold their pipe and callback weakly.
def _weak_data(pipe: hv.streams.Pipe):
    """A function giving ``pipe.data``, or None once the pipe (its session) is gone."""
    ref = weakref.ref(pipe)

    def data():
        p = ref()
        return None if p is None else p.data

    return data


def walls_hook(pipe: hv.streams.Pipe, h: float):
    """Walls as grey bands, or without walls the v0 = 0 planes as dashed lines; follows ``pipe.data['walls']``."""
    pipe_data = _weak_data(pipe)

    def hook(plot, element):
        data = pipe_data()
        if data is None:
            return
        marks = plot.handles.get("fs_walls")
        if marks is None:
            marks = [
                BoxAnnotation(top=0.0, fill_color="grey", fill_alpha=0.35, line_alpha=0, level="underlay"),
                BoxAnnotation(bottom=h, fill_color="grey", fill_alpha=0.35, line_alpha=0, level="underlay"),
                Span(location=0.0, dimension="width", line_color="grey", line_dash="dashed"),
                Span(location=h, dimension="width", line_color="grey", line_dash="dashed"),
            ]
            for m in marks:
                plot.state.add_layout(m)
            plot.handles["fs_walls"] = marks
        walls = bool(data.get("walls"))
        for m, on in zip(marks, (walls, walls, not walls, not walls), strict=True):
            if m.visible != on:
                m.visible = on

    return hook


def profile_hook(h: float):
    """The flow profile v0(z) with a few arrows, drawn once at the left of the channel."""

    def hook(plot, element):
        if "fs_profile" in plot.handles:
            return
        x0, scale = -0.5 * h, 0.4 * h
        zp = np.linspace(0, h, 60)
        fig = plot.state
        r1 = fig.line(x0 + scale * 4 * zp * (h - zp) / h**2, zp, line_color="#aaaaaa")
        zs = np.linspace(0, h, 11)[1:-1]
        r2 = fig.segment(np.full_like(zs, x0), zs, x0 + scale * 4 * zs * (h - zs) / h**2, zs, line_color="#aaaaaa")
        for r in (r1, r2):
            r.level = "underlay"
        plot.handles["fs_profile"] = (r1, r2)

    return hook


def zc_hook(model: hv.streams.Pipe, planes: tables.Planes):
    """The known z_c for the current parameters as horizontal lines: dashed (shipped table), dotted (paper)."""
    model_data = _weak_data(model)

    def hook(plot, element):
        data = model_data()
        if data is None:
            return
        spans = plot.handles.get("fs_zc")
        if spans is None:
            spans = [Span(dimension="width", line_width=1.5, visible=False) for _ in range(6)]
            for s in spans:
                plot.state.add_layout(s)
            plot.handles["fs_zc"] = spans
        lines = known_planes(data, planes)
        for i, s in enumerate(spans):
            if i < len(lines):
                z, colour, dash = lines[i]
                if (s.location, s.line_color, s.line_dash, s.visible) != (z, colour, dash, True):
                    s.update(location=z, line_color=colour, line_dash=dash, visible=True)
            elif s.visible:
                s.visible = False

    return hook


def known_planes(data: dict, planes: tables.Planes) -> list[tuple[float, str, str]]:
    """(z_c, colour, dash) of the known planes for the model in ``data`` and the systems shown."""
    out = []
    for walls in (True, False):
        if data["walls"] == walls or data["side_by_side"]:
            colour = SLOT_COLOURS[0 if data["walls"] == walls else 1]
            for z, _ in planes.z_c(data["N"], data["A"], walls, data["hydrodynamics"]):
                out.append((z, colour, "dashed"))
            if walls:
                out += [(z, "black", "dotted") for z, _ in tables.paper_z_c(data["N"], data["A"], True)]
    return out


def jeffery_hook(model: hv.streams.Pipe, h: float):
    """Jeffery's 1/τ(z_f) for a spheroid of aspect ratio N, updated when N changes."""
    model_data = _weak_data(model)

    def hook(plot, element):
        data = model_data()
        if data is None:
            return
        z = np.linspace(0.5, h / 2 - 0.5, 80)
        f = jeffery_frequency(poiseuille_shear_rate(z, h), data["N"])
        src = plot.handles.get("fs_jeffery")
        if src is None:
            src = ColumnDataSource({"x": z, "y": f})
            plot.state.line(
                "x", "y", source=src, line_color="black", line_dash="dashed", legend_label="Jeffery, r_e = N"
            )
            plot.state.legend.location = "top_right"
            plot.state.legend.background_fill_alpha = 0.6
            plot.handles["fs_jeffery"] = src
            plot.handles["fs_jeffery_N"] = data["N"]
        elif plot.handles["fs_jeffery_N"] != data["N"]:
            src.data = {"x": z, "y": f}
            plot.handles["fs_jeffery_N"] = data["N"]

    return hook


def phase_hook(model: hv.streams.Pipe, planes: tables.Planes, h: float, on_new_models=None):
    """The Γ diagram's background: mode regions and boundaries, the paper's points, the shipped z_c(A) curves.

    The shipped curves are replaced when ``N`` or the level changes; ``on_new_models()`` is then called
    (the document must recompute its model graph; a bound method is held weakly).
    """
    model_data = _weak_data(model)
    callback_ref = weakref.WeakMethod(on_new_models) if inspect.ismethod(on_new_models) else lambda: on_new_models

    def hook(plot, element):
        data = model_data()
        if data is None:
            return
        key = (data["N"], data["hydrodynamics"])
        fig = plot.state
        if "fs_phase_static" not in plot.handles:
            h2 = h / 2
            a = np.geomspace(0.01, 5.0, 120)
            c0 = np.clip(h2 - planes.gamma0 * a, 0, h2)
            c1 = np.clip(h2 - planes.gamma1 * a, 0, h2)
            rs = []
            bands = [(c0, np.full_like(a, h2)), (c1, c0), (np.zeros_like(a), c1)]
            for (lo, hi), colour in zip(bands, MODE_COLOURS, strict=True):
                rs.append(fig.varea(x=a, y1=lo, y2=hi, fill_color=colour, fill_alpha=0.9))
            rs.append(fig.line(a, c0, line_color="grey", line_dash="dashed"))
            rs.append(fig.line(a, c1, line_color="grey", line_dash="dotted"))
            pts = paper_points_n10()
            pa, pz = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
            pe = np.array([p[2] or 0.0 for p in pts])
            rs.append(fig.segment(pa, pz - pe, pa, pz + pe, line_color="black"))
            rs.append(fig.scatter(pa, pz, marker="square", size=7, line_color="black", fill_color="white"))
            for r in rs[:5]:
                r.level = "underlay"
            for x, y, text in ((1.2, h2 - 3, "mode 1"), (0.03, h2 - 9, "mode 2"), (0.012, 2, "mode 3")):
                fig.text(x=[x], y=[y], text=[text], text_font_size="9pt", text_color="#555555")
            plot.handles["fs_phase_static"] = rs
        if plot.handles.get("fs_phase_key") != key:
            for r in plot.handles.get("fs_phase_table", []):
                if r in fig.renderers:
                    fig.renderers.remove(r)
            rs = []
            for walls in (True, False):
                rows = planes.rows(data["N"], data["hydrodynamics"], walls)
                if rows is None or len(rows) == 0:
                    continue
                ok = tables.stable(rows[rows["status"] == "ok"])
                colour, dash, marker = TABLE_STYLE[walls]
                for b in branches(ok):
                    rs.append(fig.line(b[:, 0], b[:, 1], line_color=colour, line_width=1.5, line_dash=dash))
                if len(ok):
                    a_ok, z_ok = ok["A"].to_numpy(float), ok["z_c"].to_numpy(float)
                    rs.append(fig.scatter(a_ok, z_ok, size=6, marker=marker, color=colour))
                bad = tables.unstable(rows[rows["status"] == "ok"])
                if len(bad):
                    a_u, z_u = bad["A"].to_numpy(float), bad["z_c"].to_numpy(float)
                    rs.append(fig.scatter(a_u, z_u, size=6, marker=marker, line_color=colour, fill_color="white"))
                out = rows[rows["status"] == "out"]
                if len(out):
                    a_out = out["A"].to_numpy(float)
                    rs.append(fig.scatter(a_out, np.zeros(len(out)), size=9, marker="inverted_triangle", color=colour))
            plot.handles["fs_phase_table"] = rs
            plot.handles["fs_phase_key"] = key
            callback = callback_ref()
            if callback is not None:
                callback()

    return hook


def branches(rows) -> list[np.ndarray]:
    """Join planes into curves: at each A, the k-th plane from the top belongs to branch k; arrays (n, 2)."""
    by_a: dict[float, list[float]] = {}
    for a, z in zip(rows["A"].to_numpy(float), rows["z_c"].to_numpy(float), strict=True):
        if np.isfinite(z):
            by_a.setdefault(a, []).append(z)
    n = max((len(v) for v in by_a.values()), default=0)
    out = []
    for k in range(n):
        pts = [(a, sorted(v, reverse=True)[k]) for a, v in sorted(by_a.items()) if len(v) > k]
        if len(pts) >= 2:
            out.append(np.array(pts))
    return out


# ---------------------------------------------------------------------- the fiber
def shape_plot(pipe: hv.streams.Pipe, h: float, title: str, colour: str) -> hv.DynamicMap:
    """The fiber to scale (beads as circles of diameter 1) in a square window that follows it."""
    proto = hv.Points([], ["x − x̄", "z"]).opts(
        radius=0.5, color=colour, alpha=0.75, line_color="black", framewise=True, frame_width=240, frame_height=240,
        title=title, hooks=[walls_hook(pipe, h)], tools=["hover"], **TOOLBAR,
    )  # fmt: skip

    window = {"half": 6.0, "zc": 10.0}

    def shape(data):
        # the window moves only when the fiber nears its edge: fewer range changes, fewer relayouts
        x, z = data["x"], data["z"]
        if len(x):
            half = 0.5 * (len(x) - 1) * 1.01 + 1.5  # holds the straight fiber in any orientation
            lo, hi = float(z.min()), float(z.max())
            zc = window["zc"]
            if half != window["half"] or lo < zc - half + 0.5 or hi > zc + half - 0.5:
                zc = round(2.0 * 0.5 * (lo + hi)) / 2.0
            window.update(half=half, zc=zc)
        half, zc = window["half"], window["zc"]
        return proto.clone((x, z), extents=(-half, zc - half, half, zc + half))

    return hv.DynamicMap(shape, streams=[pipe])


def channel_plot(pipe: hv.streams.Pipe, h: float, title: str, colour: str) -> hv.DynamicMap:
    """The fiber (to scale) in the whole channel, with the walls and the flow profile v0(z)."""
    proto = hv.Curve([], "x", "z").opts(
        color=colour, line_width=4, framewise=True, frame_width=190, frame_height=240, title=title,
        hooks=[walls_hook(pipe, h), profile_hook(h)], **TOOLBAR,
    )  # fmt: skip

    def channel(data):
        # the channel and a margin; beyond the walls' planes (no walls) in steps of 10
        x, z = data["x"], data["z"]
        zmin = min(-2.0, 10.0 * np.floor((float(z.min()) - 3.0) / 10.0)) if len(z) else -2.0
        zmax = max(h + 2.0, 10.0 * np.ceil((float(z.max()) + 3.0) / 10.0)) if len(z) else h + 2.0
        return proto.clone((x, z), extents=(-0.55 * h, zmin, 0.55 * h, zmax))

    return hv.DynamicMap(channel, streams=[pipe])


# ---------------------------------------------------------------------- traces and flips
def _overlay(layers):
    out = layers[0]
    for layer in layers[1:]:
        out = out * layer
    return out


def _zm_curve(data, proto, model, planes):
    """The z_m trace; its vertical extent also takes in the known planes, so that they are in view."""
    zc = [z for z, _, _ in known_planes(model.data, planes)]
    if not zc or not len(data["z_m"]):
        return proto.clone(data)
    lo, hi = min(min(zc), float(np.min(data["z_m"]))), max(max(zc), float(np.max(data["z_m"])))
    pad = 0.05 * (hi - lo) + 0.1
    return proto.clone(data, extents=(None, lo - pad, None, hi + pad))


def zm_plot(model, zm_buffers, flip_pipes, planes: tables.Planes):
    """z_m(t) of each fiber with its flips marked (z_f), and the known z_c as lines."""
    style = dict(frame_width=430, frame_height=190, framewise=True, hooks=[zc_hook(model, planes)], **TOOLBAR,
                 title="z_m(t) · dots: flips z_f · lines: known z_c")  # fmt: skip
    layers = []
    for s, colour in enumerate(SLOT_COLOURS):
        curve = hv.Curve([], "t", "z_m").opts(color=colour, **style)
        marks = hv.Scatter([], "t", "z_m").opts(color=colour, size=6, line_color="black", **style)
        layers.append(
            hv.DynamicMap(partial(_zm_curve, proto=curve, model=model, planes=planes), streams=[zm_buffers[s]])
        )
        layers.append(hv.DynamicMap(lambda data, p=marks: p.clone((data["t_f"], data["z_f"])), streams=[flip_pipes[s]]))
    return _overlay(layers)


def kappa_plot(kappa_buffers):
    """Mean curvature κ(t) of each fiber."""
    layers = []
    for s, colour in enumerate(SLOT_COLOURS):
        curve = hv.Curve([], "t", "kappa").opts(
            color=colour, frame_width=430, frame_height=150, title="curvature κ(t)", framewise=True, **TOOLBAR
        )
        layers.append(hv.DynamicMap(lambda data, p=curve: p.clone(data), streams=[kappa_buffers[s]]))
    return _overlay(layers)


def _tau(data, proto, model, h: float):
    """1/τ at z_f; the vertical range takes in Jeffery's line (drawn by a hook) and the points."""
    z = np.linspace(0.5, h / 2 - 0.5, 80)
    top = float(np.max(jeffery_frequency(poiseuille_shear_rate(z, h), model.data["N"])))
    if len(data["inv_tau"]):
        top = max(top, float(np.max(data["inv_tau"])))
    return proto.clone((data["z_tau"], data["inv_tau"]), extents=(0.0, 0.0, h / 2, 1.1 * top))


def tau_plot(model, flip_pipes, h: float):
    """Tumbling frequency 1/τ against z_f, with Jeffery's line for a spheroid of aspect ratio N."""
    layers = []
    for s, colour in enumerate(SLOT_COLOURS):
        proto = hv.Scatter([], "z_f", "1/τ").opts(
            color=colour, size=6, line_color="black", frame_width=260, frame_height=190, framewise=True,
            title="1/τ against z_f · dashed: Jeffery", hooks=[jeffery_hook(model, h)], yformatter="%.4f",
            **TOOLBAR,
        )  # fmt: skip
        layers.append(hv.DynamicMap(partial(_tau, proto=proto, model=model, h=h), streams=[flip_pipes[s]]))
    return _overlay(layers)


def phase_plot(model, flip_pipes, live_pipes, planes: tables.Planes, h: float, on_new_models=None):
    """The Γ diagram: A (log) against z, the modes, the shipped z_c(A), the paper's points, the live fiber."""
    style = dict(
        logx=True, xlim=(0.01, 5.0), ylim=(0, h / 2), frame_width=360, frame_height=250, framewise=False,
        title="Γ diagram: A against z · ★ the fiber, dots: its z_f",
        hooks=[phase_hook(model, planes, h, on_new_models)], **TOOLBAR,
    )  # fmt: skip
    layers = []
    for s, colour in enumerate(SLOT_COLOURS):
        trail = hv.Scatter([], "A", "z").opts(color=colour, size=4, alpha=0.8, **style)
        live = hv.Scatter([], "A", "z").opts(color=colour, size=16, marker="star", line_color="black", **style)

        def trail_cb(data, p=trail):
            z = np.clip(data["z_f"], 0.0, h / 2)
            return p.clone((np.full(len(z), data["A"]), z))

        def live_cb(data, p=live):
            if data.get("z_m") is None:
                return _empty(p)
            return p.clone(([data["A"]], [min(max(data["z_m"], 0.0), h / 2)]))

        layers.append(hv.DynamicMap(trail_cb, streams=[flip_pipes[s]]))
        layers.append(hv.DynamicMap(live_cb, streams=[live_pipes[s]]))
    return _overlay(layers)
