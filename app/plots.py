"""The explorer's plots: Bokeh figures drawn once, fed by `ColumnDataSource` s.

Each frame only changes data: the beads (one small source per fiber, shared by its shape and channel
views) and the new trace samples (``stream`` with ``rollover``). What does not move with the fiber — walls,
the flow profile, the mode regions of the Γ diagram, the paper's points — is drawn once; what depends on
N, the walls or the level (the known planes, the shipped z_c(A) curves, Jeffery's line) is a source whose
data `Figures.set_model` replaces when they change.
"""

from __future__ import annotations

import numpy as np
from bokeh.models import (
    AllIndices,
    AllLabels,
    BasicTicker,
    BasicTickFormatter,
    ColumnDataSource,
    GlyphRenderer,
    Grid,
    LinearAxis,
    Range1d,
    Span,
    UnionRenderers,
)
from bokeh.plotting import figure

from fibersim.observables import jeffery_frequency, poiseuille_shear_rate
from fibersim.planes.reference import paper_points_n10

from . import tables

#: colours of the two fibers: slot 0 (the chosen system), slot 1 (its twin when side by side)
SLOT_COLOURS = ("#1f77b4", "#e66100")
#: the shipped z_c(A) curves of the Γ diagram: (colour, dash, marker) for walls / no walls
TABLE_STYLE = {True: ("#222222", "solid", "circle"), False: ("#777777", "dashed", "triangle")}
MODE_COLOURS = ("#cfe2f3", "#d9ead3", "#fce5cd")
#: samples kept in each trace source (the oldest roll over)
TRACE_LENGTH = 4000
#: the figures' tools (no box zoom: its overlay and handles are 8 models a figure); the 2D canvas, not WebGL
#: (emulated in software in a browser without a GPU)
TOOLS = dict(tools="save,pan,wheel_zoom,reset", toolbar_location="above", output_backend="canvas")


def _fig(title: str, width: int, height: int, tools: bool = True, **kw) -> figure:
    """A figure whose plotting area is ``width`` × ``height`` pixels; ``tools``: pan, zoom, save (a picture whose
    ranges the explorer sets needs none)."""
    opts = TOOLS if tools else dict(tools="", toolbar_location=None, output_backend="canvas")
    return figure(title=title, frame_width=width, frame_height=height, sizing_mode=None, **opts, **kw)


def flow_profile(h: float) -> tuple[list, list]:
    """The channel view's Poiseuille profile and its arrows, as the polylines (xs, ys) of one multi-line."""
    x0, scale = -0.5 * h, 0.4 * h
    zp = np.linspace(0, h, 60)
    xs, ys = [x0 + scale * 4 * zp * (h - zp) / h**2], [zp]
    for z in np.linspace(0, h, 11)[1:-1]:
        xs.append(np.array([x0, x0 + scale * 4 * z * (h - z) / h**2]))
        ys.append(np.array([z, z]))
    return xs, ys


def _walls(fig: figure, h: float) -> list:
    """Grey bands for the walls (one glyph of two strips) and dashed lines for the planes v0 = 0 (shown without
    walls): the bands, then the two lines."""
    bands = fig.hstrip(y0=[-10 * h, h], y1=[0.0, 11 * h], fill_color="grey", fill_alpha=0.35, line_alpha=0)
    bands.level = "underlay"
    lines = [Span(location=z, dimension="width", line_color="grey", line_dash="dashed", visible=False) for z in (0, h)]
    for m in lines:
        fig.add_layout(m)
    return [bands, *lines]


