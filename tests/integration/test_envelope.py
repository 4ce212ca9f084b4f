"""Specification envelopes on small grids: the document, the boundary
refinement, the specification inside the region and verified, the
checkpoint resume, the command line and the ``[envelope]`` validation."""

from __future__ import annotations

import copy
import importlib
import json

import numpy as np
import pytest

import designer
from designer.batch.evaluator import BatchEvaluator
from designer.cli import main
from designer.results.files import split_timings
from designer.studies import region
from tests.conftest import assert_figure, interrupted_envelope, problem_dict

envelope_module = importlib.import_module("designer.studies.envelope")


def small_example2(points=(15, 15), thrusts=(0.0, 30e3), **envelope_keys) -> dict:
    data = copy.deepcopy(problem_dict("config-a-example2"))
    data["scenarios"] = {"strapons.thrust.magnitude": list(thrusts)}
    for axis, n in zip(data["envelope"]["axes"], points):
        axis["points"] = n
    data["envelope"].update({"verify_points": 6, "boundary_iterations": 10, **envelope_keys})
    return data


@pytest.fixture(scope="module")
def result():
    return designer.envelope(designer.problem_from_dict(small_example2()), progress=False)


def test_document_has_spec_fields(result):
    doc = json.loads(result.json())
    assert doc["problem"] == "config-a-example2"
    assert [ax["path"] for ax in doc["axes"]] == ["mechanism.delta_velocity.1", "mechanism.delta_rate.2"]
    assert len(doc["axes"][0]["values"]) == 15
    assert len(doc["scenarios"]) == 2
    for sc in doc["scenarios"]:
        assert np.array(sc["min_clearance"]).shape == (15, 15)  # [i][j], i along the first axis
        assert np.array_equal(np.array(sc["safe"]), np.array(sc["min_clearance"]) >= doc["margin"])
    common = np.array(doc["common_safe"])
    assert np.array_equal(common, np.all([sc["safe"] for sc in doc["scenarios"]], axis=0))
    spec = doc["specification"]
    assert set(spec["box"]) >= {"center", "half_width"}
    assert set(spec["ellipse"]) >= {"center", "shape"}
    assert spec["verified"] is True
    assert spec["worst_clearance"] >= doc["margin"]
    # the safe region shrinks with the tail-off thrust (paper Fig. 7)
    assert doc["scenarios"][1]["safe_fraction"] < doc["scenarios"][0]["safe_fraction"]


def test_specification_inside_region_and_verified(result):
    spec = result.specification
    lo = np.array([ax["values"][0] for ax in result.axes])
    span = np.array([ax["values"][-1] - ax["values"][0] for ax in result.axes])
    poly = region.Polygon(*_polygon(spec, lo, span))
    box = spec["box"]
    corners = box["center"] + np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * box["half_width"]
    u = np.linspace(0, 2 * np.pi, 64)
    ell = spec["ellipse"]["center"] + (spec["ellipse"]["shape"] @ np.vstack([np.cos(u), np.sin(u)])).T
    for pts in (corners, ell):
        assert np.all(poly.contains((pts - lo) / span, tol=1e-6))
    # every grid node inside the box is safe in every scenario
    A, B = np.meshgrid(result.axes[0]["values"], result.axes[1]["values"], indexing="ij")
    inside = (np.abs(A - box["center"][0]) <= box["half_width"][0]) & \
             (np.abs(B - box["center"][1]) <= box["half_width"][1])
    assert inside.any() and np.all(result.common_safe[inside])
    for name in ("box", "ellipse"):
        check = spec["verification"][name]
        assert check["verified"]
        assert np.all(check["clearance"] >= result.margin)  # single-case re-simulations
        assert check["worst_interior_batch"] >= result.margin


def _polygon(spec, lo, span):
    """The inner polygon's lines recovered from its vertices (normalised)."""
    v = (np.asarray(spec["polygon"]["vertices"]) - lo) / span
    A, c = [], []
    centre = v.mean(axis=0)
    for p, q in zip(v, np.roll(v, -1, axis=0)):
        n = np.array([q[1] - p[1], p[0] - q[0]])
        n /= np.linalg.norm(n)
        if n @ (centre - p) > 0:
            n = -n
        A.append(n)
        c.append(n @ p)
    return np.array(A), np.array(c)


def test_boundary_refinement_converges():
    """Halving the grid spacing moves the refined boundary points on the
    shared grid lines by less than the stated tolerance."""
    problem = designer.problem_from_dict(small_example2())
    ev = BatchEvaluator(problem, step=0.1)
    scenario = {"strapons.thrust.magnitude": 30e3}
    iterations = 10

    def boundary(n1, n2):
        a = np.linspace(0.0, 4.0, n1)
        b = np.linspace(-0.8, 0.4, n2)
        A, B = np.meshgrid(a, b, indexing="ij")
        F = ev.evaluate({"mechanism.delta_velocity.1": A.ravel(), "mechanism.delta_rate.2": B.ravel(),
                         **scenario}).worst.reshape(A.shape)

        def evaluate(pts):
            return ev.evaluate({"mechanism.delta_velocity.1": pts[:, 0],
                                "mechanism.delta_rate.2": pts[:, 1], **scenario}).worst
        return a, b, np.concatenate(region.refined_boundary(a, b, F, evaluate, iterations))

    a, b, coarse = boundary(11, 11)
    _, _, fine = boundary(21, 21)
    tol = np.array([a[1] - a[0], b[1] - b[0]]) / 2 ** iterations
    # coarse vertices lie on coarse grid lines, which are fine grid lines too
    d = np.abs(coarse[:, None, :] - fine[None, :, :]) / tol
    assert np.all(np.min(np.max(d, axis=2), axis=1) <= 1.0)


