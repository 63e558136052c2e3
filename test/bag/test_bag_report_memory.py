"""The report of a long session without whole-session copies: the timeline written a piece at
a time, the figures drawn from the points that show."""

import csv
import io
import math

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib.figure import Figure

from chatter_monitor.bag import figures, report
from chatter_monitor.bag.end_to_end import observe_run
from chatter_monitor.bag.pipeline import CYCLE_FIELDS, run_session
from chatter_monitor.bag.report import TIMELINE_COLUMNS, write_timeline
from chatter_monitor.health import Level

# --- the timeline ------------------------------------------------------------------------


def _reference_timeline(path, run, observed):
    """timeline.csv as it was written: whole-session columns, then the rows."""
    t = run.times_s()
    cols = {"time_s": t}
    for name in CYCLE_FIELDS:
        cols[name] = run.column(name)
    end = cols.pop("observed_window_end_ns")
    cols["observed_window_end_s"] = np.where(end >= 0, (end - run.info.start_ns) * 1e-9, np.nan)
    cols["level"] = np.asarray([Level(int(v)).name for v in cols["level"]], dtype=object)
    for name, sc in observed.signals.items():
        cols[f"observed_{name}_amplitude"] = np.interp(t, sc.t_s, sc.amplitude,
                                                       left=np.nan, right=np.nan)
    gt = run.ground_truth
    if gt is not None and run.rows:
        t_ns = run.column("t_ns").astype(float)
        for j, label in enumerate(gt.labels):
            inside = (t_ns >= gt.t_ns[0]) & (t_ns <= gt.t_ns[-1])
            v = np.interp(t_ns, gt.t_ns.astype(float), gt.values[:, j])
            cols[f"true_{label}"] = np.where(inside, v, np.nan)
    cols = {k: cols[k] for k in (*TIMELINE_COLUMNS, *[c for c in cols
                                                       if c not in TIMELINE_COLUMNS])}

    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return "true" if v else "false"
        if isinstance(v, (float, np.floating)):
            return "" if not math.isfinite(v) else f"{float(v):.9g}"
        return str(v)

    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(list(cols))
        for i in range(len(run.rows)):
            w.writerow([cell(c[i]) for c in cols.values()])


@pytest.fixture(scope="module")
def chatter_run(chatter_bag, settings):
    run = run_session(chatter_bag, settings)
    return run, observe_run(run)


@pytest.mark.parametrize("piece", [1, 7, 4096])
def test_the_timeline_written_a_piece_at_a_time_is_the_one_written_whole(
        chatter_run, tmp_path, monkeypatch, piece):
    run, observed = chatter_run
    assert run.ground_truth is not None  # the true_ columns are compared too
    monkeypatch.setattr(report, "_TIMELINE_CHUNK", piece)
    write_timeline(tmp_path / "pieces.csv", run, observed)
    _reference_timeline(tmp_path / "whole.csv", run, observed)
    assert (tmp_path / "pieces.csv").read_bytes() == (tmp_path / "whole.csv").read_bytes()


# --- the figures -------------------------------------------------------------------------

def _series(n=90_000, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 50.0
    y = np.cumsum(rng.standard_normal(n)) * 0.1 + 5.0 * (rng.random(n) < 0.001)
    y[n * 2 // 9:n * 2 // 9 + 500] = np.nan  # a stretch without an estimate
    y[n * 5 // 9] = np.nan
    y[-3:] = np.nan
    return t, y


def test_a_long_line_keeps_each_pixel_columns_first_last_lowest_and_highest():
    t, y = _series()
    tt, yy = figures._line(t, y)
    assert tt.size < 0.1 * t.size
    drawn = np.isfinite(yy)
    # the points drawn are the data's, in order; the line breaks where the data's does
    k = np.searchsorted(t, tt[drawn])
    np.testing.assert_array_equal(t[k], tt[drawn])
    np.testing.assert_array_equal(y[k], yy[drawn])
    assert np.all(np.diff(k) > 0)
    stretches = np.cumsum(~np.isfinite(y))[k]
    assert np.count_nonzero(~drawn) == np.count_nonzero(np.diff(stretches))
    # each bin's extremes are there: no peak is lost
    col = np.minimum(((t - t[0]) * (figures._COLUMNS / (t[-1] - t[0]))).astype(int),
                     figures._COLUMNS - 1)
    ok = np.isfinite(y)
    for c in np.unique(col[ok])[::7]:
        sel = ok & (col == c)
        mine = (col[k] == c)
        assert np.max(y[sel]) == np.max(y[k][mine])
        assert np.min(y[sel]) == np.min(y[k][mine])
    assert np.nanmax(yy) == np.nanmax(y)
    assert np.nanmin(yy) == np.nanmin(y)


def _render(t, y):
    fig = Figure(figsize=(11, 3))
    ax = fig.subplots()
    ax.plot(t, y, "k", lw=0.8)
    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=100)
    image = np.frombuffer(buf.getvalue(), np.uint8).reshape(300, 1100, 4).astype(int)
    return image, ax.get_xlim(), ax.get_ylim()


def test_a_long_line_looks_as_drawn_whole():
    t, y = _series()
    with mpl.rc_context({"path.simplify": False}):  # every point of the whole line
        whole, xlim, ylim = _render(t, y)
        thin, xlim2, ylim2 = _render(*figures._line(t, y))
    assert (xlim2, ylim2) == (xlim, ylim)
    # antialiasing of lines crossing within a pixel: well under a level in 255 on average
    assert np.mean(np.abs(whole - thin)) < 1.0


def test_a_short_line_is_drawn_whole():
    t, y = _series(n=4 * figures._COLUMNS)
    tt, yy = figures._line(t, y)
    np.testing.assert_array_equal(tt, t)
    np.testing.assert_array_equal(yy, y)


def test_a_scatter_keeps_a_point_a_pixel_and_its_limits():
    rng = np.random.default_rng(3)
    x = np.tile(np.sin(np.linspace(0, 2 * np.pi, 3000)), 30) * 50 + rng.normal(0, 0.01, 90_000)
    y = np.tile(np.cos(np.linspace(0, 2 * np.pi, 3000)), 30) * 20 + 60
    keep = figures._scatter(x, y)
    assert keep.size < 0.5 * x.size
    assert np.all(np.diff(keep) > 0)
    for v in (x, y):
        assert (v[keep].min(), v[keep].max()) == (v.min(), v.max())
    cells = figures._cells(x, y)
    assert set(cells[keep]) == set(cells)
    last = {c: i for i, c in enumerate(cells)}  # the last drawn in each cell shows
    assert set(last.values()) <= set(keep)
    path = figures._path(x, y)
    assert path[0] == 0
    assert path[-1] == x.size - 1
    assert set(cells[path]) == set(cells)


def test_the_level_shading_sets_the_limits_axvspan_would():
    spans = [(1.0, 2.5), (4.0, 4.2), (7.5, 9.0)]
    limits = []
    for one_artist in (False, True):
        fig = Figure()
        ax = fig.subplots()
        ax.plot([2.0, 6.0], [10.0, 11.0])
        if one_artist:
            figures._spans(ax, spans, "gold", alpha=0.15)
        else:
            for a, b in spans:
                ax.axvspan(a, b, color="gold", alpha=0.15, lw=0)
        fig.canvas.draw()
        limits.append([*ax.get_xlim(), *ax.get_ylim()])
    # (axvspan's patches go through a transform and back: a rounding of difference)
    assert limits[1] == pytest.approx(limits[0], rel=1e-12)
