"""Modes as data in the batch evaluator (issue 25, docs/architecture.md):
one compiled step, observe, jump and right-hand side per model structure
and set of observed channels, whatever the cases' release orders and
spring contact events, and each case's result its own.

A three-strap-on ring (Configuration A's core and strap-ons, the springs of
config-a-springs) released by two springs per strap-on, with per-strap-on
release delays and spring forces dispersed: the cases pass their releases
in every one of the 3! orders, each with its own contact sequence. Before, the evaluator compiled one
step per segment's mode (131 libraries for 200 such cases of the
two-strap-on spring problem).
"""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.batch.evaluator import BatchEvaluator, _debounced, _events_converged
from tests.conftest import variant

N = 3
STEP = 0.0125  # s, the step the evaluator chooses for config-a-springs


def _ring():
    return variant("config-a-springs", {"strapons.count": N, "problem.duration": 1.0,
                                        "clearance.criteria": ["zone"]})


def _cases(k: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    values = {f"strapons.release_delay.{j}": rng.uniform(0.0, 0.03, k) for j in range(N)}
    values.update({f"strapons.spring_force_factor.{j}": rng.uniform(0.9, 1.1, k) for j in range(N)})
    return values


def _orders(values: dict, k: int) -> int:
    delays = np.column_stack([values[f"strapons.release_delay.{j}"] for j in range(N)])
    return len({tuple(np.argsort(delays[i])) for i in range(k)})


def test_compiled_functions_do_not_grow_with_event_orders():
    problem = _ring()
    k = 24
    values = _cases(k, 1)
    assert _orders(values, k) == 6  # every release order in the batch: the test means something
    ev = BatchEvaluator(problem, step=STEP, core_moment=True)
    ev.evaluate(values)
    built = sorted(key[1] for key in ev._calls if key[0] == "native")
    # rhs, observe, jump and one step (one number of samples per step)
    assert built == ["jump", "observe", "rhs", "step"]
    assert ev.passes >= 2  # the contact events were located: several plans per case


def test_each_case_is_its_own_whatever_the_batch():
    """A case's result does not depend on the other cases of its batch:
    evaluated among 12 cases of other release orders and alone, its
    minima and their times agree to rounding (1e-12 m, 1e-12 s), so the
    modes that other cases pass through never leak into it."""
    problem = _ring()
    k = 12
    values = _cases(k, 2)
    together = BatchEvaluator(problem, step=STEP, core_moment=True).evaluate(values)
    for i in (0, 5, 11):
        alone = BatchEvaluator(problem, step=STEP, core_moment=True).evaluate(
            {p: v[i:i + 1] for p, v in values.items()})
        np.testing.assert_allclose(alone.min_clearance["zone"][0], together.min_clearance["zone"][i],
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(alone.min_time["zone"][0], together.min_time["zone"][i],
                                   rtol=0, atol=1e-12)



def test_memory_bounded_chunks_change_no_result(monkeypatch):
    """Chunks cut small by the memory bound (:data:`CHUNK_BYTES`) give
    the same results, bit for bit, as one chunk: each case is integrated
    alone by the same compiled functions, only more calls are made (the
    bound kept a twelve-strap-on Monte Carlo's block under 1.4 GB, where
    one chunk of 4,096 cases asked 9.5 GB)."""
    import designer.batch.evaluator as evaluator_module
    problem = _ring()
    k = 40
    values = _cases(k, 3)
    one = BatchEvaluator(problem, step=STEP, core_moment=True).evaluate(values)
    monkeypatch.setattr(evaluator_module, "CHUNK_BYTES", 1.0)  # every chunk at its floor
    sizes = []
    run_padded = BatchEvaluator._run_padded

    def spy(self, group, P, h):
        sizes.append(len(P))
        return run_padded(self, group, P, h)

    monkeypatch.setattr(BatchEvaluator, "_run_padded", spy)
    cut = BatchEvaluator(problem, step=STEP, core_moment=True).evaluate(values)
    assert max(sizes) == 32  # the floor: the 40 cases were cut
    for name in one.min_clearance:
        np.testing.assert_array_equal(cut.min_clearance[name], one.min_clearance[name])
        np.testing.assert_array_equal(cut.min_time[name], one.min_time[name])
    np.testing.assert_array_equal(cut.core_moment_peak, one.core_moment_peak)

@pytest.mark.slow
def test_asynchronous_springs_agree_with_the_simulator():
    """Cases of different release orders against the single-case simulator
    (DOP853 with located events): the minimum zone clearance of each
    strap-on to 1e-4 m, the batch's agreement bound (tests/integration/test_batch.py).
    Slow from an empty cache (the three-strap-on simulator is compiled for
    it alone, 40 s); in CI, test_batch.py's asynchronous thruster and
    spring cases against the simulator and the case-by-case test above
    cover it."""
    problem = _ring()
    k = 4
    values = _cases(k, 3)
    res = BatchEvaluator(problem, step=STEP, core_moment=True).evaluate(values)
    for i in range(k):
        s = designer.simulate(problem, estimate_error=False, check_completion=False,
                              values={p: float(v[i]) for p, v in values.items()}).summary
        ref = np.array([e["min_clearance"]["zone"] for e in s["strapons"] if e["separating"]])
        assert np.abs(res.min_clearance["zone"][i] - ref).max() <= 1e-4


def test_sign_noise_at_a_located_instant_is_no_contact_change():
    """A ring whose springs all let go at one instant: later passes put
    segment boundaries on that instant, where δ is zero to rounding, and
    its sign noise made "on" changes that kept a spring pulling (a six-
    and a nine-strap-on ring collided by 1.7 m in the batch, 0.1 m clear
    in the simulator). Changes of one spring within EVENT_TIME_TOL are one
    change, or none when they return to where they started; the order of
    simultaneous changes of different springs does not matter."""
    t = 0.0879806751
    noisy = [(t, 3, 0, False), (t + 1e-13, 3, 0, True), (t + 2e-13, 3, 0, False),
             (t, 5, 1, False), (t + 1e-13, 5, 1, True), (t + 3e-13, 5, 1, False), (0.5, 5, 1, True)]
    assert _debounced(noisy) == [(t, 3, 0, False), (t, 5, 1, False), (0.5, 5, 1, True)]
    assert _debounced([(t, 2, 0, False), (t + 5e-10, 2, 0, True)]) == []  # back where it was
    a = [[(t, 1, 0, False), (t + 1e-15, 2, 0, False)]]
    b = [[(t + 1e-15, 1, 0, False), (t, 2, 0, False)]]  # the same changes, ties in another order
    assert _events_converged(a, b)
    assert not _events_converged(a, [[(t, 1, 0, False), (t, 2, 0, True)]])
