"""Run times live in timing.json beside a result document, so that a rerun
of the same physics leaves the document byte for byte as it was."""

from __future__ import annotations

import json

from designer.results.files import merge_timings, save_document, split_timings

DOC = {"objective": 1.5, "solver": {"iterations": 7, "wall_time_s": 0.25},
       "mesh_history": [{"intervals": 10, "wall_time_s": 1.0}, {"intervals": 20, "wall_time_s": 2.0}],
       "timing_s": {"setup": 0.1, "total": 3.0}}


def test_split_and_merge_are_inverse():
    clean, times = split_timings(DOC)
    assert clean == {"objective": 1.5, "solver": {"iterations": 7},
                     "mesh_history": [{"intervals": 10}, {"intervals": 20}]}
    assert times == {"solver.wall_time_s": 0.25, "mesh_history.0.wall_time_s": 1.0,
                     "mesh_history.1.wall_time_s": 2.0, "timing_s": {"setup": 0.1, "total": 3.0}}
    assert merge_timings(clean, times) == DOC


def test_a_rerun_rewrites_the_document_identically(tmp_path):
    save_document(tmp_path, "design.json", DOC)
    first = (tmp_path / "design.json").read_bytes()
    slower = merge_timings(split_timings(DOC)[0], {"solver.wall_time_s": 9.0, "timing_s": {"total": 30.0}})
    save_document(tmp_path, "design.json", slower)
    assert (tmp_path / "design.json").read_bytes() == first
    assert json.loads((tmp_path / "timing.json").read_text())["design.json"]["solver.wall_time_s"] == 9.0
    save_document(tmp_path, "envelope.json", {"timing_s": {"total": 1.0}})  # one file, every document
    assert set(json.loads((tmp_path / "timing.json").read_text())) == {"design.json", "envelope.json"}
