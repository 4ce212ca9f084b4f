"""``[dispersions]``: the tolerances of a design, as probability distributions
of key paths, for Monte Carlo runs (:func:`designer.montecarlo`).

A table whose keys are quoted key paths of the problem, each a table that
names its distribution::

    [dispersions]
    samples = 10000                 # default of --samples
    seed = 1                        # default of --seed

    [dispersions."mechanism.thrusters.0.thrust"]
    distribution = "normal"         # mean = the problem's value unless given
    sigma = 200.0                   # N

    [dispersions."strapons.mass"]
    distribution = "truncated_normal"
    sigma = 20.0                    # kg
    low = 1940.0                    # kg, absolute bounds
    high = 2060.0

    [dispersions."strapons.release_delay"]
    distribution = "uniform"
    low = 0.0                       # s
    high = 0.010
    per_strapon = true              # each strap-on its own draw

    [[dispersions.correlation]]
    paths = ["mechanism.thrusters.0.thrust", "mechanism.thrusters.1.thrust"]
    coefficient = 0.5

Random numbers
--------------
Every dispersed quantity (a path, or one strap-on's entry of a
``per_strapon`` list) has its own random stream, seeded by the run's seed
and the quantity's path; sample ``i`` takes the ``i``-th number of each
stream. A sample's values therefore depend only on (seed, path, i): never
on how samples are split into blocks or spread over workers, and adding a
dispersion leaves the others' draws unchanged. The streams are SplitMix64
(Steele, Lea & Flood 2014) — a counter-based generator, so any block of
samples is drawn directly, vectorised, without stepping through earlier
ones.

Correlations use a Gaussian copula: the uniform draws become standard
normal scores, the scores of correlated quantities are mixed by the
Cholesky factor of the correlation matrix, and each score is mapped back
through its own distribution. The marginal distributions are exact; the
coefficient is the correlation of the normal scores (equal to the
correlation of the values for normal distributions, close to it for the
others).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from designer.problem import limits
from designer.problem.paths import numeric_leaves, problem_data
from designer.problem.suggest import did_you_mean
from designer.problem.vehicle import PER_STRAPON_DEFAULTS

DISTRIBUTIONS = {
    "normal": {"required": {"sigma"}, "optional": {"mean"}},
    "truncated_normal": {"required": {"sigma", "low", "high"}, "optional": {"mean"}},
    "uniform": {"required": {"low", "high"}, "optional": set()},
}
"""Distribution name -> its parameter keys (besides ``distribution`` and
``per_strapon``). ``mean`` defaults to the problem's value of the path."""

SECTION_KEYS = {"samples", "seed", "correlation"}
DEFAULT_SAMPLES = 1000
DEFAULT_SEED = 0

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)


