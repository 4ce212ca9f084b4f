"""Short legend labels for scenarios, and the caption beneath a figure that
names what they stand for (issue 28: legends of whole key paths were wider
than the plots)."""

from __future__ import annotations

import textwrap

from designer.problem.units import assignment_text, path_text, value_text

CAPTION_FONTSIZE = 8.0
"""Size of a caption's text [points]."""

CAPTION_GID = "caption"
"""The ``gid`` of a caption's text artist (how a reader or a test finds it)."""


def scenario_labels(scenarios: list[dict]) -> tuple[list[str], str]:
    """Short labels for scenarios and the caption that explains them.

    A label holds the values, with units, of the key paths that differ
    between the scenarios (every path set when none differs), in file
    order: ``20 kN`` or ``20 kN, 0.05 s``; a scenario that sets nothing is
    "nominal". The caption names those key paths and the values that every
    scenario shares.

    Parameters
    ----------
    scenarios : list of dict
        Each scenario's parameter values (key path -> value), as
        :func:`designer.problem.scenarios.expand` gives them.

    Returns
    -------
    labels : list of str
        One label per scenario, in the order given.
    caption : str
        "Scenarios: ..." text for beneath the figure; empty when every
        scenario is the nominal one.
    """
    varying, shared = scenario_keys(scenarios)
    if not varying:
        return ["nominal"] * len(scenarios), ""
    labels = []
    for s in scenarios:
        if not s:
            labels.append("nominal")
            continue
        labels.append(", ".join(value_text(k, s[k]) if k in s else "nominal" for k in varying))
    names = ", ".join(path_text(k) for k in varying)
    caption = (f"Scenarios: the legend gives the value of {names}" if len(varying) == 1
               else f"Scenarios: the legend gives the values of {names}, in that order")
    if shared:
        caption += "; every scenario sets " + ", ".join(assignment_text(k, scenarios[0][k])
                                                         for k in shared)
    return labels, caption + "."


def scenario_keys(scenarios: list[dict]) -> tuple[list[str], list[str]]:
    """The key paths the scenarios set, in file order: those whose values
    differ between them (every one when none differs), which a label
    shows, and those all of them share.

    Parameters
    ----------
    scenarios : list of dict
        Each scenario's parameter values (key path -> value).

    Returns
    -------
    varying, shared : list of str
        Both empty when every scenario is the nominal one.
    """
    keys = list(dict.fromkeys(k for s in scenarios for k in s))
    varying = [k for k in keys if len({s.get(k) for s in scenarios}) > 1] or keys
    return varying, [k for k in keys if k not in varying]


def add_caption(fig, text: str, *, gap: float = 6.0):
    """Write ``text`` beneath everything ``fig`` draws (axes, tick labels,
    legends under the axes), left-aligned with it and wrapped to its width.

    Call it last: it measures the figure as drawn. A figure saved with
    ``bbox_inches="tight"`` (:func:`designer.results.files.atomic_savefig`)
    grows to hold the caption.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    text : str
        The caption; paragraphs separated by newlines. Nothing is written
        when it is empty.
    gap : float
        Space between the drawing and the caption [points].

    Returns
    -------
    matplotlib.text.Text or None
        The caption's artist (``gid`` :data:`CAPTION_GID`).
    """
    if not text:
        return None
    box = fig.get_tightbbox(fig.canvas.get_renderer())  # inches
    chars = max(40, int(box.width * 72 / (0.55 * CAPTION_FONTSIZE)))  # mean glyph ~0.55 em
    wrapped = "\n".join(textwrap.fill(p, chars, break_on_hyphens=False) for p in text.split("\n"))
    return fig.text(box.x0 / fig.get_figwidth(), (box.y0 - gap / 72) / fig.get_figheight(),
                    wrapped, ha="left", va="top", fontsize=CAPTION_FONTSIZE, color="0.2",
                    gid=CAPTION_GID)


def caption_of(fig):
    """The caption :func:`add_caption` wrote on ``fig`` (its text artist), or None."""
    return next((t for t in fig.texts if t.get_gid() == CAPTION_GID), None)
