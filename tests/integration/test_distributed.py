"""Every study on the distributed engine (issue 25, item 4).

On Dask workers an envelope's sweep and a multistart's starts give the
files of a run in this process byte for byte: the sweep's blocks are cut
by case index (never by worker) and the starts are collected in their
order, so neither the number of workers nor the order in which they
finish can show in a result. An envelope checkpoint written on one worker
resumes on two to the same result, and a worker of two threads runs its
tasks one at a time. One local cluster of two single-threaded workers is
shared by the tests (it takes seconds to start).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np
import pytest

import designer
from designer.cli import main
from designer.design.multistart import run_starts
from designer.problem.paths import editable_data
from designer.studies import envelope as envelope_module
from designer.studies.engine import Engine, run_blocks
from tests.conftest import to_toml, variant
from tests.integration.test_design import one_variable
from tests.integration.test_envelope import small_example2

SPRINGS = {  # config-a-springs-envelope in 9 x 11 cases of one scenario
    "scenarios": {"strapons.thrust.magnitude": [10.0e3]},
    "envelope.axes.0.points": 9,
    "envelope.axes.1.points": 11,
    "envelope.boundary_iterations": 4,
    "envelope.verify_points": 4,
    "envelope.max_shrink": 0,
}
BLOCK = 40
"""Cases per sweep block here (several blocks for the workers to share)."""


@pytest.fixture(scope="module")
def scheduler():
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        yield cluster.scheduler_address


@pytest.fixture
def blocks(monkeypatch):
    # the block size is chosen in this process and sent with the job
    monkeypatch.setattr(envelope_module, "BLOCK", BLOCK)


def _file(folder: Path, problem) -> str:
    path = folder / "problem.toml"
    path.write_text(to_toml(editable_data(problem)))
    return str(path)


def _sweep_arrays(folder: Path) -> dict:
    """The sweep's arrays at full precision, from its checkpoint (kept until the result is saved)."""
    with np.load(folder / envelope_module.CHECKPOINT_NAME, allow_pickle=False) as data:
        return {k: data[k].copy() for k in data.files if k != "__meta__"}


