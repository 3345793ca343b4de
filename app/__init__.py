"""The fibersim Panel app: ``panel serve app/app.py``; in Jupyter ``from fibersim_app import embed; embed()``."""

from .explorer import Explorer, warm_up

__all__ = ["Explorer", "NotebookExplorer", "embed", "warm_up"]


#: the kinds of Bokeh events that change a ColumnDataSource's data
_DATA_EVENTS = ("ModelChanged", "ColumnsStreamed", "ColumnsPatched")


class NotebookExplorer(Explorer):
    """The explorer in a notebook cell: each frame is pushed through the cell's comm as it is drawn, and the page's
    echo of the frames is not applied again.

    In a notebook Panel sends the changes of plain Bokeh models (the explorer's figures and their sources) only
    with the next change of a Panel object or when told (``pn.io.push_notebook``); a frame of the periodic callback
    changes only Bokeh models, so without the push the page would get a frame only when the readout changes
    (every sixth). The page sends every change it applied back to the kernel, the frames included; applying
    those again cost the kernel about 0.2 s a message (it looks the source up in the whole document), which held
    up the frames. The page never changes the figures' data itself (it has no editing tools), so those echoes
    are dropped; every other event from the page (buttons, sliders, zoom) is applied as before. In a served app
    none of this is needed: the frames go out by themselves and Bokeh's server ignores its own changes.
    """

    def tick(self) -> bool:
        import panel as pn

        moved = super().tick()
        if self._view is not None:
            pn.io.push_notebook(self._view)
        return moved

    def panel(self):
        built = self._view is not None
        view = super().panel()
        if not built:
            _drop_data_echoes(view, self._source_ids())
        return view

    def _source_ids(self) -> set[str]:
        from bokeh.models import ColumnDataSource

        f = self.figures
        figures = [*f.shape, *f.channel, f.zm, f.kappa, f.phase, f.tau]
        return {m.id for fig in figures for m in fig.select({"type": ColumnDataSource})}


def _drop_data_echoes(view, source_ids: set[str]) -> None:
    """Let ``view`` (displayed in a notebook) skip the page's data changes of the sources ``source_ids``.

    Panel hands each message from the page to the displayed object's ``_on_msg``; it is looked up when the
    object is displayed, so this is set on the view before that."""
    handle = view._on_msg

    def on_msg(ref, manager, msg):
        content = msg.get("content") if isinstance(msg, dict) else None
        events = content.get("events") if isinstance(content, dict) else None
        if isinstance(events, list) and events:
            kept = [e for e in events if not _is_data_echo(e, source_ids)]
            if not kept:
                return None
            content["events"] = kept
        return handle(ref, manager, msg)

    view._on_msg = on_msg


def _is_data_echo(event, source_ids: set[str]) -> bool:
    if not isinstance(event, dict) or event.get("kind") not in _DATA_EVENTS:
        return False
    if event.get("kind") == "ModelChanged" and event.get("attr") != "data":
        return False
    model = event.get("model")
    return isinstance(model, dict) and model.get("id") in source_ids


def embed(**params) -> NotebookExplorer:
    """The explorer for a notebook cell (a `NotebookExplorer`), Panel's and Bokeh's JavaScript inlined: it works
    without internet.

    With HoloViews in the same notebook, load it inline too (``hv.extension("bokeh", inline=True)``, as notebook
    05 does): after ``hv.extension("bokeh")`` the JavaScript comes from the CDN, and Panel does not load it again.
    """
    import panel as pn

    pn.extension(inline=True)
    return NotebookExplorer(**params)
