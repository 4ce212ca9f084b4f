"""Subset simulation with an honest coefficient of variation (Au & Beck,
"Estimation of small failure probabilities in high dimensions by subset
simulation", Probab. Eng. Mech. 16, 2001; docs/reliability.md).

P(g(U) < 0), U standard normal, is the product of conditional
probabilities of nested levels {g <= b_1} ⊃ {g <= b_2} ⊃ ... ⊃ {g < 0}.
Each level's samples are Markov chains started from the previous level's
samples below its threshold; the proposal is the conditional normal of
Papaioannou et al. (Probab. Eng. Mech. 41, 2015): u' = ρ u + √(1 − ρ²) ξ,
which keeps the standard normal law, accepted when g(u') stays in the
level, ρ adapted per level towards an acceptance rate of 0.44.

Written here rather than taken from OpenTURNS's ``SubsetSampling`` for two
properties an interval that keeps its promise needs, which that class does
not give (measured: 23 of 40 of its 95 % intervals held the truth):

* **The chain correlation in the CoV.** Samples of one chain are not
  independent; the level's CoV is δ_i² = (1 − p_i)/(N p_i) (1 + γ_i), with
  γ_i from the indicator's autocorrelation along the chains (Au & Beck
  2001, Eq. 29). The levels are correlated too (each starts from the one
  before), so the estimate's CoV is taken between Au & Beck's lower bound
  √Σδ_i² and the upper Σδ_i (:func:`level_cov`), and its 95 % interval is
  log-normal with that CoV (the estimate of a product is skewed).
* **Ties.** A level's probability is the fraction of its samples *at or
  below* the threshold, counted, not the nominal p0: on a plateau (many
  separations share one least clearance, the gap at release) the count can
  be far from N p0, and assuming p0 biases the product. A threshold that
  cannot move below a plateau is lowered to the largest value under it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

P0 = 0.1
"""Nominal conditional probability of each level."""
MAX_LEVELS = 20
TARGET_ACCEPTANCE = 0.44
ADAPT_STEPS = 2
"""Steps of each level after which the proposal is tuned (then held fixed:
an adaptation all along would make the chains' correlation, which the CoV
counts, that of a changing kernel)."""


@dataclass
class SubsetResult:
    """One subset simulation.

    Attributes
    ----------
    probability : float
    cov : float
        From each level's δ_i (the chain correlation included), the levels
        correlated by 1/2 (:func:`level_cov`).
    ci95 : (float, float)
        Log-normal 95 % interval.
    evaluations : int
    levels : list of dict
        Per level: ``threshold``, ``probability``, ``cov``, ``gamma``,
        ``acceptance``, ``rho``.
    status : str
        ``"ok"`` or ``"unreliable"``.
    reason : str or None
    """

    probability: float
    cov: float
    ci95: tuple[float, float]
    evaluations: int
    levels: list = field(default_factory=list)
    status: str = "ok"
    reason: str | None = None


def lognormal_interval(p: float, cov: float, z: float = 1.959964) -> tuple[float, float]:
    """95 % interval of an estimate p with coefficient of variation ``cov``,
    log-normal (σ² = ln(1 + cov²))."""
    if p <= 0 or not math.isfinite(cov):
        return (0.0, math.inf if not math.isfinite(cov) else 0.0)
    s = math.sqrt(math.log1p(cov * cov))
    return (p * math.exp(-z * s), p * math.exp(z * s))


def level_cov(deltas: list[float]) -> float:
    """CoV of the product of the levels' estimates from each level's δ_i.

    Au & Beck's √Σδ_i² treats the levels as independent, but each level's
    chains start from the level before: the estimates are positively
    correlated and that CoV is a lower bound (Σδ_i, all levels fully
    correlated, the upper one). Measured on the known-probability limit
    states (benchmarks/known_probability.py) the lower bound's 95 %
    intervals held the truth 85-92 % of the time; designer takes the
    levels as correlated by 1/2, δ² = Σδ_i² + Σ_{i<j} δ_i δ_j, between the
    two bounds."""
    d = np.asarray(deltas, dtype=float)
    if not np.all(np.isfinite(d)):
        return math.inf
    return float(math.sqrt(np.sum(d * d) + 0.5 * (np.sum(d) ** 2 - np.sum(d * d))))


def chain_gamma(indicator: np.ndarray, p: float) -> float:
    """Au & Beck's γ of one level: ``indicator`` (chains, length) of the
    next level's event along each chain, ``p`` its mean."""
    nc, ns = indicator.shape
    N = nc * ns
    I = indicator.astype(float)
    r0 = p * (1 - p)
    if r0 <= 0 or ns < 2:
        return 0.0
    gamma = 0.0
    for tau in range(1, ns):
        r = float(np.sum(I[:, :ns - tau] * I[:, tau:])) / (N - tau * nc) - p * p
        gamma += 2.0 * (1.0 - tau * nc / N) * r / r0
    return max(gamma, 0.0)


