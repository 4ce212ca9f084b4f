"""Sobol indices of the clearance and of contact (``--sobol``)."""

from __future__ import annotations

import copy

import pytest

from designer.problem.load import problem_from_dict
from designer.studies.sensitivity import sobol_indices
from tests.conftest import problem_dict


def _problem(dispersions: dict):
    data = copy.deepcopy(problem_dict("config-a-thruster-montecarlo"))
    data["dispersions"] = {"samples": 100, "seed": 5, **dispersions}
    return problem_from_dict(data, source="x.toml")


TAIL_OFF = {"strapons.thrust.magnitude": {"distribution": "uniform", "low": 0.0, "high": 35.0e3}}


def test_a_single_quantity_holds_all_the_variance():
    """With the tail-off the only dispersed quantity, the clearance's
    variance is all its own: S1 = ST = 1 (to the estimators' intervals,
    about 0.1 with N = 256)."""
    s = sobol_indices(_problem(TAIL_OFF), 256, seed=1)
    entry = s["min_clearance"]["strapons.thrust.magnitude"]
    for key in ("S1", "ST"):
        assert entry[key] == pytest.approx(1.0, abs=max(2 * entry[f"{key}_conf"], 0.05))
    assert s["separations"] == 256 * 3


def test_an_inert_quantity_gets_no_share():
    """The strap-ons' release asynchrony of 1 µs moves nothing at the
    clearance's resolution: its total index is zero within its interval,
    and the tail-off keeps the variance."""
    inert = {"strapons.release_delay": {"distribution": "uniform", "low": 0.0, "high": 1e-6,
                                        "per_strapon": True}}
    s = sobol_indices(_problem({**TAIL_OFF, **inert}), 256, seed=2)["min_clearance"]
    for j in (0, 1):
        delay = s[f"strapons.release_delay.{j}"]
        assert abs(delay["ST"]) <= max(2 * delay["ST_conf"], 1e-3)
    assert s["strapons.thrust.magnitude"]["ST"] > 0.9
