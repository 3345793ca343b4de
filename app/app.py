"""The fibersim app, one per browser session: ``panel serve app/app.py``: the explorer and the sorting designer (tabs).

The URL carries the explorer's parameters (``/app?N=20&A=0.05&z0=8``), so a view can be shared.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the repository root, for `import app`

import panel as pn  # noqa: E402

from app.designer import Designer  # noqa: E402
from app.explorer import URL_PARAMETERS, Explorer, warm_up  # noqa: E402
from app.runner import precompile_in_background  # noqa: E402

pn.extension()
# hand the interpreter lock between the event loop and the simulation threads every 2 ms (not 5):
# a frame's computing starts sooner after the tick that asks for it
sys.setswitchinterval(0.002)
warm_up()  # numba's kernels, once per server process, so the first frame is quick
precompile_in_background()  # the other hydrodynamic levels, in a process of their own (first use only)
explorer = Explorer()
pn.state.location.sync(explorer, {name: name for name in URL_PARAMETERS})
pn.Column(
    pn.pane.Markdown("## fibersim · flexible fibers in Poiseuille flow between two walls", margin=(0, 10)),
    pn.Tabs(("explorer", explorer.panel()), ("sorting designer", Designer()), sizing_mode="stretch_width"),
).servable(title="fibersim explorer")
