"""Shared fixtures: bundled problems and variants of them as dicts."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import tomlkit

matplotlib.use("Agg")

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


def problem_dict(name: str) -> dict:
    """A bundled problem file as a dict."""
    with open(PROBLEMS / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def assert_figure(path: Path) -> None:
    """``path`` is a PNG image that draws something: it decodes, and it has
    more than the background colour (a blank or truncated file fails)."""
    import matplotlib.image

    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and min(image.shape[:2]) >= 200, image.shape
    colours = np.unique(image.reshape(-1, image.shape[2]), axis=0)
    assert len(colours) > 10, f"{path.name} is nearly blank ({len(colours)} colours)"


def to_toml(data: dict) -> str:
    """A problem dict as TOML text (tomlkit: inf, nested tables, arrays of tables)."""
    return tomlkit.dumps(data)


def variant(name: str, changes: dict) -> "designer.Problem":  # noqa: F821
    """A bundled problem with some keys replaced (``{"strapons.count": 3}``;
    ``None`` deletes a key)."""
    from designer import problem_from_dict

    data = copy.deepcopy(problem_dict(name))
    for path, value in changes.items():
        node = data
        *parents, last = path.split(".")
        for part in parents:
            node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
        if value is None:
            node.pop(last, None)
        elif isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return problem_from_dict(data, source=f"{name}.toml (variant)")


@pytest.fixture(scope="session")
def example1():
    """Simulations of the three Example 1 cases, by case number."""
    import designer

    return {c: designer.simulate(designer.load_problem(PROBLEMS / f"config-a-example1-case{c}.toml"))
            for c in (1, 2, 3)}


def interrupted_montecarlo(problem, folder: Path, samples: int, block: int = 100) -> Path:
    """Run a Monte Carlo with a checkpoint in ``folder`` and stop it (as a
    Ctrl-C would) after two blocks; returns the checkpoint left behind."""
    import designer

    arrived = []

    def stop_after_two(k):
        arrived.append(k)
        if len(arrived) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        designer.montecarlo(problem, samples=samples, block=block, worst=0, checkpoint=folder,
                            progress=stop_after_two)
    return folder / ".montecarlo-checkpoint.npz"


def interrupted_envelope(problem, folder: Path, monkeypatch) -> Path:
    """Run an envelope with a checkpoint in ``folder`` in blocks of 40 cases
    and stop it at its third sweep block; returns the checkpoint path.
    The evaluator is restored afterwards; ``BLOCK`` stays 40 for the resume."""
    import designer
    from designer.batch.evaluator import BatchEvaluator
    from designer.studies import envelope as envelope_module

    monkeypatch.setattr(envelope_module, "BLOCK", 40)
    original = BatchEvaluator.evaluate
    calls = {"n": 0}

    def interrupted(self, values, **kw):
        if isinstance(values, dict):  # a sweep block (continuations pass parameter matrices)
            calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return original(self, values, **kw)

    monkeypatch.setattr(BatchEvaluator, "evaluate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        designer.envelope(problem, checkpoint=folder, progress=False)
    monkeypatch.setattr(BatchEvaluator, "evaluate", original)
    return folder / envelope_module.CHECKPOINT_NAME
