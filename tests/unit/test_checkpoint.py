"""Checkpoints are checked before they are trusted (issue 15 items 2, 5).

Every kind of damage the issue found (edited arrays keeping the
fingerprint, a negative or oversized block count, huge block flags,
half-length arrays, a truncated or an empty file) leads to a correct
result with one :class:`CheckpointWarning`: the checkpoint is set aside and
its work redone. A checkpoint outlives the sweep until the results are
saved, and a killed write's temporary file is cleaned up.
"""

from __future__ import annotations

import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import designer
from designer.studies import checkpoint as ckmod
from designer.studies.checkpoint import Checkpoint, CheckpointWarning, checksum
from tests.conftest import interrupted_envelope, interrupted_montecarlo
from tests.integration.test_envelope import small_example2

REPO = Path(__file__).resolve().parents[2]
MC = REPO / "problems" / "config-a-thruster-montecarlo.toml"
NAME = ".montecarlo-checkpoint.npz"


def rewrite(path: Path, mutate, fix_checksum: bool) -> None:
    """Edit a checkpoint's meta and arrays in place, keeping its fingerprint
    (and, with ``fix_checksum``, recomputing the checksum as a careful
    forger would: then the checks against the run must catch it)."""
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["__meta__"]))
        arrays = {k: data[k].copy() for k in data.files if k != "__meta__"}
    mutate(meta, arrays)
    if fix_checksum:
        meta["checksum"] = checksum(meta["key"], meta["done"], arrays)
    with open(path, "wb") as fh:
        np.savez(fh, __meta__=np.array(json.dumps(meta)), **arrays)


def _halve_contacts(meta, arrays):
    # the P(contact) 0.0026-instead-of-0.0127 edit: clearances made larger
    arrays["min_zone"] = np.abs(arrays["min_zone"]) + 1.0


def _negative_count(meta, arrays):
    meta["done"] = -3


def _huge_count(meta, arrays):
    meta["done"] = 1_000_000


def _huge_flags(meta, arrays):
    arrays["__done__"] = np.ones(1_000_000, dtype=bool)
    meta["done"] = 1_000_000


