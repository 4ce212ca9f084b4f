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
