"""The design drawn with HoloViews (imported here only: holoviews is an optional dependency)."""

from __future__ import annotations

import numpy as np

COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def design_plot(design):
    """Channel to scale (z in µm, both walls) with each plane and its band, beside z_m(t) in µm against s."""
    try:
        import holoviews as hv
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("Design.plot() needs holoviews: pip install holoviews") from exc

    H = design.channel.width * 1e6
    walls = hv.HLine(0).opts(color="black", line_width=3) * hv.HLine(H).opts(color="black", line_width=3)
    channel = hv.Rectangles([(0, 0, 1, H)]).opts(fill_color="#eef5fb", line_color="black")
    overlays = [channel, walls]
    curves = []
    for i, pop in enumerate(design.populations):
        color = COLORS[i % len(COLORS)]
        for pl in pop.planes:
            band = max(pl.error_um, 0.0) if np.isfinite(pl.error_um) else 0.0
            for z in {pl.z_c_um, H - pl.z_c_um}:
                overlays.append(hv.HSpan(z - band, z + band).opts(color=color, alpha=0.3))
                overlays.append(hv.HLine(z, label=pop.name).opts(color=color, line_width=2))
        m = pop.migration
        if m is not None:
            for k in range(len(m.inlets_um)):
                curves.append(
                    hv.Curve((m.t_s, m.z_um[k]), "t (s)", "z_m (µm)", label=pop.name if k == 0 else "").opts(
                        color=color
                    )
                )
            for pl in pop.planes:
                curves.append(hv.HLine(pl.z_c_um).opts(color=color, line_dash="dashed"))
    left = hv.Overlay(overlays).opts(
        hv.opts.Overlay(title="channel (to scale in z)", xlim=(0, 1), ylim=(-0.02 * H, 1.02 * H), width=260,
                        height=420, xaxis=None, ylabel="z (µm from the wall)", show_legend=True),
    )  # fmt: skip
    if not curves:
        return left
    right = hv.Overlay(curves).opts(
        hv.opts.Overlay(title="migration z_m(t)", width=520, height=420, ylim=(0, H / 2 * 1.05), show_legend=True)
    )
    return (left + right).cols(2)
