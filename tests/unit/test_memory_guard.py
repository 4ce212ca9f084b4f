"""The memory guard (issue 16 item 4): a study whose result arrays would not
fit in the memory available is refused (ProblemError, exit 2) before any
work, instead of a MemoryError half way."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

import designer
from designer.errors import ProblemError
from designer.problem.load import problem_from_dict
from designer.studies import memory
from designer.studies import montecarlo as mc

REPO = Path(__file__).resolve().parents[2]


def test_require_compares_twice_the_arrays_with_the_memory_available():
    memory.require(1e9, "x", "k", "f.toml", available=int(2e9))  # exactly fits
    with pytest.raises(ProblemError) as info:
        memory.require(1e9 + 1, "1000 things", "dispersions.samples", "f.toml", available=int(2e9))
    assert info.value.path == "dispersions.samples" and "1000 things" in info.value.message
    assert "1.86 GiB of memory available" in info.value.message  # 2e9 / 2**30


def test_montecarlo_is_refused_before_building_anything(monkeypatch):
    problem = problem_from_dict(tomllib.loads(
        (REPO / "problems" / "config-a-thruster-montecarlo.toml").read_text(encoding="utf-8")))
    monkeypatch.setattr(memory, "available_bytes", lambda: 10_000_000)  # 10 MB

    def no_engine(*args, **kwargs):
        raise AssertionError("started an engine before the memory guard")

    monkeypatch.setattr(mc.Engine, "choose", no_engine)
    # 200,000 samples of at least 10 columns at 20 bytes, twice: 80 MB > 10 MB
    with pytest.raises(ProblemError) as info:
        designer.montecarlo(problem, samples=200_000)
    assert info.value.path == "dispersions.samples"


def test_montecarlo_samples_beyond_the_limit_are_a_problem_error():
    problem = problem_from_dict(tomllib.loads(
        (REPO / "problems" / "config-a-thruster-montecarlo.toml").read_text(encoding="utf-8")))
    with pytest.raises(ProblemError) as info:
        designer.montecarlo(problem, samples=10 ** 12)
    assert "1,000,000" in info.value.message