@dataclass(frozen=True)
class Quantity:
    """One dispersed number of the problem.

    Attributes
    ----------
    path : str
        Its key path (one strap-on's entry for a ``per_strapon`` list, e.g.
        ``strapons.release_delay.1``).
    source : str
        The ``[dispersions]`` key it comes from (for messages).
    distribution : str
    mean, sigma, low, high : float
        Parameters in the path's unit (NaN when not used).
    """

    path: str
    source: str
    distribution: str
    mean: float = math.nan
    sigma: float = math.nan
    low: float = math.nan
    high: float = math.nan

    def describe(self) -> dict:
        out = {"path": self.path, "distribution": self.distribution}
        for key in ("mean", "sigma", "low", "high"):
            v = getattr(self, key)
            if not math.isnan(v):
                out[key] = v
        return out

    def from_score(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Values from the normal scores ``z`` (correlated) and their
        uniform equivalents ``u = Φ(z)``."""
        if self.distribution == "normal":
            return self.mean + self.sigma * z
        if self.distribution == "uniform":
            return self.low + u * (self.high - self.low)
        a = special.ndtr((self.low - self.mean) / self.sigma)
        b = special.ndtr((self.high - self.mean) / self.sigma)
        v = self.mean + self.sigma * special.ndtri(a + u * (b - a))
        return np.clip(v, self.low, self.high)  # round-off at the ends only


@dataclass(frozen=True)
class Dispersions:
    """A validated ``[dispersions]`` section, expanded to quantities.

    Attributes
    ----------
    quantities : tuple of Quantity
    correlation : ndarray (Q, Q)
        Correlation of the normal scores (identity when none given).
    samples, seed : int
        Defaults of the run.
    """

    quantities: tuple
    correlation: np.ndarray
    samples: int
    seed: int

    @property
    def paths(self) -> list[str]:
        return [q.path for q in self.quantities]

    def describe(self) -> dict:
        out = {"quantities": [q.describe() for q in self.quantities]}
        Q = len(self.quantities)
        pairs = [{"paths": [self.quantities[a].path, self.quantities[b].path],
                  "coefficient": float(self.correlation[a, b])}
                 for a in range(Q) for b in range(a + 1, Q) if self.correlation[a, b] != 0.0]
        if pairs:
            out["correlation"] = pairs
        return out

    def draw(self, seed: int, start: int, stop: int) -> dict[str, np.ndarray]:
        """Values of samples ``start .. stop-1``: path -> array (stop-start,)."""
        U = _uniforms(self, seed, np.arange(start, stop, dtype=np.uint64))
        if np.any(self.correlation != np.eye(len(self.quantities))):
            return values_at(self, special.ndtri(U))
        # uncorrelated: the uniforms themselves, not Φ(Φ⁻¹(U)) (no round trip)
        return {q.path: q.from_score(special.ndtri(U[k]), U[k]) for k, q in enumerate(self.quantities)}


def _uniforms(spec: Dispersions, seed: int, index: np.ndarray) -> np.ndarray:
    """The uniform streams (Q, n) of samples ``index``, one per quantity."""
    return np.stack([uniform_stream(seed, q.path, index) for q in spec.quantities])


def scores(spec: Dispersions, seed: int, index: np.ndarray) -> np.ndarray:
    """Independent standard normal scores (Q, n) of samples ``index`` of
    the stream ``seed``: the coordinates of the samples in the standard
    normal space the dispersions are mapped from (before the correlation)."""
    return special.ndtri(_uniforms(spec, seed, np.asarray(index, dtype=np.uint64)))


def values_at(spec: Dispersions, u: np.ndarray) -> dict[str, np.ndarray]:
    """Values (path -> (n,)) at points ``u`` (Q, n) of the standard normal
    space: the map of :meth:`Dispersions.draw`, for any point (e.g. one
    on a sphere of given reliability index)."""
    z = np.linalg.cholesky(spec.correlation) @ u
    return {q.path: q.from_score(z[k], special.ndtr(z[k])) for k, q in enumerate(spec.quantities)}


def uniform_stream(seed: int, path: str, index: np.ndarray) -> np.ndarray:
    """Numbers ``index`` of the uniform (0, 1) stream of ``path`` under
    ``seed``: SplitMix64 seeded by a hash of (seed, path), outputs mapped to
    the 53-bit grid offset by half a step (never 0 or 1: in [2**-54, 1 - 2**-53])."""
    digest = hashlib.blake2b(f"{int(seed)}\x00{path}".encode(), digest_size=8).digest()
    state = np.uint64(int.from_bytes(digest, "little"))
    with np.errstate(over="ignore"):
        z = state + (np.asarray(index, dtype=np.uint64) + np.uint64(1)) * _GOLDEN
        z = (z ^ (z >> np.uint64(30))) * _M1
        z = (z ^ (z >> np.uint64(27))) * _M2
        z = z ^ (z >> np.uint64(31))
    u = ((z >> np.uint64(11)).astype(np.float64) + 0.5) * 2.0 ** -53
    # the top integer's midpoint 1 - 2**-54 rounds to 1.0 (a normal draw of
    # inf): keep it on the grid's last float below 1
    return np.minimum(u, 1.0 - 2.0 ** -53)


# --------------------------------------------------------------------------
# validation


def parse(problem, fail) -> Dispersions | None:
    """The problem's ``[dispersions]`` as :class:`Dispersions` (None when it
    has none); ``fail(path, message)`` raises the problem error."""
    raw = getattr(problem, "dispersions", None)
    if raw is None:
        return None
    if not isinstance(raw, dict):
        fail("dispersions", "must be a table of \"key path\" = {distribution = ...}")
    leaves = numeric_leaves(problem_data(problem))
    quantities: list[Quantity] = []
    for key, spec in raw.items():
        if key in SECTION_KEYS:
            continue
        quantities += _quantities(key, spec, leaves, problem, fail)
    if not quantities:
        fail("dispersions", "disperses no key path")
    seen: dict[str, str] = {}
    for q in quantities:
        if q.path in seen:
            fail(f'dispersions."{q.source}"', f"disperses {q.path} again (also by \"{seen[q.path]}\")")
        seen[q.path] = q.source
    samples = _integer(raw, "samples", DEFAULT_SAMPLES, 1, fail, int(limits.SAMPLES.value))
    seed = _integer(raw, "seed", DEFAULT_SEED, 0, fail, 2 ** 63 - 1)
    corr = _correlation(raw.get("correlation", []), [q.path for q in quantities], fail)
    return Dispersions(tuple(quantities), corr, samples, seed)


def _integer(raw, key, default, least, fail, most) -> int:
    v = raw.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or v < least:
        fail(f"dispersions.{key}", f"must be an integer >= {least} (got {v!r})")
    if v > most:
        fail(f"dispersions.{key}", "asks for " + limits.too_many(v, limits.SAMPLES) if key == "samples"
             else f"must be at most {most} (got {v})")
    return v


def _quantities(key, spec, leaves, problem, fail) -> list[Quantity]:
    where = f'dispersions."{key}"'
    if not isinstance(spec, dict):
        fail(where, "must be a table with a distribution (e.g. {distribution = \"normal\", "
                    "sigma = 0.1})")
    spec = dict(spec)
    per_strapon = spec.pop("per_strapon", False)
    if not isinstance(per_strapon, bool):
        fail(f"{where}.per_strapon", f"must be true or false (got {per_strapon!r})")
    name = spec.pop("distribution", None)
    if name not in DISTRIBUTIONS:
        fail(f"{where}.distribution",
             f"must be one of {', '.join(repr(d) for d in DISTRIBUTIONS)} (got {name!r})")
    keys = DISTRIBUTIONS[name]
    for k in spec:
        if k not in keys["required"] | keys["optional"]:
            hint = did_you_mean(k, sorted(keys["required"] | keys["optional"]), cutoff=0.6)
            fail(f"{where}.{k}", f"unknown key for a {name} distribution{hint}")
    for k in sorted(keys["required"]):
        if k not in spec:
            fail(f"{where}.{k}", f"missing: a {name} distribution needs "
                                 f"{', '.join(sorted(keys['required']))}")
    for k, v in spec.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            fail(f"{where}.{k}", f"must be a finite number (got {v!r})")
    if per_strapon:
        base = key
        paths = [f"{base}.{j}" for j in range(problem.strapons.count)]
        if not key.startswith("strapons.") or any(p not in leaves for p in paths) or \
                f"{base}.{problem.strapons.count}" in leaves:
            fail(f"{where}.per_strapon", f"'{key}' is not a per-strap-on list (one of "
                                         f"{', '.join('strapons.' + k for k in _per_strapon_keys())})")
    else:
        if key not in leaves:
            hint = did_you_mean(key, leaves)
            if any(p.startswith(key + ".") for p in leaves):
                hint = " (it is a list: name one entry, e.g. '" + key + ".0'" + \
                       (", or set per_strapon = true" if key.startswith("strapons.") else "") + ")"
            fail(where, f"'{key}' is not a numeric key of this problem{hint}")
        paths = [key]
    out = []
    for path in paths:
        q = Quantity(path, key, name, mean=float(spec.get("mean", leaves[path]))
                     if name != "uniform" else math.nan,
                     sigma=float(spec.get("sigma", math.nan)),
                     low=float(spec.get("low", math.nan)), high=float(spec.get("high", math.nan)))
        _check_parameters(q, where, fail)
        out.append(q)
    return out


def _check_parameters(q: Quantity, where: str, fail) -> None:
    if q.distribution in ("normal", "truncated_normal") and not q.sigma > 0:
        fail(f"{where}.sigma", f"must be > 0 (got {q.sigma:g})")
    if q.distribution == "truncated_normal" and q.sigma > limits.SCALE.value:
        # bounded samples, but a spread beyond every magnitude of a problem is a typing error
        fail(f"{where}.sigma", limits.out_of_range(q.sigma, 0.0, limits.SCALE.value, limits.SCALE))
    if q.distribution in ("uniform", "truncated_normal") and not q.high > q.low:
        fail(f"{where}.high", f"must be greater than low ({q.low:g}; got {q.high:g})")


def _per_strapon_keys():
    return list(PER_STRAPON_DEFAULTS)


def _correlation(entries, paths: list[str], fail) -> np.ndarray:
    Q = len(paths)
    C = np.eye(Q)
    if not isinstance(entries, list):
        fail("dispersions.correlation", "must be an array of tables [[dispersions.correlation]]")
    for n, e in enumerate(entries):
        where = f"dispersions.correlation[{n}]"
        if not isinstance(e, dict):
            fail(where, "needs exactly the keys paths = [\"a\", \"b\"] and coefficient")
        for key in e:
            if key not in ("paths", "coefficient"):
                fail(f"{where}.{key}", f"unknown key '{key}'; a correlation has exactly the keys "
                                       "paths = [\"a\", \"b\"] and coefficient")
        if set(e) != {"paths", "coefficient"}:
            missing = " and ".join(k for k in ("paths", "coefficient") if k not in e)
            fail(where, f"needs {missing} (a correlation has exactly the keys paths = [\"a\", \"b\"] "
                        "and coefficient)")
        pair, rho = e["paths"], e["coefficient"]
        if not isinstance(pair, list) or len(pair) != 2 or pair[0] == pair[1]:
            fail(f"{where}.paths", "must name two different dispersed quantities")
        for p in pair:
            if p not in paths:
                fail(f"{where}.paths", f"'{p}' is not dispersed (dispersed: {', '.join(paths)})")
        if isinstance(rho, bool) or not isinstance(rho, (int, float)) or not -1 < rho < 1:
            fail(f"{where}.coefficient", f"must be a number strictly between -1 and 1 (got {rho!r})")
        a, b = paths.index(pair[0]), paths.index(pair[1])
        C[a, b] = C[b, a] = float(rho)
    if Q and np.linalg.eigvalsh(C).min() <= 1e-12:
        fail("dispersions.correlation", "the coefficients do not form a valid (positive definite) "
                                        "correlation matrix")
    return C


__all__ = ["DISTRIBUTIONS", "Dispersions", "Quantity", "parse", "uniform_stream"]