def _half_length(meta, arrays):
    for k in list(arrays):
        if k != "__done__":
            arrays[k] = arrays[k][: len(arrays[k]) // 2]


def _nan_clearances(meta, arrays):
    arrays["min_zone"][:] = np.nan


KINDS = {
    "edited values": (_halve_contacts, False),
    "negative count": (_negative_count, False),
    "negative count, checksum redone": (_negative_count, True),
    "oversized count, checksum redone": (_huge_count, True),
    "1e6 block flags, checksum redone": (_huge_flags, True),
    "half-length arrays, checksum redone": (_half_length, True),
    "NaN clearances, checksum redone": (_nan_clearances, True),
}
"""(A forger who edits plausible values and redoes the checksum is not
caught: the checksum guards against damage and naive edits, not against a
user forging their own results, who could as well edit montecarlo.json.)"""


@pytest.fixture(scope="module")
def mc():
    """The bundled Monte Carlo problem and its uninterrupted 300-sample run."""
    problem = designer.load_problem(MC)
    whole = designer.montecarlo(problem, samples=300, block=100, worst=0, progress=False)
    return problem, whole


def _interrupted(problem, folder: Path) -> Path:
    path = interrupted_montecarlo(problem, folder, samples=300)
    assert path.name == NAME and path.exists()
    return path


def _same(a: dict, b: dict) -> None:
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


@pytest.mark.parametrize("kind", list(KINDS))
def test_tampered_checkpoint_is_set_aside_and_redone(kind, mc, tmp_path):
    problem, whole = mc
    path = _interrupted(problem, tmp_path)
    mutate, fix = KINDS[kind]
    rewrite(path, mutate, fix)
    with pytest.warns(CheckpointWarning) as record:
        resumed = designer.montecarlo(problem, samples=300, block=100, worst=0,
                                      checkpoint=tmp_path, progress=False)
    assert len([w for w in record if w.category is CheckpointWarning]) == 1
    assert resumed.document["resumed_blocks"] == 0  # all redone
    assert resumed.document["p_collision"] == whole.document["p_collision"]
    _same(whole.arrays, resumed.arrays)
    assert (tmp_path / (NAME + ".rejected")).exists()


@pytest.mark.parametrize("damage", ["truncated", "empty", "garbage"])
def test_damaged_file_is_set_aside_and_redone(damage, mc, tmp_path):
    problem, whole = mc
    path = _interrupted(problem, tmp_path)
    raw = path.read_bytes()
    path.write_bytes({"truncated": raw[: len(raw) // 2], "empty": b"",
                      "garbage": os.urandom(4096)}[damage])
    with pytest.warns(CheckpointWarning):
        resumed = designer.montecarlo(problem, samples=300, block=100, worst=0,
                                      checkpoint=tmp_path, progress=False)
    _same(whole.arrays, resumed.arrays)


def test_sound_checkpoint_resumes_without_a_warning_and_lives_until_saved(mc, tmp_path):
    problem, whole = mc
    path = _interrupted(problem, tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointWarning)
        resumed = designer.montecarlo(problem, samples=300, block=100, worst=0,
                                      checkpoint=tmp_path, progress=False)
    assert resumed.document["resumed_blocks"] == 2
    _same(whole.arrays, resumed.arrays)
    assert path.exists()  # a kill while saving loses nothing
    resumed.save(tmp_path / "out", figures=False)
    assert not path.exists()


def test_stale_temporary_files_are_removed(tmp_path):
    ck = Checkpoint(tmp_path / "envelope-checkpoint.npz", "k")
    stale = tmp_path / ".envelope-checkpoint.abc123.npz"
    fresh = tmp_path / ".envelope-checkpoint.def456.npz"
    stale.write_bytes(b"PK\x03\x04 half a zip")
    fresh.write_bytes(b"PK\x03\x04 being written")
    old = time.time() - 2 * ckmod.STALE_S
    os.utime(stale, (old, old))
    assert ck.load() is None
    assert not stale.exists() and fresh.exists()  # another run may be writing that one


def test_checksum_covers_every_array_byte_and_the_count():
    arrays = {"a": np.arange(4.0), "b": np.zeros(3)}
    base = checksum("k", 2, arrays)
    assert checksum("k", 3, arrays) != base
    assert checksum("j", 2, arrays) != base
    b2 = {"a": np.arange(4.0), "b": np.zeros(3)}
    b2["b"][1] = 5e-324  # the smallest change of one bit
    assert checksum("k", 2, b2) != base
    assert checksum("k", 2, {"a": np.arange(4.0).reshape(2, 2), "b": np.zeros(3)}) != base


def test_checkpoint_of_another_sweep_is_replaced_silently(tmp_path):
    Checkpoint(tmp_path / "c.npz", "other").save(1, {"a": np.zeros(2)})
    with warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointWarning)
        assert Checkpoint(tmp_path / "c.npz", "mine").load() is None


def test_tampered_envelope_checkpoint_gives_the_true_envelope(tmp_path, monkeypatch):
    # the case: an edited sweep checkpoint gave a common safe
    # fraction of 0; set aside, the sweep is redone and equals a fresh one
    problem = designer.problem_from_dict(small_example2(points=(9, 9)))
    path = interrupted_envelope(problem, tmp_path, monkeypatch)  # 162 cases: 5 blocks of 40

    def unsafe(meta, arrays):
        for k in arrays:
            if k.startswith("min_"):
                arrays[k][:80] = -1.0

    rewrite(path, unsafe, fix_checksum=False)
    with pytest.warns(CheckpointWarning, match="checksum"):
        resumed = designer.envelope(problem, checkpoint=tmp_path, progress=False)
    fresh = designer.envelope(problem, progress=False)
    assert resumed.document["resumed_blocks"] == 0
    assert resumed.document["common_safe_fraction"] == fresh.document["common_safe_fraction"] > 0
    assert np.array_equal(resumed.min_clearance, fresh.min_clearance)
