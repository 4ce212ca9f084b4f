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
  make the strap-ons differ or the core rotate;
* :func:`orbits` and :func:`phase_reduction` — the states one phase of the
  design NLP transcribes: the core and the released representatives, the
  copies and the attached strap-ons filled in (:class:`StateReduction`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from designer.model.state import CORE_STATES, POSITION, STRAPON_STATES, VELOCITY, strapon_block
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


def orbits(model, p_values) -> dict[int, tuple[int, int]]:
    """Each strap-on j (1-based) as ``(r, s)``: the lowest-numbered strap-on
    r that a turn of the ring by s places (:func:`ring_turns`) maps onto j,
    j = r + s (mod N). With the core rotating (rates or an attitude table)
    the core turns the ring with it and no turn holds: every strap-on is
    its own, ``(j, 0)``."""
    n = model.n
    rates = [p_values[model.index[f"core.rates.{i}"]] for i in range(3)]
    turns = set() if any(rates) or model.n_table else ring_turns(model, p_values)
    out: dict[int, tuple[int, int]] = {}
    for j in range(1, n + 1):
        out[j] = next(((r, (j - r) % n) for r in range(1, j) if (j - r) % n in turns and out[r][1] == 0),
                      (j, 0))
    return out


@dataclass(frozen=True)
class StateReduction:
    """The states one phase transcribes, and how the whole state follows.

    The kept states are the core's and those of the released strap-ons that
    are their orbit's representative; the state vector is
    ``x = E x_kept + c``: a copy j = r + s is strap-on r's block turned by
    s·360°/N about X_C1 (position and velocity in C; quaternion and rates,
    relative to each one's own S frame, equal), and an attached strap-on's
    block keeps its value before release (the model replaces it by its
    rigid motion with the core, :meth:`SeparationModel.effective_state`).

    Attributes
    ----------
    kept : ndarray of int (nr,)
        Indices of the kept states in the state vector.
    E : ndarray (nx, nr)
        Embedding matrix.
    c : ndarray (nx,)
        Constant part (the attached strap-ons' blocks).
    """

    kept: np.ndarray
    E: np.ndarray
    c: np.ndarray

    @property
    def size(self) -> int:
        return len(self.kept)

    def embed(self, X):
        """The whole state at every column of ``X`` (nr, K), a CasADi matrix."""
        E = ca.sparsify(ca.DM(self.E))
        return ca.mtimes(E, X) + ca.repmat(ca.DM(self.c), 1, X.shape[1])

    def project(self, x):
        """The kept rows of ``x`` (nx, K): a CasADi matrix or an array of rows
        (K, nx) when given a numpy array."""
        if isinstance(x, np.ndarray):
            return x[..., self.kept]
        return x[self.kept.tolist(), :]


def phase_reduction(model, orbit: dict[int, tuple[int, int]], mode, x_attached) -> StateReduction:
    """The :class:`StateReduction` of a phase in ``mode`` (its flags).

    Copies stand in for their representative only when the mode treats them
    alike (every flag of strap-on j equal to strap-on r's); otherwise each
    released strap-on keeps its own states. ``x_attached`` (nx,) gives the
    attached strap-ons' blocks.
    """
    mode = np.asarray(mode, dtype=float).ravel()
    L = model.modes
    released = [j for j in range(1, model.n + 1) if mode[L.released(j)]]
    alike = all(np.array_equal(mode[L.of_strapon(j)], mode[L.of_strapon(r)])
                for j, (r, _) in orbit.items())
    source = {j: (orbit[j] if alike else (j, 0)) for j in released}
    kept_blocks = sorted({r for r, _ in source.values()})
    kept = list(range(CORE_STATES)) + [i for r in kept_blocks for i in range(*_indices(strapon_block(r)))]
    column = {i: k for k, i in enumerate(kept)}
    E = np.zeros((model.nx, len(kept)))
    c = np.zeros(model.nx)
    for i in range(CORE_STATES):
        E[i, column[i]] = 1.0
    for j in range(1, model.n + 1):
        block = strapon_block(j)
        if j not in source:
            c[block] = np.asarray(x_attached, dtype=float).ravel()[block]
            continue
        r, s = source[j]
        a = 2 * math.pi * s / model.n
        R = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(a), -math.sin(a)], [0.0, math.sin(a), math.cos(a)]])
        R[np.abs(R) < 1e-15] = 0.0  # sin(pi) is 1.2e-16: a zero, not an entry
        start, rstart = block.start, strapon_block(r).start
        for part in (POSITION, VELOCITY):
            for u in range(3):
                for v in range(3):
                    if R[u, v] != 0.0:
                        E[start + part.start + u, column[rstart + part.start + v]] = R[u, v]
        for u in range(6, STRAPON_STATES):
            E[start + u, column[rstart + u]] = 1.0
    return StateReduction(np.array(kept), E, c)


def _indices(block: slice) -> tuple[int, int]:
    return block.start, block.stop
