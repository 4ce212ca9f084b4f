"""A zoomed panel around the interval where a force or moment acts: a
spring's 0.1 s push on a 1.5 s window is a spike without it (issue 28)."""

from __future__ import annotations

import numpy as np

ACTIVE_SHARE = 0.01
"""A curve is active where its magnitude exceeds this share of the largest
peak of the curves drawn together (1 %)."""

ZOOM_BELOW = 0.3
"""A zoomed panel is drawn when the active interval is shorter than this
share of the window (30 %)."""

ZOOM_PAD = 0.15
"""The zoomed panel extends the active interval by this share of its length
on each side."""

ZOOM_GID = "zoom"
"""The ``gid`` of a zoomed panel's axes."""


def active_interval(curves) -> tuple[float, float] | None:
    """First and last time [s] at which any of ``curves`` exceeds
    :data:`ACTIVE_SHARE` of their common peak, widened to the samples that
    bracket it (where a curve rises from and falls back to zero).

    Parameters
    ----------
    curves : sequence of (array_like, array_like)
        Each curve's sample times [s] (increasing) and values (any unit,
        the same for all), as drawn.

    Returns
    -------
    tuple of float or None
        ``(start, end)`` [s]; None when every curve is zero.
    """
    pairs = [(np.asarray(t, dtype=float), np.abs(np.nan_to_num(np.asarray(y, dtype=float))))
             for t, y in curves if len(t)]
    peak = max((float(np.max(y)) for _, y in pairs), default=0.0)
    if not peak > 0:
        return None
    spans = []
    for t, y in pairs:
        where = np.flatnonzero(y > ACTIVE_SHARE * peak)
        if where.size:
            spans.append((float(t[max(where[0] - 1, 0)]), float(t[min(where[-1] + 1, len(t) - 1)])))
    return union(*spans)


def zoom_window(curves) -> tuple[float, float] | None:
    """The time range [s] of a zoomed panel: the active interval
    (:func:`active_interval`) padded by :data:`ZOOM_PAD`, or None when the
    curves act over :data:`ZOOM_BELOW` of the window they span or more (or
    never).

    Parameters
    ----------
    curves : sequence of (array_like, array_like)
        Each curve's times [s] and values, as :func:`active_interval`.
    """
    curves = [(np.asarray(t, dtype=float), y) for t, y in curves if len(t) > 1]
    span = active_interval(curves)
    if span is None:
        return None
    t0 = min(float(t[0]) for t, _ in curves)
    t1 = max(float(t[-1]) for t, _ in curves)
    length = span[1] - span[0]
    if length >= ZOOM_BELOW * (t1 - t0):
        return None
    step = min(float(np.min(np.diff(t))) for t, _ in curves)
    pad = ZOOM_PAD * max(length, step)
    return max(span[0] - pad, t0), min(span[1] + pad, t1)


def union(*windows) -> tuple[float, float] | None:
    """The smallest range holding every window that is not None."""
    given = [w for w in windows if w is not None]
    if not given:
        return None
    return min(w[0] for w in given), max(w[1] for w in given)


def mark_zoom(full, zoomed, window: tuple[float, float]) -> None:
    """Shade ``window`` on the full panel ``full``, and set the zoomed
    panel's time range to it, its y range to what its lines reach there.

    Parameters
    ----------
    full, zoomed : matplotlib.axes.Axes
        The panel over the whole window and the zoomed one (same curves).
    window : tuple of float
        ``(start, end)`` [s], as :func:`zoom_window` gives it.
    """
    full.axvspan(*window, color="0.92", zorder=0, lw=0)
    zoomed.set_gid(ZOOM_GID)
    zoomed.set_xlim(*window)
    lows, highs = [], []
    for line in zoomed.get_lines():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        inside = (x >= window[0]) & (x <= window[1]) & np.isfinite(y)
        if inside.any():
            lows.append(y[inside].min())
            highs.append(y[inside].max())
    if lows:
        lo, hi = min(lows), max(highs)
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
        zoomed.set_ylim(lo - pad, hi + pad)
    zoomed.set_title(f"zoom: {window[0]:.3g}-{window[1]:.3g} s", fontsize=8)
    zoomed.grid(alpha=0.3)
