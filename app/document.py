"""The explorer's dealings with the Bokeh document that shows it: whether stream updates reach the page, how
many callbacks wait on its event loop, and one frame's updates as one batch (no physics, no widgets)."""

from __future__ import annotations

from contextlib import contextmanager

import panel as pn
from bokeh.server.callbacks import PeriodicCallback as BokehPeriodicCallback


def page_ready(doc) -> bool:
    """Whether stream updates reach the page now: always, except in a served session whose client has
    not (yet) sent Panel's page-loaded event — until then HoloViews defers every refresh to a next-tick
    callback that re-schedules itself (forever, for a client that is not a browser)."""
    if doc is None or doc.session_context is None or getattr(doc.session_context, "session", None) is None:
        return True
    return bool(pn.state._connected.get(doc))


def backlog(doc) -> int:
    """Callbacks waiting on the served document's event loop (deferred HoloViews refreshes, mostly).

    HoloViews defers a refresh to a next-tick callback when the document is not ready for
    direct updates (a client that has not finished loading the page, or that is not a browser);
    drawing on top of those would pile them up faster than they run.
    """
    if doc is None or doc.session_context is None:
        return 0
    return sum(1 for cb in doc.session_callbacks if not isinstance(cb, BokehPeriodicCallback))


class FrameBatch:
    """One frame's stream updates as one batch: a single websocket message, and no model-graph recompute.

    Every HoloViews refresh runs inside ``doc.models.freeze()``, and Bokeh recomputes the whole
    document's model graph (about 60 ms of CPU for this page's ~670 models) whenever the outermost
    freeze ends. A frame only changes data and ranges of existing models, so while playing we
    hold the freeze count up and drop it again without that recompute; any full draw (pausing,
    resetting) goes through the normal path and recomputes once. A plot hook that adds models during a
    frame calls `models_added`, and that frame recomputes once.
    """

    def __init__(self) -> None:
        self._added = False

    def models_added(self) -> None:
        """Called by a plot hook that added Bokeh models during a frame."""
        self._added = True

    @contextmanager
    def __call__(self, doc, skip_recompute: bool):
        models = getattr(doc, "models", None) if doc is not None else None
        if models is None:
            yield
            return
        served = doc.session_context is not None
        if skip_recompute:
            models._push_freeze()
        try:
            if served:
                with pn.io.hold(doc, policy="combine"):
                    yield
            else:
                yield
        finally:
            if skip_recompute and not self._added:
                models._freeze_count -= 1  # deliberately without Bokeh's _pop_freeze() recompute
            elif skip_recompute:
                self._added = False
                models._pop_freeze()  # a hook added models (new shipped curves): recompute once
