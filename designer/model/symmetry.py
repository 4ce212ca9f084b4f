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

from designer.model.rotations import rot_x
from designer.model.state import CORE_STATES, POSITION, STRAPON_STATES, VELOCITY, strapon_block
from designer.problem.vehicle import PER_STRAPON_DEFAULTS

PER_STRAPON = tuple(f"strapons.{key}" for key in PER_STRAPON_DEFAULTS)
"""Key-path stems of the per-strap-on values (one entry per strap-on)."""

SYMMETRY_BREAKING = tuple(f"{stem}." for stem in PER_STRAPON) + ("core.rates.", "core.attitude_table.",
                                                                  "aerodynamics.")
"""Key-path prefixes whose values can break the ring's symmetry (the free
stream's direction, and the core's lateral load, can make the strap-ons
see different flows)."""


def aerodynamic_loads(model, P) -> bool:
    """Whether any case of ``P`` (a parameter vector, or rows of them)
    loads the bodies aerodynamically (``[aerodynamics]`` with q > 0). The
    ring is then not reduced by its turns: the free stream's incidence, or
    the core's own lateral force, makes the strap-ons see different flows
    (a mirror plane is still checked numerically by :func:`orbits`)."""
    index = getattr(model, "index", {}).get("aerodynamics.q")
    return index is not None and bool(np.any(np.asarray(P)[..., index] != 0.0))


def breaks_symmetry(path: str) -> bool:
    """Whether setting ``path`` can make the strap-ons differ or the core rotate."""
    return path.startswith(SYMMETRY_BREAKING)


def ring_turns(model, p_values) -> set[int]:
    """Turns ``s`` (0 < s < N, in places of the ring) that map every
    strap-on onto one with the same own values and the same role, at the
    parameter vector ``p_values`` of ``model``
    (:class:`designer.model.dynamics.SeparationModel`); none under
    aerodynamic loads (:func:`aerodynamic_loads`)."""
    n = model.n
    if aerodynamic_loads(model, p_values):
        return set()
    keys = [_own(model, p_values, j) for j in range(1, n + 1)]
    return {s for s in range(1, n) if all(keys[i] == keys[(i + s) % n] for i in range(n))}


def _own(model, p_values, j: int) -> tuple:
    """Strap-on j's role and own values (what a symmetry must preserve)."""
    return (j in model.separating,) + tuple(
        float(p_values[model.index[f"{stem}.{j - 1}"]]) for stem in PER_STRAPON)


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
    if getattr(model, "control", None) is not None:
        return Reduction(False, "the core's attitude is closed-loop ([core.control])")
    if aerodynamic_loads(model, P):
        return Reduction(False, "aerodynamic loads ([aerodynamics], q > 0): the strap-ons may see "
                                "different flows")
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


@dataclass(frozen=True)
class Image:
    """Strap-on j as the image of its orbit's representative.

    Attributes
    ----------
    r : int
        The representative (1-based; ``r == j`` for a representative).
    turn : int
        Places of the ring j is turned from r (0 if none).
    mirror : float or None
        Azimuth ψ [rad] of the plane (through X_C1) that j is mirrored
        across from r, or None.
    A : ndarray (13, 13)
        Strap-on j's state block from strap-on r's (:mod:`designer.model.state`).
        A turn by α: position and velocity (C frame) turned by α about X_C1,
        quaternion and rates (relative to each one's own S frame) equal. A
        mirror: position and velocity reflected across the plane; the body
        frame is r's reflected and then reflected about its own X1-X2 plane
        (to stay right-handed), so the quaternion's x and y parts and the
        rates' x and y change sign.
    """

    r: int
    turn: int
    mirror: float | None
    A: np.ndarray

    @staticmethod
    def itself(j: int) -> "Image":
        """Strap-on j standing for itself."""
        return Image(j, 0, None, np.eye(STRAPON_STATES))


def _block_map(C: np.ndarray, proper: bool) -> np.ndarray:
    A = np.zeros((STRAPON_STATES, STRAPON_STATES))
    for part in (POSITION, VELOCITY):
        A[part, part] = C
    q, w = (np.ones(4), np.ones(3)) if proper else (np.array([1.0, -1.0, -1.0, 1.0]), np.array([-1.0, -1.0, 1.0]))
    A[6:10, 6:10] = np.diag(q)
    A[10:13, 10:13] = np.diag(w)
    A[np.abs(A) < 1e-15] = 0.0  # sin(pi) is 1.2e-16: a zero, not an entry
    return A


def _reflection(psi: float) -> np.ndarray:
    normal = np.array([0.0, -math.sin(psi), math.cos(psi)])
    return np.eye(3) - 2.0 * np.outer(normal, normal)


