"""The fibersim Panel app: ``panel serve app/app.py``; in Jupyter ``from fibersim_app import embed; embed()``."""

from .explorer import Explorer, warm_up

__all__ = ["Explorer", "embed", "warm_up"]


def embed(**params) -> Explorer:
    """The explorer for a notebook cell, Panel's and Bokeh's JavaScript inlined (it works without internet)."""
    import panel as pn

    pn.extension(inline=True)
    return Explorer(**params)
