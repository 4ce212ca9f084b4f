"""Figures. Every function reads a result (numbers only), takes a
keyword-only ``filename`` and ends in :func:`designer.plots.figure.show_or_save`.
Importing this package loads matplotlib: callers import it only to draw."""
