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


THRUSTERS = {
    "mechanism.thrusters.0.thrust": {"distribution": "normal", "sigma": 100.0},
    "mechanism.thrusters.1.thrust": {"distribution": "normal", "sigma": 300.0},
}
PAIR = [{"paths": ["mechanism.thrusters.0.thrust", "mechanism.thrusters.1.thrust"],
         "coefficient": 0.5}]


def test_correlated_quantities_are_one_group_whatever_their_order():
    """Two correlated thrust levels are one input (their block's index is
    that of the physical pair); the tail-off is another. Written in the
    other order in the file, the Sobol' columns change and so does the
    sampling noise, but the indices of the same physical groups agree
    within their intervals (the sum of both 95 % half-widths, about 0.3
    with N = 2048): they are indices of the quantities, not of Cholesky
    scores (which put a correlated pair's shared variance on whichever
    comes first)."""
    a = sobol_indices(_problem({**TAIL_OFF, **THRUSTERS, "correlation": PAIR}), 2048, seed=3)
    reordered = dict(reversed(list(THRUSTERS.items())))
    b = sobol_indices(_problem({**reordered, **TAIL_OFF, "correlation": PAIR}), 2048, seed=3)
    pair = "mechanism.thrusters.0.thrust + mechanism.thrusters.1.thrust"
    swapped = "mechanism.thrusters.1.thrust + mechanism.thrusters.0.thrust"
    assert set(a["min_clearance"]) == {"strapons.thrust.magnitude", pair}
    assert set(b["min_clearance"]) == {"strapons.thrust.magnitude", swapped}
    assert a["separations"] == 2048 * 4  # N (G + 2) with G = 2 groups, not Q = 3 quantities
    for name_a, name_b in ((pair, swapped), ("strapons.thrust.magnitude",) * 2):
        x, y = a["min_clearance"][name_a], b["min_clearance"][name_b]
        for key in ("S1", "ST"):
            assert abs(x[key] - y[key]) <= max(x[f"{key}_conf"] + y[f"{key}_conf"], 0.02)


def test_sobol_count_must_be_a_power_of_two(tmp_path, capsys):
    """``--sobol 100`` is refused on the command line (exit 2, nothing
    written): Saltelli's design keeps its balance only for N = 2^k."""
    from designer.cli import main
    from tests.conftest import PROBLEMS

    with pytest.raises(SystemExit) as stop:
        main(["montecarlo", str(PROBLEMS / "config-a-thruster-montecarlo.toml"), "--sobol", "100",
              "--out", str(tmp_path / "out")])
    assert stop.value.code == 2
    assert "power of 2" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