def _assert_same_arrays(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for k in a:
        same = (a[k] == b[k]) | (np.isnan(a[k]) & np.isnan(b[k]))
        assert a[k].dtype == b[k].dtype and same.all(), (k, np.flatnonzero(~same), a[k][~same], b[k][~same])


def test_envelope_on_two_workers_is_identical(tmp_path, scheduler, blocks):
    """The spring envelope swept on two workers writes the envelope.json of
    a sweep in this process byte for byte, from the same arrays to the
    last bit (every criterion's least clearance, its time and the first
    time below the margin, per case)."""
    problem = variant("config-a-springs-envelope", SPRINGS)
    runs = {}
    for name, engine in (("local", {}), ("dask", {"scheduler": scheduler})):
        folder = tmp_path / name
        result = designer.envelope(problem, checkpoint=folder, progress=False, **engine)
        runs[name] = (result, _sweep_arrays(folder))
        result.save(folder, figures=False)
    (local, local_sweep), (dask, dask_sweep) = runs["local"], runs["dask"]
    assert local_sweep["__done__"].shape == (3,) and local_sweep["__done__"].all()  # 40, 40, 19
    _assert_same_arrays(local_sweep, dask_sweep)
    text = (tmp_path / "local" / "envelope.json").read_bytes()
    assert text == (tmp_path / "dask" / "envelope.json").read_bytes()
    doc = json.loads(text)
    assert doc["cases"] == 99 and "box" in doc["specification"]
    assert 0 < doc["common_safe_fraction"] < 1  # a boundary to refine, a region to specify
    assert np.array_equal(local.min_clearance, dask.min_clearance)
    for c in local.by_criterion:
        assert np.array_equal(local.by_criterion[c], dask.by_criterion[c])
    assert dask.document["timing_s"]["sweep"] > 0  # timings in the result, not in the file


def test_envelope_command_on_a_running_cluster(tmp_path, scheduler, blocks):
    """``designer envelope --scheduler ADDRESS`` writes the files of the
    run in this process (Example 2 on a 9 x 9 grid); --workers and
    --scheduler together are a usage error (exit 2)."""
    path = _file(tmp_path, designer.problem_from_dict(small_example2(points=(9, 9))))
    common = ["envelope", path, "--no-figures", "--no-progress"]
    assert main([*common, "--out", str(tmp_path / "local")]) == 0
    assert main([*common, "--out", str(tmp_path / "dask"), "--scheduler", scheduler]) == 0
    for name in ("envelope.json", "timing.json"):
        assert (tmp_path / "dask" / name).exists()
    assert (tmp_path / "local" / "envelope.json").read_bytes() == \
        (tmp_path / "dask" / "envelope.json").read_bytes()
    with pytest.raises(SystemExit) as exit_:
        main([*common, "--workers", "2", "--scheduler", scheduler])
    assert exit_.value.code == 2


def test_envelope_checkpoint_of_one_worker_resumes_on_two(tmp_path, scheduler, blocks, monkeypatch):
    """A sweep stopped after two of its five blocks on a one-worker cluster
    resumes on the two-worker one: only the other three run, and the result
    is that of an uninterrupted sweep in this process."""
    problem = designer.problem_from_dict(small_example2(points=(9, 9)))
    original = envelope_module.run_blocks
    seen: list = []

    def stopped_after_two(*args, **kwargs):
        def stop(block):
            seen.append(block)
            if len(seen) == 2:
                raise KeyboardInterrupt  # as a Ctrl-C would, between two blocks
        return original(*args, **{**kwargs, "progress": stop})

    monkeypatch.setattr(envelope_module, "run_blocks", stopped_after_two)
    with pytest.raises(KeyboardInterrupt):
        designer.envelope(problem, checkpoint=tmp_path, progress=False, workers=1)
    monkeypatch.setattr(envelope_module, "run_blocks", original)
    saved = _sweep_arrays(tmp_path)
    assert sorted(np.flatnonzero(saved["__done__"])) == sorted(seen)

    todo = []

    def counting(engine, task, job, nblocks, store, checkpoint, arrays, done, progress=None):
        todo.append(int((~done).sum()))
        assert engine.kind == "dask"
        return original(engine, task, job, nblocks, store, checkpoint, arrays, done, progress)

    monkeypatch.setattr(envelope_module, "run_blocks", counting)
    resumed = designer.envelope(problem, checkpoint=tmp_path, progress=False, scheduler=scheduler)
    monkeypatch.setattr(envelope_module, "run_blocks", original)
    assert resumed.document["resumed_blocks"] == 2 and todo == [3]
    resumed_sweep = _sweep_arrays(tmp_path)
    resumed.save(tmp_path / "resumed", figures=False)
    fresh = designer.envelope(problem, checkpoint=tmp_path / "fresh", progress=False)
    _assert_same_arrays(resumed_sweep, _sweep_arrays(tmp_path / "fresh"))
    fresh.save(tmp_path / "fresh", figures=False)
    a = json.loads((tmp_path / "resumed" / "envelope.json").read_text())
    b = json.loads((tmp_path / "fresh" / "envelope.json").read_text())
    assert (a.pop("resumed_blocks"), b.pop("resumed_blocks")) == (2, 0)
    assert a == b and a["specification"]["verified"]


def test_multistart_on_two_workers_is_identical(tmp_path):
    """``designer solve --workers 2`` (a local cluster, one task a start)
    writes the design.json of the solve in this process byte for byte:
    every start's outcome in start order, the best and its optimum."""
    path = _file(tmp_path, one_variable(multistart=2, multistart_seed=3))
    common = ["solve", path, "--no-figures", "--no-progress"]
    tic = time.perf_counter()
    code = main([*common, "--out", str(tmp_path / "local")])
    here = time.perf_counter() - tic
    tic = time.perf_counter()
    assert main([*common, "--out", str(tmp_path / "dask"), "--workers", "2"]) == code
    on_workers = time.perf_counter() - tic
    text = (tmp_path / "local" / "design.json").read_bytes()
    assert text == (tmp_path / "dask" / "design.json").read_bytes(), (here, on_workers)
    doc = json.loads(text)
    starts = doc["multistart"]["starts"]
    assert [s["start"] is None for s in starts] == [True, False, False]
    assert doc["multistart"]["best"] is not None and doc["verified"]


def _named_after(problem, start):
    delay, name = start
    time.sleep(delay)
    return name


def test_starts_come_back_in_their_order(scheduler):
    """The first start finishes last; its outcome still comes first."""
    assert run_starts(_named_after, None, [(1.0, "a"), (0.0, "b")], scheduler=scheduler) == ["a", "b"]


_INSIDE: list = []


def _alone(shared, item) -> int:
    """How many other tasks were running in this process with this one."""
    _INSIDE.append(item)
    time.sleep(0.3)
    others = len(_INSIDE) - 1
    _INSIDE.remove(item)
    return others


def test_a_worker_of_two_threads_runs_one_task_at_a_time():
    """A worker started with more threads than one (``dask worker``'s
    default is one a core) runs its blocks and its starts one after
    another: the batch evaluator a job keeps per process is not
    thread-safe (two envelope blocks at once on it failed)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        address = cluster.scheduler_address
        arrays, done = {"others": np.full(4, np.nan)}, np.zeros(4, dtype=bool)
        run_blocks(Engine.choose(scheduler=address), _alone, {}, 4,
                   lambda arrays, b, others: arrays["others"].__setitem__(b, others),
                   None, arrays, done)
        assert done.all() and np.all(arrays["others"] == 0)
        assert run_starts(_alone, None, [1, 2, 3, 4], scheduler=address) == [0, 0, 0, 0]
