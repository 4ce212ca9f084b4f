"""Warnings of numpy and SALib (issue 28, section 3): caught, and reported
once with what they mean for the result; none escapes to the console."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from designer.results.notices import UNKNOWN, caught

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def test_a_warning_raised_many_times_is_one_note_with_its_meaning():
    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        with caught("lib", {"power of 2": "use a power of 2"}) as notes:
            for _ in range(14):
                warnings.warn("n should be a power of 2")
            warnings.warn("something else", RuntimeWarning)
    assert escaped == []
    assert notes == ["lib warned 14 times: n should be a power of 2 (UserWarning); use a power of 2",
                     f"lib warned: something else (RuntimeWarning); {UNKNOWN}"]


def test_sobol_study_off_a_power_of_two_reports_salib_once(capsys):
    """SALib warns that Sobol' points need N a power of 2 (the API takes any
    N; the command line only powers of 2): the note is in the document's
    warnings, printed once, and no warning escapes."""
    import designer
    from designer.studies.sensitivity import sensitivity_lines, sobol_indices

    problem = designer.load_problem(PROBLEMS / "config-a-thruster-montecarlo.toml")
    with warnings.catch_warnings(record=True) as escaped:
        warnings.simplefilter("always")
        out = sobol_indices(problem, 12, seed=1)
    assert [str(w.message) for w in escaped] == []
    salib = [w for w in out["warnings"] if w.startswith("SALib")]
    assert len(salib) == 1 and "power of 2" in salib[0] and "bootstrap intervals" in salib[0], salib
    text = "\n".join(sensitivity_lines(out))
    assert text.count("SALib warned") == 1


def test_crossing_between_samples_nanoseconds_apart_warns_nothing():
    """The batch evaluator's root of a crossing from three samples a few ns
    apart (the poorly conditioned fit numpy's RankWarning came from, 14
    times in a four-strap-on envelope): a root in the interval, no warning."""
    from designer.batch.evaluator import _roots

    t = np.array([[0.0, 1e-9, 2e-9, 3e-9, 5e-9],  # crossing between samples 1 and 2
                  [0.0, 1e-9, 2e-9, 2e-9 + 1e-18, 5e-9]])  # between two samples 1e-18 s apart
    d = np.array([[1.0, 0.5, -0.5, -0.6, -1.0],
                  [1.0, 0.5, 0.1, -0.1, -1.0]])[:, :, None]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        roots = _roots(t, d, np.array([0, 1]), np.array([0, 0]), np.array([1, 2]))
    assert 1e-9 <= roots[0] <= 2e-9 and abs(roots[0] - 1.5e-9) < 1e-10
    assert 2e-9 <= roots[1] <= 2e-9 + 1e-18
