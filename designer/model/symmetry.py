"""Symmetry of the ring of strap-ons, decided in one place.

Strap-on j's mechanism, thrust and release are those of strap-on 1 turned
by (j-1)·360°/N about X_C1, except where a per-strap-on value
(``strapons.<key>.<j-1>``, :data:`designer.problem.vehicle.PER_STRAPON_DEFAULTS`)
or its role (separating or attached) differs. The core's rotation breaks
the symmetry too, since the core turns the ring with it. Three uses:

* :func:`ring_turns` — the turns of the ring that map every strap-on onto
  one with the same values and role (the design NLP imposes the conditions
  of one representative per orbit);
* :func:`whole_ring` — whether a batch of cases is symmetric under every
  turn, so that integrating strap-on 1 alone gives all of them;
* :data:`SYMMETRY_BREAKING` — key paths whose values, once dispersed, can
  make the strap-ons differ or the core rotate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from designer.problem.vehicle import PER_STRAPON_DEFAULTS

PER_STRAPON = tuple(f"strapons.{key}" for key in PER_STRAPON_DEFAULTS)
"""Key-path stems of the per-strap-on values (one entry per strap-on)."""

SYMMETRY_BREAKING = tuple(f"{stem}." for stem in PER_STRAPON) + ("core.rates.", "core.attitude_table.")
"""Key-path prefixes whose values can break the ring's symmetry."""


def breaks_symmetry(path: str) -> bool:
    """Whether setting ``path`` can make the strap-ons differ or the core rotate."""
    return path.startswith(SYMMETRY_BREAKING)


def ring_turns(model, p_values) -> set[int]:
    """Turns ``s`` (0 < s < N, in places of the ring) that map every
    strap-on onto one with the same own values and the same role, at the
    parameter vector ``p_values`` of ``model``
    (:class:`designer.model.dynamics.SeparationModel`)."""
    n = model.n

    def own(j):
        return (j in model.separating,) + tuple(
            float(p_values[model.index[f"{stem}.{j - 1}"]]) for stem in PER_STRAPON)

    keys = [own(j) for j in range(1, n + 1)]
    return {s for s in range(1, n) if all(keys[i] == keys[(i + s) % n] for i in range(n))}


@dataclass(frozen=True)
class Reduction:
    """Whether a batch may integrate strap-on 1 alone.

    Attributes
    ----------
    symmetric : bool
        Only the core and strap-on 1 are integrated.
    reason : str
        Why (or why not), in words.
    """

    symmetric: bool
    reason: str


def whole_ring(model, P: np.ndarray) -> Reduction:
    """Whether every case of ``P`` (n, n_p) is symmetric under every turn of
    the ring: every strap-on separating, the core's attitude fixed, and the
    per-strap-on values equal within each case."""
    if tuple(model.separating) != tuple(range(1, model.n + 1)):
        return Reduction(False, "not every strap-on separates")
    if model.n_table:
        return Reduction(False, "the core follows an attitude table")
    rates = [model.index[f"core.rates.{i}"] for i in range(3)]
    if np.any(P[:, rates] != 0.0):
        return Reduction(False, "the core rotates (core.rates != 0)")
    for stem in PER_STRAPON:
        cols = [model.index[f"{stem}.{j}"] for j in range(model.n) if f"{stem}.{j}" in model.index]
        if cols and np.any(P[:, cols] != P[:, cols[:1]]):
            return Reduction(False, f"the strap-ons differ ({stem})")
    if model.n == 1:
        return Reduction(True, "one strap-on")
    return Reduction(True, f"{model.n} identical strap-ons, all separating together, core attitude "
                           "fixed: strap-on j is strap-on 1 rotated by (j-1)*360/N deg about X_C1")
