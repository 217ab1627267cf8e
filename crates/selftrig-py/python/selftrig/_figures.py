"""The figures of a run drawn with matplotlib, from the plain data the native module gives
(the same figures, series for series, as ``selftrig run --figures`` draws as SVG and PNG)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Dict, List

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: Pixels per inch of the figures' nominal sizes (those of the command line's SVG files).
DPI = 100


def _matplotlib_figure() -> Any:
    """``matplotlib.figure.Figure``, or an ``ImportError`` that says how to get it."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise ImportError(
            "Results.plot needs matplotlib, which is not installed: pip install matplotlib "
            "(or the package's `plot` extra)"
        ) from None
    return Figure


def _panel(ax: "Axes", chart: Dict[str, Any]) -> None:
    """Draws one chart of the figure data on ``ax``."""
    ax.set_title(chart["title"])
    for what, axis in (("x", chart["x"]), ("y", chart["y"])):
        getattr(ax, f"set_{what}label")(axis["label"])
        getattr(ax, f"set_{what}scale")(axis["scale"])
        if axis["range"] is not None:
            getattr(ax, f"set_{what}lim")(*axis["range"])
    for s in chart["series"]:
        if s["style"] == "steps":
            ax.step(s["x"], s["y"], where="post", label=s["label"])
        elif s["style"] == "points":
            ax.plot(s["x"], s["y"], marker="o", linestyle="none", label=s["label"])
        else:
            ax.plot(s["x"], s["y"], label=s["label"])
    if chart["series"]:
        ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)


def draw(data: Dict[str, Any]) -> "Figure":
    """One figure of the native module's figure data as a ``matplotlib.figure.Figure`` (not
    registered with pyplot: it is shown when it is a notebook cell's value, or saved with
    ``savefig``)."""
    figure_class = _matplotlib_figure()
    panels: List[Dict[str, Any]] = data["panels"]
    columns = max(1, int(data["columns"]))
    rows = max(1, math.ceil(len(panels) / columns))
    width = columns * max((p["width"] for p in panels), default=640) / DPI
    height = sum(p["height"] for p in panels[::columns]) / DPI + (0.34 if data["title"] else 0.0)
    fig: "Figure" = figure_class(figsize=(width, height), dpi=DPI, layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False)
    for i, ax in enumerate(axes.flat):
        if i < len(panels):
            _panel(ax, panels[i])
        else:
            ax.set_visible(False)
    if data["title"]:
        fig.suptitle(data["title"])
    return fig