def test_checkpoint_resume_is_identical(tmp_path, monkeypatch):
    data = small_example2(points=(9, 9))
    problem = designer.problem_from_dict(data)
    ck = interrupted_envelope(problem, tmp_path, monkeypatch)  # 162 cases: 5 blocks of 40
    assert ck.exists()
    original = BatchEvaluator.evaluate

    sweep_calls = []

    def counting(self, values, **kw):
        if isinstance(values, dict):  # the sweep's (the continuations pass parameter matrices)
            sweep_calls.append(len(next(iter(values.values()))))
        return original(self, values, **kw)

    monkeypatch.setattr(BatchEvaluator, "evaluate", counting)
    resumed = designer.envelope(problem, checkpoint=tmp_path, progress=False)
    assert resumed.document["resumed_blocks"] == 2
    assert sweep_calls[:3] == [40, 40, 2]  # blocks 3..5 only, then the refinements
    assert ck.exists()  # kept until the results are saved
    resumed.save(tmp_path / "out", figures=False)
    assert not ck.exists()
    monkeypatch.setattr(BatchEvaluator, "evaluate", original)
    fresh = designer.envelope(problem, progress=False)
    for s in range(2):
        assert np.array_equal(resumed.min_clearance[s], fresh.min_clearance[s])
    assert resumed.document["specification"]["box"]["center"] == \
        pytest.approx(fresh.document["specification"]["box"]["center"], abs=0)


@pytest.fixture
def toml_file(tmp_path):
    def write(data) -> str:
        lines = []
        _toml(data, [], lines)
        path = tmp_path / "problem.toml"
        path.write_text("\n".join(lines) + "\n")
        return str(path)
    return write


def _toml(data, prefix, lines):
    """A minimal TOML writer for problem dicts (tables, arrays of tables)."""
    scalars = {k: v for k, v in data.items() if not isinstance(v, dict)
               and not (isinstance(v, list) and v and isinstance(v[0], dict))}
    if prefix:
        lines.append(f"[{'.'.join(prefix)}]")
    for k, v in scalars.items():
        key = f'"{k}"' if "." in k else k
        lines.append(f"{key} = {json.dumps(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            _toml(v, prefix + [k], lines)
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines.append(f"[[{'.'.join(prefix + [k])}]]")
                for kk, vv in item.items():
                    lines.append(f"{kk} = {json.dumps(vv)}")


def test_cli_envelope_writes_outputs(toml_file, tmp_path, capsys):
    path = toml_file(small_example2(points=(7, 7)))
    out = tmp_path / "out"
    assert main(["envelope", path, "--out", str(out), "--no-progress", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["specification"]["verified"] is True
    assert json.loads((out / "envelope.json").read_text()) == split_timings(doc)[0]  # times apart
    for name in ("envelope.png", "envelope_fields.png", "envelope_regions.png", "envelope_verification.png"):
        assert_figure(out / name)


def test_cli_invalid_envelope_exits_2(toml_file, tmp_path, capsys):
    data = small_example2()
    data["envelope"]["axes"][0]["path"] = "mechanism.delta_velocity.7"
    out = tmp_path / "out"
    assert main(["envelope", toml_file(data), "--out", str(out)]) == 2
    assert "envelope.axes[0].path" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("change, where", [
    (lambda d: d["envelope"]["axes"][1].update(path="strapons.thrust.magnitude"), "envelope.axes[1].path"),
    (lambda d: d["envelope"]["axes"][0].update(range=[1.0, 0.5]), "envelope.axes[0].range"),
    (lambda d: d["envelope"].update(criteria=["distance"]), "envelope.criteria"),
    (lambda d: d["envelope"]["axes"][1].update(path="mechanism.delta_velocity.1"), "envelope.axes[1].path"),
    (lambda d: d["envelope"]["axes"][0].update(linked=["core.mas"]), "envelope.axes[0].linked[0]"),
    (lambda d: d["envelope"].update(axes=d["envelope"]["axes"][:1]), "envelope.axes"),
])
def test_envelope_validation_names_the_key(change, where):
    data = small_example2()
    change(data)
    with pytest.raises(designer.ProblemError) as err:
        designer.problem_from_dict(data)
    assert err.value.path == where


def test_no_envelope_section_is_a_problem_error():
    data = small_example2()
    del data["envelope"]
    with pytest.raises(designer.ProblemError):
        designer.envelope(designer.problem_from_dict(data))
