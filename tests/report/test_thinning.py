"""Interactive copies of long lines and large heat maps are thinned (page size) faithfully."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

pytest.importorskip("plotly")
from rotorlab.report.figures import (  # noqa: E402
    MAX_HEATMAP_CELLS,
    MAX_LINE_POINTS,
    from_matplotlib,
)


def test_long_line_keeps_its_envelope():
    # reference: the original samples -- the copy's extremes are the data's extremes
    # (stored as float32 for the page: 6e-8 relative rounding, tolerance 1e-7 of the range)
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 10.0, 200_001)
    y = np.sin(2 * np.pi * 50 * t) * np.exp(-t / 4) + 0.01 * rng.standard_normal(t.size)
    fig, ax = plt.subplots()
    ax.plot(t, y)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("x (m)")
    copy = from_matplotlib(fig)
    plt.close(fig)
    x2, y2 = np.asarray(copy.data[0].x), np.asarray(copy.data[0].y)
    assert len(x2) <= MAX_LINE_POINTS
    assert y2.max() == pytest.approx(y.max(), abs=1e-7)
    assert y2.min() == pytest.approx(y.min(), abs=1e-7)
    assert np.all(np.diff(x2) > 0)  # time order kept
    # envelope over the last second: each bucket's extremes are kept
    late = t > 9.0
    assert y2[x2 > 9.0].max() == pytest.approx(y[late].max(), abs=1e-7)


def test_short_line_unchanged():
    fig, ax = plt.subplots()
    ax.plot([0.0, 1.0, 2.0], [3.0, 1.0, 2.0])
    ax.set_xlabel("a (s)")
    ax.set_ylabel("b (m)")
    copy = from_matplotlib(fig)
    plt.close(fig)
    assert list(copy.data[0].y) == [3.0, 1.0, 2.0]


def test_large_heat_map_block_means_conserve_the_mean():
    # reference: block means of equal blocks conserve the overall mean (float32 storage: 1e-6)
    rng = np.random.default_rng(5)
    z = rng.random((600, 800))
    fig, ax = plt.subplots()
    mesh = ax.pcolormesh(np.arange(801), np.arange(601), z)
    fig.colorbar(mesh, label="level (dB)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("frequency (Hz)")
    copy = from_matplotlib(fig)
    plt.close(fig)
    z2 = np.asarray(copy.data[0].z)
    assert z2.size <= MAX_HEATMAP_CELLS
    assert z2.mean() == pytest.approx(z.mean(), rel=1e-6)
    assert len(copy.data[0].x) == z2.shape[1] and len(copy.data[0].y) == z2.shape[0]


def test_axhline_on_a_log_axis_spans_the_limits():
    # reference: an axhline runs from axes fraction 0 to 1, i.e. the axis limits (log scale)
    f = np.geomspace(1.0, 1e3, 50)
    fig, ax = plt.subplots()
    ax.loglog(f, 1.0 / f)
    ax.axhline(0.01, ls="--")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|S| (-)")
    lo, hi = ax.get_xlim()
    copy = from_matplotlib(fig)
    plt.close(fig)
    assert copy is not None
    line = copy.data[1]
    assert (float(min(line.x)), float(max(line.x))) == pytest.approx((lo, hi), rel=1e-6)
    np.testing.assert_allclose(np.asarray(line.y, dtype=float), 0.01, rtol=1e-6)
