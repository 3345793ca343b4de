"""The fibersim Panel app: ``panel serve app/app.py``; in Jupyter ``from fibersim_app import embed; embed()``."""

from pathlib import Path

from .explorer import Explorer, warm_up

__all__ = ["Explorer", "NotebookExplorer", "embed", "inline_stylesheets", "warm_up"]


class NotebookExplorer(Explorer):
    """The explorer in a notebook cell.

    `embed` displays it through jupyter_bokeh's ipywidget (``pn.extension(comms="ipywidgets")``): every change of
    the document, each frame of the figures included, goes to the page as it is made. The page sends the changes
    it applied back too, but jupyter_bokeh holds them while the kernel is busy and merges those of the same
    property into one message (Panel's ipywidget turns ``combine_events`` on): at N = 10 about 4-5 small messages
    a second come back, and the page gets 19-22 frames/s. With Panel's own notebook comm (the default, and
    `embed`'s fallback without jupyter_bokeh) the changes of plain Bokeh models (the figures and their sources)
    go out only with the next change of a Panel object or when pushed, so each frame is pushed here
    (``pn.io.push_notebook``, which does nothing through the ipywidget); but that comm sends every change back,
    each applied again at about 0.2 s: about 4.5 frames/s. In a served app none of this is needed.
    """

    def tick(self) -> bool:
        import panel as pn

        moved = super().tick()
        if self._view is not None:
            pn.io.push_notebook(self._view)
        return moved

    def _repr_mimebundle_(self, include=None, exclude=None):
        """Jupyter's display: through jupyter_bokeh's widget with Panel's stylesheets inlined (offline, Panel's
        own ipywidget display links them from its CDN); else Panel's display."""
        import panel as pn

        if pn.config.comms != "ipywidgets":
            return self.panel()._repr_mimebundle_(include, exclude)
        from bokeh.document import Document
        from jupyter_bokeh.widgets import BokehModel

        model = self.panel().get_root(Document())
        inline_stylesheets(model)
        widget = BokehModel(model, combine_events=True)
        return widget._repr_mimebundle_(include=include, exclude=exclude)


def inline_stylesheets(model) -> int:
    """Replace the stylesheets that Bokeh ``model`` and its children link from Panel's CDN by the same files from the
    installed Panel, inlined (one shared InlineStyleSheet per file: the page gets each file once); return how many
    models changed."""
    from bokeh.models import InlineStyleSheet, UIElement

    inlined: dict[Path, InlineStyleSheet] = {}
    n = 0
    for m in model.select({"type": UIElement}):
        sheets, changed = list(m.stylesheets), False
        for i, sheet in enumerate(sheets):
            if (path := _installed_file(sheet)) is not None:
                if path not in inlined:
                    inlined[path] = InlineStyleSheet(css=path.read_text(encoding="utf-8"))
                sheets[i], changed = inlined[path], True
        if changed:
            m.stylesheets = sheets
            n += 1
    return n


def embed(**params) -> NotebookExplorer:
    """The explorer for a notebook cell (a `NotebookExplorer`), Panel's and Bokeh's JavaScript inlined: it works
    without internet.

    Loads Panel with ``comms="ipywidgets"`` (needs jupyter_bokeh, pinned in environment.txt): from then on Panel
    objects and live HoloViews plots displayed in this kernel render as jupyter_bokeh ipywidgets (static
    HoloViews plots are embedded as before). Without jupyter_bokeh it warns and keeps Panel's default comm, which
    delivers about a quarter of the frames.

    With HoloViews in the same notebook, load it inline too (``hv.extension("bokeh", inline=True)``, as notebook
    05 does): after ``hv.extension("bokeh")`` the JavaScript comes from the CDN, and Panel does not load it again.
    """
    import importlib.util
    import warnings

    import panel as pn

    if importlib.util.find_spec("jupyter_bokeh") is not None:
        pn.extension(inline=True, comms="ipywidgets")
    else:
        warnings.warn(
            "jupyter_bokeh is not installed: the explorer uses Panel's default notebook comm and plays at about "
            "5 frames/s (pip install jupyter_bokeh for about 20)",
            stacklevel=2,
        )
        pn.extension(inline=True)
    return NotebookExplorer(**params)


def _installed_file(sheet) -> Path | None:
    """The installed Panel's file that stylesheet ``sheet`` links from Panel's CDN; None for any other stylesheet."""
    from bokeh.models import ImportedStyleSheet
    from panel.io.resources import CDN_DIST, DIST_DIR

    if not (isinstance(sheet, ImportedStyleSheet) and sheet.url.startswith(CDN_DIST)):
        return None
    path = DIST_DIR / sheet.url[len(CDN_DIST) :].split("?")[0]
    return path if path.is_file() else None
