"""The one way a figure leaves the package: saved atomically, or returned."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # batch and CLI runs: no screen

import matplotlib.pyplot as plt  # noqa: E402

from designer.results.files import atomic_savefig  # noqa: E402


def show_or_save(fig, filename: str | Path | None):
    """Save ``fig`` atomically to ``filename`` (and close it), or return it."""
    if filename is None:
        return fig
    path = atomic_savefig(fig, Path(filename))
    plt.close(fig)
    return path


def legend_outside(ax, where: str = "right", *, gap: float = 6.0, **kwargs):
    """A legend beside the axes (``"right"``) or under them, below the tick
    labels and the axis label (``"below"``), never on the data. ``gap`` is
    the space between the axes and the legend [points] (for ``"below"``,
    added to the room of the ticks and the x label)."""
    from matplotlib.transforms import ScaledTranslation

    fig = ax.figure
    kwargs.setdefault("fontsize", 7)
    if where == "right":
        shift = ScaledTranslation(gap / 72, 0, fig.dpi_scale_trans)
        return ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0),
                         bbox_transform=ax.transAxes + shift, borderaxespad=0.0, **kwargs)
    if where == "below":
        room = 30.0 if ax.get_xlabel() else 16.0  # tick labels (and the x label)
        shift = ScaledTranslation(0, -(room + gap) / 72, fig.dpi_scale_trans)
        return ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0),
                         bbox_transform=ax.transAxes + shift, borderaxespad=0.0, **kwargs)
    raise ValueError(f"where must be 'right' or 'below', not {where!r}")


def strapons_text(numbers) -> str:
    """Strap-on numbers (from 1) as text: ``strap-on 2``, ``strap-ons 1-4``,
    ``strap-ons 1, 3``, ``strap-ons 1-3, 6``."""
    numbers = sorted(int(n) for n in numbers)
    if len(numbers) == 1:
        return f"strap-on {numbers[0]}"
    runs: list[list[int]] = []
    for n in numbers:
        if runs and n == runs[-1][-1] + 1:
            runs[-1].append(n)
        else:
            runs.append([n])
    parts = [f"{r[0]}-{r[-1]}" if len(r) > 2 else ", ".join(map(str, r)) for r in runs]
    return "strap-ons " + ", ".join(parts)


def coincident_groups(curves: dict, tolerance: float) -> list[list]:
    """Keys of ``curves`` (equal-length arrays) grouped where they coincide
    to ``tolerance`` at every sample, in first-seen order: the strap-ons a
    figure draws as one line (the copies of a symmetric ring)."""
    import numpy as np

    groups: list[list] = []
    for key, y in curves.items():
        for g in groups:
            if np.max(np.abs(np.asarray(y) - np.asarray(curves[g[0]])), initial=0.0) <= tolerance:
                g.append(key)
                break
        else:
            groups.append([key])
    return groups
