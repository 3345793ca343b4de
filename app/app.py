"""The fibersim app, one per browser session: ``panel serve app/app.py``: the explorer and the sorting designer (tabs).

The URL carries the explorer's parameters (``/app?N=20&A=0.05&z0=8``), so a view can be shared; a value the
explorer refuses is named, with its allowed range, above the readout.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # a source checkout: `app` beside `fibersim`

import panel as pn  # noqa: E402

from app.designer import Designer  # noqa: E402
from app.explorer import URL_PARAMETERS, Explorer, warm_up  # noqa: E402
from app.runner import precompile_in_background  # noqa: E402

pn.extension()
warm_up()  # numba's kernels, once per server process, so the first frame is quick
precompile_in_background()  # the other hydrodynamic levels, in a process of their own (first use only)
explorer = Explorer()
explorer.apply_url(pn.state.session_args)
explorer.watch_page(pn.state.curdoc)  # a closed tab stops computing within seconds
explorer.param.watch(lambda *es: pn.state.location.update_query(**{e.name: e.new for e in es}), list(URL_PARAMETERS))
pn.Column(
    pn.pane.Markdown("## fibersim · flexible fibers in Poiseuille flow between two walls", margin=(0, 10)),
    # dynamic: a tab's models are made when it is shown, so the explorer's frames travel in a smaller document
    pn.Tabs(("explorer", explorer), ("sorting designer", Designer()), dynamic=True, sizing_mode="stretch_width"),
).servable(title="fibersim explorer")
