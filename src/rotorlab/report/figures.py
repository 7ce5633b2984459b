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
    if fig.get_layout_engine() is not None:
        fig.draw_without_rendering()  # constrained/tight layout: final axes positions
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
        x_ticks = ax.xaxis.get_visible() and any(t.get_visible() and t.get_text()
                                                 for t in ax.get_xticklabels())
        y_ticks = ax.yaxis.get_visible() and any(t.get_visible() and t.get_text()
                                                 for t in ax.get_yticklabels())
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


_DASH = {"-": "solid", "--": "dash", ":": "dot", "-.": "dashdot"}
MAX_LINE_POINTS = 4000  # per line in an interactive copy (page size)
MAX_HEATMAP_CELLS = 25_000  # per heat map in an interactive copy


def _thin_line(x, y, limit: int = MAX_LINE_POINTS):
    """At most ``limit`` points of a long line, keeping each bucket's minimum and maximum.

    The envelope of a time response (peaks, beats) survives; a short line is returned as is.
    """
    n = len(x)
    if n <= limit or len(y) != n:
        return x, y
    buckets = max(1, limit // 2)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    keep = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        if b <= a:
            continue
        seg = y[a:b]
        if not np.isfinite(seg).any():
            keep.append(a)
            continue
        i, j = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        keep.extend(sorted({i, j}))
    keep = np.asarray(keep, dtype=int)
    return x[keep], y[keep]


def _thin_grid(xc, yc, z, limit: int = MAX_HEATMAP_CELLS):
    """A heat map reduced to at most about ``limit`` cells by block means (``z`` is ny x nx)."""
    ny, nx = z.shape
    if ny * nx <= limit:
        return xc, yc, z
    step = int(np.ceil(np.sqrt(ny * nx / limit)))
    sy, sx = (step if ny > 1 else 1), (step if nx > 1 else 1)
    my, mx = ny // sy * sy, nx // sx * sx
    if my == 0 or mx == 0:
        return xc, yc, z
    zb = np.nanmean(z[:my, :mx].reshape(my // sy, sy, mx // sx, sx), axis=(1, 3))
    xb = np.asarray(xc[:mx], dtype=float).reshape(-1, sx).mean(axis=1)
    yb = np.asarray(yc[:my], dtype=float).reshape(-1, sy).mean(axis=1)
    return xb, yb, zb


def _from_fraction(frac, lim, scale: str):
    """Data coordinates of axes fractions along an axis with limits ``lim`` (linear or log)."""
    lo, hi = lim
    if scale == "log":
        if min(lo, hi) <= 0:
            return np.full_like(frac, np.nan)
        return 10.0 ** (np.log10(lo) + frac * (np.log10(hi) - np.log10(lo)))
    return lo + frac * (hi - lo)


def _is_colorbar(ax) -> bool:
    return ax.get_label() == "<colorbar>" or hasattr(ax, "_colorbar")


def _axes_traces(ax, go):
    """plotly traces of one matplotlib axes, or ``None`` when it holds something else."""
    from matplotlib.collections import PathCollection, PolyCollection, QuadMesh
    from matplotlib.colors import to_hex

    if ax.patches or ax.artists or ax.tables:
        return None
    traces = []
    for line in ax.lines:
        if not line.get_visible():
            continue
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        transform = line.get_transform()
        if transform != ax.transData:
            scaled = {"x": ax.get_xscale(), "y": ax.get_yscale()}
            if transform == ax.get_yaxis_transform() and scaled["x"] in ("linear", "log"):
                x = _from_fraction(x, ax.get_xlim(), scaled["x"])  # axhline: x in axes fractions
            elif transform == ax.get_xaxis_transform() and scaled["y"] in ("linear", "log"):
                y = _from_fraction(y, ax.get_ylim(), scaled["y"])  # axvline: y in axes fractions
            else:
                return None
            if not np.all(np.isfinite(x)) or not np.all(np.isfinite(y)):
                return None
        x, y = (v.astype(np.float32) for v in _thin_line(x, y))  # 7 digits: plenty on screen
        style, marker = line.get_linestyle(), line.get_marker()
        has_marker = marker not in (None, "None", "", " ", "none")
        mode = "+".join(m for m, on in (("lines", style in _DASH), ("markers", has_marker)) if on)
        if not mode:
            continue
        label = str(line.get_label())
        traces.append(go.Scatter(
            x=x, y=y, mode=mode, name=label, showlegend=not label.startswith("_"),
            line={"color": to_hex(line.get_color()), "dash": _DASH.get(style, "solid"),
                  "width": max(1.0, float(line.get_linewidth()))},
            marker={"color": to_hex(line.get_markerfacecolor(), keep_alpha=False)
                    if has_marker and line.get_markerfacecolor() not in ("none", "None")
                    else to_hex(line.get_color())}))
    for coll in ax.collections:
        if not coll.get_visible():
            continue
        if isinstance(coll, QuadMesh):
            coords = coll.get_coordinates()
            z = np.asarray(coll.get_array(), dtype=float).reshape(coords.shape[0] - 1,
                                                                   coords.shape[1] - 1)
            xc = 0.5 * (coords[0, 1:, 0] + coords[0, :-1, 0])
            yc = 0.5 * (coords[1:, 0, 1] + coords[:-1, 0, 1])
            xc, yc, z = _thin_grid(xc, yc, z)
            z = z.astype(np.float32)
            traces.append(go.Heatmap(x=xc, y=yc, z=z, colorscale="Viridis",
                                     zmin=coll.norm.vmin, zmax=coll.norm.vmax))
        elif isinstance(coll, PolyCollection) and coll.get_transform() == ax.transData:
            for path in coll.get_paths():  # fill_between: one closed outline per region
                xy = path.vertices
                face = coll.get_facecolor()
                color = to_hex(face[0], keep_alpha=False) if len(face) else "#888888"
                alpha = float(face[0][3]) if len(face) else 0.3
                label = str(coll.get_label())
                traces.append(go.Scatter(x=xy[:, 0], y=xy[:, 1], fill="toself", mode="lines",
                                         line={"width": 0}, fillcolor=color, opacity=alpha,
                                         name=label, showlegend=not label.startswith("_")))
        elif isinstance(coll, PathCollection):
            xy = np.asarray(coll.get_offsets(), dtype=float)
            label = str(coll.get_label())
            traces.append(go.Scatter(x=xy[:, 0], y=xy[:, 1], mode="markers", name=label,
                                     showlegend=not label.startswith("_")))
        else:
            return None  # filled areas, line collections: keep the static figure
    for img in ax.images:
        x0, x1, y0, y1 = img.get_extent()
        z = np.asarray(img.get_array(), dtype=float)
        if z.ndim != 2:
            return None
        ny, nx = z.shape
        xs = x0 + (np.arange(nx) + 0.5) * (x1 - x0) / nx
        ys = y0 + (np.arange(ny) + 0.5) * (y1 - y0) / ny
        if img.origin == "upper":
            ys = ys[::-1]
        xs, ys, z = _thin_grid(xs, ys, z)
        z = z.astype(np.float32)
        traces.append(go.Heatmap(x=xs, y=ys, z=z, colorscale="Viridis"))
    return traces


def from_matplotlib(fig):
    """An interactive plotly copy of a matplotlib figure of lines, markers and heat maps.

    Converts each panel's lines (colour, dash, markers, legend labels), scatter markers,
    ``pcolormesh``/``imshow`` images (as heat maps), data-coordinate texts, axis labels,
    log scales, limits and titles. Returns ``None`` (keep the static figure) for anything
    else: filled areas, bars, twin axes, lines in axes coordinates, panels spanning cells.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (not changed).

    Returns
    -------
    plotly.graph_objects.Figure or None
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    axes = [ax for ax in fig.axes if ax.get_visible() and not _is_colorbar(ax)]
    if not axes:
        return None
    cells = {}
    for ax in axes:
        spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
        spec = spec.get_topmost_subplotspec() if spec is not None else None  # colorbar grids
        if spec is None or len(spec.rowspan) != 1 or len(spec.colspan) != 1:
            return None
        key = (spec.rowspan.start, spec.colspan.start)
        if key in cells:
            return None  # twin axes share a cell
        cells[key] = (ax, spec.get_gridspec())
    nrows, ncols = next(iter(cells.values()))[1].get_geometry()
    if any(g.get_geometry() != (nrows, ncols) for _, g in cells.values()):
        return None
    per_axes = {k: _axes_traces(ax, go) for k, (ax, _) in cells.items()}
    if any(t is None for t in per_axes.values()):
        return None
    titles = [""] * (nrows * ncols)
    for (r, c), (ax, _) in cells.items():
        titles[r * ncols + c] = ax.get_title()
    out = make_subplots(rows=nrows, cols=ncols, subplot_titles=titles,
                        horizontal_spacing=0.12 if ncols > 1 else 0.02,
                        vertical_spacing=0.14 if nrows > 1 else 0.02)
    colorbars = [a for a in fig.axes if _is_colorbar(a)]
    zlabel = (colorbars[0].get_ylabel() or colorbars[0].get_xlabel()) if colorbars else ""
    for (r, c), traces in per_axes.items():
        ax = cells[(r, c)][0]
        for tr in traces:
            if isinstance(tr, go.Heatmap):
                tr.colorbar = {"title": {"text": zlabel}, "len": 1.0 / nrows,
                               "y": 1 - (r + 0.5) / nrows}
            out.add_trace(tr, row=r + 1, col=c + 1)
        for axis, getter, scale, lim in (("x", ax.get_xlabel, ax.get_xscale(), ax.get_xlim()),
                                         ("y", ax.get_ylabel, ax.get_yscale(), ax.get_ylim())):
            kw = {"title_text": getter(), "showline": True, "mirror": True, "linecolor": "#444",
                  "row": r + 1, "col": c + 1}
            if scale == "log":
                kw["type"] = "log"
                if min(lim) > 0:
                    kw["range"] = list(np.log10(lim))
            elif scale == "linear":
                kw["range"] = list(lim)
            (out.update_xaxes if axis == "x" else out.update_yaxes)(**kw)
        for text in ax.texts:
            if text.get_transform() != ax.transData or not text.get_visible():
                continue
            x, y = text.get_position()
            out.add_annotation(x=x, y=y, text=text.get_text(), showarrow=False,
                               row=r + 1, col=c + 1)
    width, height = fig.get_size_inches() * 96
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    out.update_layout(template="plotly_white", height=int(max(360, min(height, 900))),
                      title={"text": title, "x": 0.0} if title else None,
                      legend={"x": 1.02, "xanchor": "left", "y": 1.0, "yanchor": "top"},
                      margin={"l": 70, "r": 20, "t": 60, "b": 60})
    return out
