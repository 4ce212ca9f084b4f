"""Numbers for people: every printed value with its unit, and a value below
the numerical noise of its quantity printed as 0 (docs/conventions.md §5,
"Numbers on the console").

The rule has two parts:

* a value whose magnitude is below the noise floor of its unit
  (:data:`NOISE`) is 0. The floors sit far above what rounding and the
  integrator leave (a symmetric ring's moments cancel to about 1e-13 N m,
  a body rate to about 1e-17 rad/s, the integration's position error is
  about 1e-9 m) and far below any value that matters;
* a difference against a bound (a requirement's margin, a condition's
  slack) within :data:`ROUNDING` of the bound, relative to bounds above 1,
  is 0: the design verification holds every condition to that tolerance,
  so a smaller difference is the solver's, not the design's.

Only what is printed is rounded so: the JSON files keep the computed
numbers.
"""

from __future__ import annotations

import math

NOISE: dict[str, float] = {
    "N m": 1e-6, "N": 1e-6, "N s": 1e-6, "J": 1e-6,
    "m": 1e-9, "m/s": 1e-9, "rad/s": 1e-9, "s": 1e-9, "deg": 1e-7,
}
"""Noise floor of each unit: a magnitude below it prints as 0. The moment
and force floors are the figures' (``designer.model.metrics.ZERO_MOMENT``,
``ZERO_FORCE``); lengths, speeds, rates and times are integrated to a
relative tolerance of 1e-12 and events located to about 1e-7 s, so 1e-9
is noise; 1e-7 deg is about 2e-9 rad. A unit not listed (a probability, a
count, a factor) has no floor: 1e-9 is a real probability."""

ROUNDING = 1e-6
"""A difference this small against a bound (relative to bounds above 1) is
on the bound: the verification's tolerance (docs/design.md)."""

def denoise(value: float, unit: str = "") -> float:
    """``value``, or 0.0 when its magnitude is below the floor of ``unit``
    (:data:`NOISE`); NaN and inf pass unchanged.

    Parameters
    ----------
    value : float
    unit : str
        The value's unit, as printed ("N m", "rad/s"; "" for none).

    Returns
    -------
    float
        Never ``-0.0``.
    """
    v = float(value)
    if not math.isfinite(v):
        return v
    floor = NOISE.get(unit, 0.0)
    return 0.0 if abs(v) < floor or v == 0.0 else v


def denoise_margin(margin: float, limit: float) -> float:
    """A difference against ``limit``, 0.0 when within :data:`ROUNDING`
    of it (relative, for limits above 1)."""
    m = float(margin)
    if math.isfinite(m) and abs(m) <= ROUNDING * max(1.0, abs(float(limit))):
        return 0.0
    return m


def number(value, unit: str = "", spec: str = ".4g", missing: str = "n/a") -> str:
    """``value`` as text with its unit: ``41.7572 N m``, ``0 N m``.

    Parameters
    ----------
    value : float, str or None
        A string is returned as it is; None is ``missing``.
    unit : str
        Appended after a space (nothing for ""), and the noise floor
        applied (:func:`denoise`).
    spec : str
        The format of the number (``.4g``, ``.4f``).
    missing : str
        The text of None.
    """
    if value is None:
        return missing
    if isinstance(value, str):
        return value
    text = plain(value, unit, spec, missing)
    return f"{text} {unit}" if unit else text


def plain(value, unit: str = "", spec: str = ".4g", missing: str = "n/a") -> str:
    """:func:`number` without the unit (a table whose header carries it),
    the same noise floor."""
    if value is None:
        return missing
    if isinstance(value, str):
        return value
    return format(denoise(value, unit), spec)


__all__ = ["NOISE", "ROUNDING", "denoise", "denoise_margin", "number", "plain"]
