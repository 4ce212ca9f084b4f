"""The design NLP transcribes only the core and the released
representatives of a phase (designer.model.symmetry.phase_reduction); the
whole state follows as ``E x_kept + c``. That is exact only if the physics
agrees: in a ring symmetric under a turn the copies must move as their
representatives turned, in one symmetric under a mirror as their
representatives mirrored, and a strap-on not yet released must keep its
value before release. The simulator integrates every strap-on on
its own, so its states test both claims."""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.design.phases import phases_of
from designer.model.symmetry import orbits, phase_reduction
from designer.simulation.trajectory import compiled_model, integrate
from tests.conftest import PROBLEMS, variant

SIX = "six-strapon-spring-design"


def _simulated(name, values):
    cm = compiled_model(designer.load_problem(PROBLEMS / f"{name}.toml"))
    return cm.model, integrate(cm, cm.model.parameter_vector(values))


def _six(values):
    return _simulated(SIX, values)


@pytest.mark.parametrize("weak", [1.0, 0.9])
def test_simulated_states_are_embeddings_of_the_kept_ones(weak):
    """At 20 times inside every phase of the simulated separation, the
    whole state equals the embedding of its kept rows to 1e-12 m (m/s):
    the simulator integrates every strap-on in one state vector with shared
    steps, so copies differ by rounding only (1.2e-14 seen), while a turn
    the wrong way or a copy left out would be off by metres. With the nominal
    springs the ring is symmetric under a half turn (strap-ons 4-6 are
    copies of 1-3, 45 of 84 states kept once all are released); with
    strap-on 1's springs 10 % weaker it is not, and only the attached
    strap-ons are left out."""
    model, traj = _six({"strapons.spring_force_factor.0": weak})
    orbit = orbits(model, traj.p)
    assert [(orbit[j].r, orbit[j].turn) for j in (4, 5, 6)] == ([(1, 3), (2, 3), (3, 3)] if weak == 1.0 else
                                              [(4, 0), (5, 0), (6, 0)])
    sizes = []
    for ph in phases_of(traj):
        red = phase_reduction(model, orbit, ph.mode, model.initial_state())
        sizes.append(red.size)
        t = np.linspace(ph.start, ph.end, 22)[1:-1]
        x = traj.states(t)[0]  # (20, nx)
        embedded = (red.E @ red.project(x).T).T + red.c
        assert np.abs(embedded - x).max() <= 1e-12
    full = model.nx
    if weak == 1.0:
        assert sizes[0] == 6 + 13 and sizes[-1] == 6 + 3 * 13  # only 1, then 1-3 of 6
    else:
        assert sizes[0] == 6 + 2 * 13 and sizes[-1] == full  # 1 and 4, then every strap-on


def test_third_turn_copies_are_turned_the_right_way():
    """Configuration A's springs on a ring of three equal strap-ons, released
    together, is symmetric under turns of 120 deg: strap-on 2 is strap-on 1
    turned by +120 deg about X_C1 and strap-on 3 by +240 deg. A half turn
    cannot tell +180 deg from -180 deg; here a turn the wrong way would put
    strap-on 2 where strap-on 3 is (metres off). (The same model as
    tests/physics/test_invariants.py, so no new compilation.)"""
    cm = compiled_model(variant("config-a-springs", {"strapons.count": 3}))
    model = cm.model
    traj = integrate(cm, model.parameter_vector({}))
    orbit = orbits(model, traj.p)
    assert [(orbit[j].r, orbit[j].turn) for j in (1, 2, 3)] == [(1, 0), (1, 1), (1, 2)]
    for ph in phases_of(traj):
        red = phase_reduction(model, orbit, ph.mode, model.initial_state())
        x = traj.states(np.linspace(ph.start, ph.end, 12)[1:-1])[0]
        assert np.abs((red.E @ red.project(x).T).T + red.c - x).max() <= 1e-12
    assert red.size == 6 + 13


def test_a_mirror_pairs_the_strap_ons_on_either_side_of_a_weaker_one():
    """Strap-on 1's springs 10 % weaker leave no turn of the three-strap-on
    ring, but the plane through strap-on 1's axis still mirrors strap-on 2
    onto 3 (their springs and thrust lie in their own planes). The mirrored
    block (position and velocity reflected, the quaternion's x and y parts
    and the rates' x and y negated) matches the simulated strap-on 3 to
    1e-12; a spring point off the strap-ons' planes (0.2 m along X3) breaks
    the mirror, and the check on the model's equations sees it."""
    values = {"strapons.spring_force_factor.0": 0.9}
    cm = compiled_model(variant("config-a-springs", {"strapons.count": 3}))
    model = cm.model
    traj = integrate(cm, model.parameter_vector(values))
    orbit = orbits(model, traj.p)
    assert [(orbit[j].r, orbit[j].mirror) for j in (1, 2, 3)] == [(1, None), (2, None), (2, 0.0)]
    for ph in phases_of(traj):
        red = phase_reduction(model, orbit, ph.mode, model.initial_state())
        x = traj.states(np.linspace(ph.start, ph.end, 12)[1:-1])[0]
        assert np.abs((red.E @ red.project(x).T).T + red.c - x).max() <= 1e-12
    assert red.size == 6 + 2 * 13
    off = model.parameter_vector({**values, "mechanism.springs.0.core_point.2": 0.2})
    assert all(orbits(model, off)[j].r == j for j in (1, 2, 3))


def test_copies_are_kept_when_the_mode_treats_them_otherwise():
    """A phase whose flags differ between a strap-on and its image (a
    spring of strap-on 4 in contact while strap-on 1's has let go) is no
    longer symmetric: every released strap-on keeps its own states."""
    model, traj = _six({})
    orbit = orbits(model, traj.p)
    mode = np.array(phases_of(traj)[1].mode, dtype=float)  # 1, 2, 4, 5 released, in contact
    assert phase_reduction(model, orbit, mode, model.initial_state()).size == 6 + 2 * 13
    mode[model.modes.contact(4, 0)] = 0.0
    assert phase_reduction(model, orbit, mode, model.initial_state()).size == 6 + 4 * 13
