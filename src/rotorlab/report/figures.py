"""Figures for the report: legends kept off the data, axis-label checks, plotly builders.

``legends_outside`` moves a matplotlib legend that covers data (lines, markers, filled areas,
images) to the right of its axes; ``unlabelled_axes`` names the axes of a matplotlib or plotly
figure without an axis label; ``line_figure`` and ``heatmap_figure`` build interactive plotly
figures with labelled axes (units in the label) and the legend outside the plotting area, for
the explore-type figures (lobes, Campbell, Bode, spectrograms, regime maps, time responses).

Examples
--------
>>> import numpy as np
>>> fig = line_figure(np.arange(3.0), {"open loop": [1, 2, 3]}, xlabel="speed (rpm)",
...                   ylabel="depth (mm)")
>>> unlabelled_axes(fig)
[]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np


def is_plotly(fig) -> bool:
    """Whether ``fig`` is a plotly figure (``plotly.graph_objects.Figure`` or alike)."""
    return type(fig).__module__.startswith("plotly") and hasattr(fig, "to_plotly_json")


def _covers_data(ax, bbox, renderer) -> bool:
    """Whether the display-space box ``bbox`` overlaps anything drawn in ``ax``."""
    from matplotlib.collections import PathCollection, QuadMesh

    if ax.images:
        return True
    for line in ax.lines:
        if not line.get_visible() or len(line.get_xydata()) == 0:
            continue
        path = line.get_transform().transform_path(line.get_path())
        if path.intersects_bbox(bbox, filled=False):
            return True
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if isinstance(coll, QuadMesh):
            return True
        if isinstance(coll, PathCollection):
            offsets = coll.get_offset_transform().transform(coll.get_offsets())
            if len(offsets) and np.any((offsets[:, 0] >= bbox.x0) & (offsets[:, 0] <= bbox.x1)
                                       & (offsets[:, 1] >= bbox.y0) & (offsets[:, 1] <= bbox.y1)):
                return True
            continue
        transform = coll.get_transform()
        for path in coll.get_paths():
            if transform.transform_path(path).intersects_bbox(bbox, filled=True):
                return True
    return False


_IN_AXES = ("upper right", "upper left", "lower left", "lower right", "center right",
            "center left", "upper center", "lower center")


def legends_outside(fig) -> int:
    """Move legends that cover data: to a free corner of the axes, else to their right.

    A legend is moved to the first standard location inside its axes where it covers no
    line, marker, filled area or image; failing that, legends of the rightmost column go
    outside the axes on the right (those of other columns stay: the next panel is there).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure; changed in place.

    Returns
    -------
    int
        The number of legends moved.
    """
    moved = 0
    try:
        renderer = fig.canvas.get_renderer()
    except AttributeError:  # a backend without a renderer: leave the figure alone
        return 0
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or not leg.get_visible():
            continue
        if not _covers_data(ax, leg.get_window_extent(renderer), renderer):
            continue
        original = leg._loc
        for loc in _IN_AXES:
            leg.set_loc(loc)
            if not _covers_data(ax, leg.get_window_extent(renderer), renderer):
                moved += 1
                break
        else:
            spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
            if spec is None or spec.is_last_col():
                leg.set_loc("upper left")
                leg.set_bbox_to_anchor((1.02, 1.0), transform=ax.transAxes)
                moved += 1
            else:
                leg._loc = original
    return moved


def unlabelled_axes(fig) -> list[str]:
    """Name the axes of a figure that show data without an axis label.

    A matplotlib x axis whose tick labels are hidden (shared axes of stacked panels) needs no
    label; colorbars are checked for their label too.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or plotly figure
        The figure.

    Returns
    -------
    list of str
        ``"axes 2: y"``-style descriptions; empty when every axis is labelled.
    """
    missing: list[str] = []
    if is_plotly(fig):
        layout = fig.to_plotly_json().get("layout", {})
        used = {(t.get("xaxis", "x"), t.get("yaxis", "y")) for t in fig.to_plotly_json()["data"]
                if t.get("type", "scatter") not in ("pie", "table")}
        for xa, ya in sorted(used):
            for name in (xa, ya):
                key = name[0] + "axis" + name[1:]
                title = (layout.get(key, {}).get("title") or {})
                text = title.get("text") if isinstance(title, dict) else title
                if not text:
                    missing.append(f"{name}")
        return sorted(set(missing))
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        if not (ax.lines or ax.collections or ax.images or ax.patches):
            continue
        x_ticks = any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
        y_ticks = any(t.get_visible() and t.get_text() for t in ax.get_yticklabels())
        if x_ticks and not ax.get_xlabel():
            missing.append(f"axes {i}: x")
        if y_ticks and not ax.get_ylabel():
            missing.append(f"axes {i}: y")
    return missing


def _layout(fig, title: str, xlabel: str, ylabel: str, log_x: bool, log_y: bool):
    fig.update_layout(
        template="plotly_white", title={"text": title, "x": 0.0, "xanchor": "left"},
        legend={"x": 1.02, "xanchor": "left", "y": 1.0, "yanchor": "top"},
        margin={"l": 70, "r": 20, "t": 50 if title else 20, "b": 60}, hovermode="closest")
    fig.update_xaxes(title_text=xlabel, type="log" if log_x else None, showline=True,
                     mirror=True, linecolor="#444")
    fig.update_yaxes(title_text=ylabel, type="log" if log_y else None, showline=True,
                     mirror=True, linecolor="#444")
    return fig


def line_figure(x, series: Mapping[str, Sequence[float]], *, xlabel: str, ylabel: str,
                title: str = "", log_x: bool = False, log_y: bool = False,
                mode: str = "lines"):
    """An interactive line plot (zoom, hover, toggle series in the legend).

    Parameters
    ----------
    x : array_like of shape (n,) or Mapping[str, array_like]
        The abscissa (in the unit of ``xlabel``), shared by every series, or one per series.
    series : Mapping[str, array_like of shape (n,)]
        Legend label -> ordinate values (in the unit of ``ylabel``); NaN breaks a line.
    xlabel, ylabel : str
        Axis labels with their unit, e.g. ``"spindle speed (rpm)"``.
    title : str, optional
        Figure title.
    log_x, log_y : bool, optional
        Logarithmic axes.
    mode : str, optional
        ``"lines"``, ``"markers"`` or ``"lines+markers"``.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    fig = go.Figure()
    for name, y in series.items():
        xs = x[name] if isinstance(x, Mapping) else x
        fig.add_trace(go.Scatter(x=np.asarray(xs, float), y=np.asarray(y, float), name=name,
                                 mode=mode))
    return _layout(fig, title, xlabel, ylabel, log_x, log_y)


def heatmap_figure(x, y, z, *, xlabel: str, ylabel: str, zlabel: str, title: str = "",
                   log_y: bool = False, colorscale: str = "Viridis"):
    """An interactive heat map (spectrogram, regime map) with a labelled colour bar.

    Parameters
    ----------
    x : array_like of shape (nx,)
        Column coordinates (unit of ``xlabel``), e.g. time (s).
    y : array_like of shape (ny,)
        Row coordinates (unit of ``ylabel``), e.g. frequency (Hz).
    z : array_like of shape (ny, nx)
        Values (unit of ``zlabel``), e.g. amplitude (dB re 1 m).
    xlabel, ylabel, zlabel : str
        Labels with units.
    title : str, optional
        Figure title.
    log_y : bool, optional
        Logarithmic row axis.
    colorscale : str, optional
        A plotly colour scale name.

    Returns
    -------
    plotly.graph_objects.Figure
    """
    import plotly.graph_objects as go

    z = np.asarray(z, float)
    fig = go.Figure(go.Heatmap(x=np.asarray(x, float), y=np.asarray(y, float), z=z,
                               colorscale=colorscale, colorbar={"title": {"text": zlabel}}))
    return _layout(fig, title, xlabel, ylabel, False, log_y)