def lean(figures: list[figure], shared: tuple | None = None) -> tuple:
    """The same pictures with fewer Bokeh models (each frame's message costs Bokeh time in proportion to the
    page's models): the glyphs of selected and muted points left to BokehJS ("auto": nothing here selects or
    mutes), and one filter, selection policy, label policy, ticker and tick formatter (they hold no state) shared by
    all: ``shared`` (those of an earlier call) or new ones; the ranges not synced back from the page. Returns them."""
    shared = shared or (AllIndices(), UnionRenderers(), AllLabels(), BasicTicker(), BasicTickFormatter())
    every, union, labels, ticker, formatter = shared
    for f in figures:
        # the page's ranges (auto-ranged to the traces, or panned) are its own: not sent back at every frame
        f.x_range.syncable = f.y_range.syncable = False
        for r in f.renderers:
            if isinstance(r, GlyphRenderer):
                r.nonselection_glyph = r.muted_glyph = "auto"
                r.view.filter = every
                r.data_source.selection_policy = union
        for axis in f.axis:
            axis.major_label_policy = labels
            if isinstance(axis, LinearAxis):  # and its grid lines
                axis.ticker, axis.formatter = ticker, formatter
        for grid in f.grid:
            if isinstance(grid.ticker, BasicTicker):
                grid.ticker = ticker
    return shared


def known_planes(N: int, A: float, walls: bool, side_by_side: bool, level: str, planes: tables.Planes) -> dict:
    """The known z_c for the systems shown as horizontal lines: dashed (shipped table), dotted (the paper)."""
    z, colour, dash = [], [], []
    for w in (True, False):
        if walls == w or side_by_side:
            c = SLOT_COLOURS[0 if walls == w else 1]
            for zc, _ in planes.z_c(N, A, w, level):
                z.append(zc), colour.append(c), dash.append("dashed")
            if w:
                for zc, _ in tables.paper_z_c(N, A, True):
                    z.append(zc), colour.append("black"), dash.append("dotted")
    return {"z": z, "colour": colour, "dash": dash}


def branches(rows) -> list[np.ndarray]:
    """Join planes into curves: at each A, the k-th plane from the top belongs to branch k; arrays (n, 2)."""
    by_a: dict[float, list[float]] = {}
    for a, z in zip(rows["A"].to_numpy(float), rows["z_c"].to_numpy(float), strict=True):
        if np.isfinite(z):
            by_a.setdefault(a, []).append(z)
    out = []
    for k in range(max((len(v) for v in by_a.values()), default=0)):
        pts = [(a, sorted(v, reverse=True)[k]) for a, v in sorted(by_a.items()) if len(v) > k]
        if len(pts) >= 2:
            out.append(np.array(pts))
    return out


def table_curves(N: int, level: str, planes: tables.Planes) -> tuple[dict, dict]:
    """The shipped z_c(A) of this N and level: lines (xs, ys, colour, dash) and points (A, z, colour, fill)."""
    lines = {"xs": [], "ys": [], "colour": [], "dash": []}
    pts = {"A": [], "z": [], "colour": [], "fill": [], "marker": []}
    for walls in (True, False):
        rows = planes.rows(N, level, walls)
        if rows is None or len(rows) == 0:
            continue
        colour, dash, marker = TABLE_STYLE[walls]
        ok_rows = rows[rows["status"] == "ok"]
        ok = tables.stable(ok_rows)
        for b in branches(ok):
            lines["xs"].append(b[:, 0]), lines["ys"].append(b[:, 1])
            lines["colour"].append(colour), lines["dash"].append(dash)
        for frame, fill in ((ok, colour), (tables.unstable(ok_rows), "white")):
            pts["A"] += list(frame["A"].to_numpy(float))
            pts["z"] += list(frame["z_c"].to_numpy(float))
            pts["colour"] += [colour] * len(frame)
            pts["fill"] += [fill] * len(frame)
            pts["marker"] += [marker] * len(frame)
        out = rows[rows["status"] == "out"]
        pts["A"] += list(out["A"].to_numpy(float))
        pts["z"] += [0.0] * len(out)
        pts["colour"] += [colour] * len(out)
        pts["fill"] += [colour] * len(out)
        pts["marker"] += ["inverted_triangle"] * len(out)
    return lines, pts


def jeffery_line(N: int, h: float) -> dict:
    """Jeffery's 1/τ(z) for a spheroid of aspect ratio N in this channel."""
    z = np.linspace(0.5, h / 2 - 0.5, 80)
    return {"x": z, "y": jeffery_frequency(poiseuille_shear_rate(z, h), N)}