def subset_simulation(g: Callable[[np.ndarray], np.ndarray], dim: int, *, samples: int = 10_000,
                      seed: int = 0, p0: float = P0, max_levels: int = MAX_LEVELS) -> SubsetResult:
    """Estimate P(g(U) < 0), U ~ N(0, I_dim).

    Parameters
    ----------
    g : callable
        ``g(U)`` for points (n, dim) -> (n,); called on whole blocks.
    samples : int
        Samples per level, N (N p0 chains of 1/p0 states each).
    seed : int
    p0 : float
    max_levels : int
    """
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((samples, dim))
    y = np.asarray(g(u), dtype=float)
    calls = samples
    n_seeds = max(1, int(round(samples * p0)))
    chain = int(math.ceil(samples / n_seeds))
    levels: list[dict] = []
    probability = 1.0
    chains_of_level: np.ndarray | None = None  # (n_seeds, chain) indices of the level's samples
    threshold = math.inf
    rho = 0.8
    for _ in range(max_levels):
        order = np.sort(y)
        b = order[n_seeds - 1]
        if b < 0.0:
            b = 0.0  # the last level: the failure event itself
        elif np.mean(y <= b) > 2.0 * p0 and np.any(y < b):
            b = float(y[y < b].max())  # a plateau at b: the level just under it
        if b >= threshold:
            # a plateau at the threshold: lower it to the largest value below
            under = y[y < threshold]
            if not len(under):
                return SubsetResult(probability, math.inf, (0.0, math.inf), calls, levels, "unreliable",
                                    f"no sample below the level {threshold:.6g}: the limit state is "
                                    "flat there, the chains cannot move on")
            b = float(under.max())
        final = b <= 0.0
        inside = (y < 0.0) if final else (y <= b)
        p = float(inside.mean())
        if chains_of_level is None:
            gamma = 0.0
        else:
            gamma = chain_gamma(inside[chains_of_level], p)
        delta2 = (1.0 - p) / (len(y) * p) * (1.0 + gamma) if p > 0 else math.inf
        levels.append({"threshold": 0.0 if final else float(b), "probability": p,
                       "cov": math.sqrt(delta2), "gamma": gamma, "rho": rho})
        probability *= p
        if final or p == 0.0:
            break
        threshold = b
        # the next level: chains from the samples in this one
        idx = np.flatnonzero(inside)
        pick = rng.choice(idx, size=n_seeds, replace=len(idx) < n_seeds)
        cur_u, cur_y = u[pick].copy(), y[pick].copy()
        states_u = [cur_u.copy()]
        states_y = [cur_y.copy()]
        accepted = 0
        for _step in range(chain - 1):
            cand = rho * cur_u + math.sqrt(1.0 - rho * rho) * rng.standard_normal(cur_u.shape)
            cy = np.asarray(g(cand), dtype=float)
            calls += len(cand)
            ok = cy <= threshold
            accepted += int(ok.sum())
            cur_u[ok], cur_y[ok] = cand[ok], cy[ok]
            states_u.append(cur_u.copy())
            states_y.append(cur_y.copy())
            if _step < ADAPT_STEPS:  # tuned on the level's first steps, then held
                rho = _adapted(rho, float(ok.mean()))
        acceptance = accepted / max(1, n_seeds * (chain - 1))
        levels[-1]["acceptance"] = acceptance
        u = np.stack(states_u, axis=1).reshape(-1, dim)[:samples]
        y = np.stack(states_y, axis=1).reshape(-1)[:samples]
        chains_of_level = np.arange(n_seeds * chain).reshape(n_seeds, chain)
        chains_of_level = chains_of_level[:, :chain] if n_seeds * chain == samples else \
            _chains_within(n_seeds, chain, samples)
    else:
        cov = level_cov([lv["cov"] for lv in levels])
        return SubsetResult(probability, cov, lognormal_interval(probability, cov),
                            calls, levels, "unreliable", f"the failure level was not reached in "
                            f"{max_levels} levels")
    cov = level_cov([lv["cov"] for lv in levels])
    status, reason = "ok", None
    if probability == 0.0:
        status, reason = "unreliable", "no failing sample at the last level"
    return SubsetResult(probability, cov, lognormal_interval(probability, cov), calls, levels, status, reason)


def _adapted(rho: float, acceptance: float) -> float:
    """The proposal's correlation after a step of all chains with this
    acceptance rate: its spread σ = √(1 − ρ²) scaled by
    exp(acceptance − 0.44) (Papaioannou et al. 2015, who adapt per group of
    chains; here per step of all of them), σ kept in [0.05, 1]."""
    sigma = math.sqrt(1.0 - rho * rho) * math.exp(acceptance - TARGET_ACCEPTANCE)
    sigma = min(max(sigma, 0.05), 1.0)
    return math.sqrt(1.0 - sigma * sigma)


def _chains_within(n_seeds: int, chain: int, samples: int) -> np.ndarray:
    """Chain index table when N is not a multiple of the chain count: the
    samples kept are the first ``samples`` of the chain-major order, so
    the last chain is cut short (its missing entries repeat its last)."""
    table = np.arange(n_seeds * chain).reshape(n_seeds, chain)
    return np.minimum(table, samples - 1)


__all__ = ["SubsetResult", "chain_gamma", "lognormal_interval", "subset_simulation"]