def orbits(model, p_values) -> dict[int, Image]:
    """Each strap-on j (1-based) as the :class:`Image` of a representative.

    With the core rotating (rates, an attitude table, or a control loop
    that lets it turn) the core turns the ring with it and no symmetry holds: every strap-on is its own. Otherwise
    the turns of :func:`ring_turns` give the orbits (the lowest-numbered
    strap-on of each represents it); without any, a mirror plane through
    X_C1 that maps every strap-on onto one with the same own values and role
    (``j -> k + 2 - j`` mod N, the plane at ψ = φ_1 + k·180°/N) and under
    which the model's right-hand side and release jumps are equivariant
    (checked numerically, :func:`_mirror_holds`: the mechanism and the
    thrust must lie in the strap-ons' planes) pairs j with its image.
    """
    n = model.n
    own = {j: Image.itself(j) for j in range(1, n + 1)}
    rates = [p_values[model.index[f"core.rates.{i}"]] for i in range(3)]
    if any(rates) or model.n_table or getattr(model, "control", None) is not None:
        return own
    turns = ring_turns(model, p_values)
    out: dict[int, Image] = {}
    for j in range(1, n + 1):
        r = next((r for r in range(1, j) if (j - r) % n in turns and out[r].r == r), j)
        s = (j - r) % n
        turned = np.array(rot_x(2 * math.pi * s / n), dtype=float)
        out[j] = Image(r, s, None, _block_map(turned, True)) if r != j else own[j]
    if turns:
        return out
    keys = {j: _own(model, p_values, j) for j in range(1, n + 1)}
    phi_1 = float(p_values[model.index["strapons.azimuth_deg"]]) * math.pi / 180
    for k in range(n):
        image = {j: (k - (j - 1)) % n + 1 for j in range(1, n + 1)}
        if all(image[j] == j for j in image) or any(keys[j] != keys[image[j]] for j in image):
            continue
        psi = phi_1 + math.pi * k / n
        A = _block_map(_reflection(psi), False)
        if _mirror_holds(model, p_values, image, psi, A):
            return {j: (Image(image[j], 0, psi, A) if image[j] < j else own[j]) for j in image}
    return own


def _mirror_holds(model, p_values, image: dict, psi: float, A: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether mirroring the whole state (the core's position and velocity
    reflected, strap-on j's block A times its image's) commutes with the
    right-hand side and with every release jump, every force on (all
    strap-ons released, in contact, thrusting), at three random states."""
    n = model.n
    M = np.zeros((model.nx, model.nx))
    C = _reflection(psi)
    M[0:3, 0:3] = M[3:6, 3:6] = C
    for j in range(1, n + 1):
        M[strapon_block(image[j]), strapon_block(j)] = A
    mode = np.ones(model.modes.size)
    rng = np.random.default_rng(0)
    f = model.functions
    for _ in range(3):
        x = rng.normal(size=model.nx)
        for j in range(1, n + 1):
            q = strapon_block(j).start + 6
            x[q:q + 4] /= np.linalg.norm(x[q:q + 4])
        t = float(rng.uniform(0.1, 1.0))
        pairs = [(f["rhs"](x, t, p_values, mode), f["rhs"](M @ x, t, p_values, mode))]
        pairs += [(f[f"release_{j}"](x, t, p_values, mode, 1.0),
                   f[f"release_{image[j]}"](M @ x, t, p_values, mode, 1.0)) for j in model.separating]
        for y, y_image in pairs:
            y, y_image = np.asarray(y).ravel(), np.asarray(y_image).ravel()
            if np.abs(M @ y - y_image).max() > tol * (1.0 + np.abs(y).max()):
                return False
    return True


@dataclass(frozen=True)
class StateReduction:
    """The states one phase transcribes, and how the whole state follows.

    The kept states are the core's and those of the released strap-ons that
    are their orbit's representative; the state vector is
    ``x = E x_kept + c``: a copy j is its representative's block mapped by
    :attr:`Image.A` (turned or mirrored), and an attached strap-on's block
    keeps its value before release (the model replaces it by its rigid
    motion with the core, :meth:`SeparationModel.effective_state`). The
    core's states are kept as they are: a symmetric configuration keeps the
    core on the axis of its turns or in its mirror plane.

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


def phase_reduction(model, orbit: dict[int, Image], mode, x_attached) -> StateReduction:
    """The :class:`StateReduction` of a phase in ``mode`` (its flags).

    Copies stand in for their representative only when the mode treats them
    alike (every flag of strap-on j equal to its representative's);
    otherwise each released strap-on keeps its own states. ``x_attached``
    (nx,) gives the attached strap-ons' blocks.
    """
    mode = np.asarray(mode, dtype=float).ravel()
    L = model.modes
    released = [j for j in range(1, model.n + 1) if mode[L.released(j)]]
    alike = all(np.array_equal(mode[L.of_strapon(j)], mode[L.of_strapon(im.r)]) for j, im in orbit.items())
    source = {j: (orbit[j] if alike else Image.itself(j)) for j in released}
    kept_blocks = sorted({im.r for im in source.values()})
    # the core's states, and its control loop's when it has one (after the strap-ons)
    core = list(range(CORE_STATES)) + list(range(CORE_STATES + STRAPON_STATES * model.n, model.nx))
    kept = sorted(core + [i for r in kept_blocks for i in range(model.nx)[strapon_block(r)]])
    column = {i: k for k, i in enumerate(kept)}
    E = np.zeros((model.nx, len(kept)))
    c = np.zeros(model.nx)
    for i in core:
        E[i, column[i]] = 1.0
    for j in range(1, model.n + 1):
        block = strapon_block(j)
        if j not in source:
            c[block] = np.asarray(x_attached, dtype=float).ravel()[block]
            continue
        im = source[j]
        rstart = strapon_block(im.r).start
        E[block, [column[rstart + u] for u in range(STRAPON_STATES)]] = im.A
    return StateReduction(np.array(kept), E, c)