class Figures:
    """Every plot of one explorer and the sources that feed them (two fibers: slot 0 and its twin, slot 1, whose
    views are made when it is first shown)."""

    def __init__(self, h: float, planes: tables.Planes):
        self.h, self.planes = h, planes
        src = ColumnDataSource
        self.beads = [src({"x": [], "z": []}) for _ in range(2)]
        self.trace = [src({"t": [], "z_m": [], "kappa": []}) for _ in range(2)]
        self.flips = [src({"t": [], "z_f": [], "z_tau": [], "inv_tau": [], "A": []}) for _ in range(2)]
        self.star = [src({"A": [], "z": []}) for _ in range(2)]
        self.zc = src({"z": [], "colour": [], "dash": []})
        self.curves = src({"xs": [], "ys": [], "colour": [], "dash": []})
        self.points = src({"A": [], "z": [], "colour": [], "fill": [], "marker": []})
        self.jeffery = src({"x": [], "y": []})
        self.windows = [(Range1d(-6, 6), Range1d(4, 16)) for _ in range(2)]
        self.shape, self.channel, self.wall_marks = [], [], []
        self.zm = _fig("z_m(t) · dots: flips z_f · lines: known z_c", 430, 190, x_axis_label="t", y_axis_label="z_m")
        self.zm.hspan("z", source=self.zc, line_color="colour", line_dash="dash", line_width=1.5)
        self.kappa = _fig("curvature κ(t)", 430, 150, x_axis_label="t", y_axis_label="κ")
        self.tau = _fig("1/τ against z_f · dashed: Jeffery", 260, 190, x_axis_label="z_f", y_axis_label="1/τ")
        self.tau.line("x", "y", source=self.jeffery, line_color="black", line_dash="dashed", legend_label="Jeffery")
        self.tau.legend.location = "top_right"
        self.tau.legend.background_fill_alpha = 0.6
        self.phase = self._phase()
        self._shared: tuple | None = None  # the models `lean` shares between the plots, made with the first slot
        self._add_slot()

    @property
    def has_twin(self) -> bool:
        """Whether the twin's (slot 1) views and traces exist: made the first time it is shown (`add_twin`)."""
        return len(self.shape) == 2

    def add_twin(self) -> bool:
        """Make the twin's views and traces, once (a page that never shows it does not carry their models);
        return whether they are new."""
        if self.has_twin:
            return False
        self._add_slot()
        return True

    def _add_slot(self) -> None:
        """The next slot's fiber views (shape, channel) and its lines and dots in the shared plots."""
        s, h = len(self.shape), self.h
        colour = SLOT_COLOURS[s]
        xr, zr = self.windows[s]
        title = "fiber shape (to scale)" if s == 0 else "its twin, other system"
        f = _fig(title, 240, 240, False, x_range=xr, y_range=zr, x_axis_label="x − x̄", y_axis_label="z")
        f.circle("x", "z", radius=0.5, source=self.beads[s], color=colour, alpha=0.75, line_color="black")
        g = _fig("in the channel", 190, 240, False, x_range=Range1d(-0.55 * h, 0.55 * h), y_range=Range1d(-2, h + 2))
        g.line("x", "z", source=self.beads[s], color=colour, line_width=4)
        g.multi_line(*flow_profile(h), line_color="#aaaaaa", level="underlay")
        g.center = [m for m in g.center if not isinstance(m, Grid)]  # the walls and the profile are its grid
        self.shape.append(f)
        self.channel.append(g)
        self.wall_marks.append(_walls(f, h) + _walls(g, h))
        self.zm.line("t", "z_m", source=self.trace[s], color=colour)
        self.zm.scatter("t", "z_f", source=self.flips[s], color=colour, size=6, line_color="black")
        self.kappa.line("t", "kappa", source=self.trace[s], color=colour)
        self.tau.scatter("z_tau", "inv_tau", source=self.flips[s], color=colour, size=6, line_color="black")
        self.phase.scatter("A", "z_f", source=self.flips[s], color=colour, size=4, alpha=0.8)
        self.phase.scatter("A", "z", source=self.star[s], color=colour, size=16, marker="star", line_color="black")
        self._shared = lean([f, g, self.zm, self.kappa, self.tau, self.phase], self._shared)

    def _phase(self) -> figure:
        """The Γ diagram's background: mode regions and boundaries, the paper's points, the shipped curves."""
        h2 = self.h / 2
        f = _fig("Γ diagram: A against z · ★ the fiber, dots: its z_f", 360, 250, x_axis_type="log",
                 x_range=Range1d(0.01, 5.0), y_range=Range1d(0, h2), x_axis_label="A", y_axis_label="z")  # fmt: skip
        a = np.geomspace(0.01, 5.0, 120)
        c0 = np.clip(h2 - self.planes.gamma0 * a, 0, h2)
        c1 = np.clip(h2 - self.planes.gamma1 * a, 0, h2)
        bands = [(c0, np.full_like(a, h2)), (c1, c0), (0 * a, c1)]  # the three modes' regions, one polygon each
        f.patches([np.r_[a, a[::-1]] for _ in bands], [np.r_[lo, hi[::-1]] for lo, hi in bands],
                  fill_color=list(MODE_COLOURS), fill_alpha=0.9, line_alpha=0, level="underlay")  # fmt: skip
        f.multi_line([a, a], [c0, c1], line_color="grey", line_dash=["dashed", "dotted"])  # the Γ0 and Γ1 lines
        pts = paper_points_n10()
        pa, pz = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
        pe = np.array([p[2] or 0.0 for p in pts])
        f.segment(pa, pz - pe, pa, pz + pe, line_color="black")
        f.scatter(pa, pz, marker="square", size=7, line_color="black", fill_color="white")
        f.text(x=[1.2, 0.03, 0.012], y=[h2 - 3, h2 - 9, 2], text=["mode 1", "mode 2", "mode 3"], text_font_size="9pt",
               text_color="#555555")  # fmt: skip
        f.multi_line("xs", "ys", source=self.curves, line_color="colour", line_dash="dash", line_width=1.5)
        f.scatter("A", "z", source=self.points, marker="marker", size=6, line_color="colour", fill_color="fill")
        return f

    def set_model(self, N: int, A: float, walls: bool, side_by_side: bool, level: str) -> None:
        """Redraw what depends on the model: walls, known planes, shipped curves, Jeffery's line."""
        for s in range(len(self.wall_marks)):
            w = walls ^ bool(s)
            for m, on in zip(self.wall_marks[s], (w, not w, not w) * 2, strict=True):
                if m.visible != on:
                    m.visible = on
        zc = known_planes(N, A, walls, side_by_side, level, self.planes)
        if zc != self.zc.data:
            self.zc.data = zc
        key = (N, level)
        if getattr(self, "_curves_key", None) != key:
            self._curves_key = key
            self.curves.data, self.points.data = table_curves(N, level, self.planes)
            self.jeffery.data = jeffery_line(N, self.h)

    def clear(self, slot: int) -> None:
        """Empty the traces and flips of ``slot`` (its fiber restarted)."""
        self.trace[slot].data = {"t": [], "z_m": [], "kappa": []}
        self.flips[slot].data = {"t": [], "z_f": [], "z_tau": [], "inv_tau": [], "A": []}
        self.star[slot].data = {"A": [], "z": []}

    def show_beads(self, slot: int, pos: np.ndarray | None) -> None:
        """The fiber of ``slot`` at ``pos`` (N, 3), x about its mean; the shape's window follows it."""
        if pos is None:
            self.beads[slot].data = {"x": [], "z": []}
            return
        x, z = pos[:, 0] - pos[:, 0].mean(), pos[:, 2]
        self.beads[slot].data = {"x": x.tolist(), "z": z.tolist()}  # lists: inline in the frame's message
        xr, zr = self.windows[slot]
        half = 0.5 * (len(x) - 1) * 1.01 + 1.5  # holds the straight fiber in any orientation
        lo, hi = float(z.min()), float(z.max())
        if xr.end != half or lo < zr.start + 0.5 or hi > zr.end - 0.5:  # moves only near the window's edge
            zc = round(lo + hi) / 2.0
            xr.update(start=-half, end=half)
            zr.update(start=zc - half, end=zc + half)
