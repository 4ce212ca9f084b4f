"""Figures draw the bodies that were simulated, at the actual parameters."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.patches import Polygon, Rectangle

import designer
from designer.plots.snapshots import plot_snapshots
from tests.conftest import PROBLEMS


def test_snapshots_draw_the_simulated_diameters():
    """With ``values=`` changing both diameters, the strap-on outlines are
    d = 1.3 m wide (the distance between the two corners at its nose) and
    the core D = 0.9 m, not the file's 1.0 m and 1.0 m: the outlines come
    from the model at the run's parameter vector."""
    problem = designer.load_problem(PROBLEMS / "config-a-example1-case1.toml")
    assert (problem.strapons.diameter, problem.core.diameter) == (1.0, 1.0)
    result = designer.simulate(problem, estimate_error=False,
                               values={"strapons.diameter": 1.3, "core.diameter": 0.9})
    fig = plot_snapshots(result)
    outlines = [p.get_xy() for p in fig.axes[0].patches if isinstance(p, Polygon)]
    core = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)]
    assert outlines and len(core) == 1
    for xy in outlines:
        assert np.linalg.norm(xy[0] - xy[3]) == pytest.approx(1.3, abs=1e-12)
    assert core[0].get_width() == pytest.approx(0.9, abs=1e-12)


# --- figures an engineer can read (issue 15, item 10) ---------------------------------------

import math  # noqa: E402
from types import SimpleNamespace  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from designer.plots import clearance, disturbance, excursion, projection, snapshots, tips, zone  # noqa: E402
from designer.plots.figure import coincident_groups, strapons_text  # noqa: E402
from tests.conftest import variant  # noqa: E402


def _legends(fig) -> list:
    found = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    return found + list(fig.legends)


def _assert_legends_off_the_axes(fig):
    """Every legend of ``fig`` lies outside every axes' box (not on the data)."""
    fig.canvas.draw()
    legends = _legends(fig)
    assert legends, "the figure has no legend"
    for legend in legends:
        box = legend.get_window_extent()
        for ax in fig.axes:
            if ax.get_label() == "<colorbar>":
                continue
            assert not box.overlaps(ax.get_window_extent()), \
                (legend.get_texts()[0].get_text(), ax.get_title())


@pytest.mark.parametrize("draw", [clearance.plot_clearance, snapshots.plot_snapshots, zone.plot_zone,
                                  tips.plot_tips, projection.plot_projection,
                                  lambda r: excursion.plot_excursion(r.excursion)],
                         ids=["clearance", "snapshots", "zone", "tips", "projection", "excursion"])
def test_legends_stay_off_the_data(example1, draw):
    """Case 2's aft contact and the excursion's panels are not covered: each
    legend sits beside or under the axes, overlapping none of them."""
    fig = draw(example1[2])
    _assert_legends_off_the_axes(fig)
    plt.close(fig)


def test_strapons_text_and_groups():
    assert strapons_text([2]) == "strap-on 2"
    assert strapons_text([1, 2]) == "strap-ons 1, 2"
    assert strapons_text([4, 1, 2, 3]) == "strap-ons 1-4"
    assert strapons_text([1, 3]) == "strap-ons 1, 3"
    assert strapons_text([1, 2, 3, 6]) == "strap-ons 1-3, 6"
    y = np.linspace(0, 1, 5)
    assert coincident_groups({1: y, 2: y + 1e-9, 3: y + 0.1, 4: y}, 1e-6) == [[1, 2, 4], [3]]


def test_clearance_draws_a_symmetric_ring_once(example1):
    """Case 2's two strap-ons are copies of each other: one line and one
    legend entry per criterion ("zone, strap-ons 1, 2"), one colour per
    criterion; a strap-on whose thrust differs gets its own line."""
    fig = clearance.plot_clearance(example1[2])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == [f"{c}, strap-ons 1, 2" for c in ("zone", "tips", "projection", "distance")] \
        + ["margin 0 m"]
    colours = {line.get_color() for line in fig.axes[0].get_lines() if line.get_label().startswith(
        tuple(("zone", "tips", "projection", "distance")))}
    assert len(colours) == 4
    plt.close(fig)
    problem = designer.load_problem(PROBLEMS / "config-a-example1-case2.toml")
    uneven = designer.simulate(problem, estimate_error=False, values={"strapons.thrust_factor.1": 0.8})
    fig = clearance.plot_clearance(uneven)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "zone, strap-on 1" in labels and "zone, strap-on 2" in labels
    plt.close(fig)


def test_zone_loci_carry_time_marks(example1):
    """Markers at every 0.2 s of the 1.5 s window along the locus, at the
    locus' own (θ3, r) at those times, and time labels beside them."""
    result = example1[2]
    fig = zone.plot_zone(result)
    ax = fig.axes[0]
    marks = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_linestyle() == "None"
             and ln.get_label() == "every 0.2 s"]
    assert len(marks) == 1
    hist = result.clearances["zone"]
    times = np.arange(0, 1.5 + 1e-9, 0.2)
    th = np.interp(times, hist.times, np.degrees(hist.aux["theta3"][:, 0]))
    np.testing.assert_allclose(marks[0].get_xdata(), th, atol=1e-12)
    labels = {t.get_text() for t in ax.texts}
    assert {"0.6 s", "1 s", "1.4 s"} <= labels
    assert zone.mark_step(1.5) == 0.2 and zone.mark_step(0.5) == 0.1 and zone.mark_step(10.0) == 2.0
    plt.close(fig)


def test_symmetric_ring_disturbance_says_zero():
    """A symmetric spring ring's moment on the core is rounding noise
    (about 1e-13 N m): the panel draws no line and says "zero"; the force's
    lateral components likewise, the axial force is drawn. With one strap-on's
    springs weaker the moment is real and drawn."""
    problem = designer.load_problem(PROBLEMS / "config-a-springs.toml")
    result = designer.simulate(problem, estimate_error=False)
    assert 0 < result.summary["core"]["peak_disturbance_moment_magnitude"] < 1e-6
    fig = disturbance.plot_disturbance(result)
    force, moment = _full_window_panels(fig)  # beside them, the zoom on the springs' stroke
    assert moment.get_lines() == []
    assert any(t.get_text() == "zero (symmetric ring): |M| < 1e-6 N m" for t in moment.texts)
    assert [ln.get_label() for ln in force.get_lines()] == ["F1"]
    assert any(t.get_text() == "F2, F3: zero, < 1e-6 N" for t in force.texts)
    plt.close(fig)
    weak = designer.simulate(problem, estimate_error=False, values={"strapons.spring_force_factor.1": 0.9})
    fig = disturbance.plot_disturbance(weak)
    moment = _full_window_panels(fig)[1]
    assert [ln.get_label() for ln in moment.get_lines()] == ["M3"]  # planar: pitch only
    assert [t.get_text() for t in moment.texts] == ["M1, M2: zero, < 1e-6 N m"]
    plt.close(fig)


def _full_window_panels(fig) -> list:
    """The panels of a figure's first column (the whole window)."""
    return [ax for ax in fig.axes if ax.get_subplotspec().colspan.start == 0]


def test_six_strapon_snapshots_draw_the_neighbour_hit():
    """Strap-on 1 of the paper's Fig. 4 ring strikes the attached strap-on 2:
    a lateral view draws strap-on 2, in red, where the simulation has it,
    and the legend names it."""
    problem = variant("six-strapons-fig4", {"problem.duration": 0.5,
                                            "clearance.criteria": ["zone", "projection"]})
    result = designer.simulate(problem, estimate_error=False)
    assert snapshots.hit_strapons(result.summary["strapons"][0]) == [2]
    fig = snapshots.plot_snapshots(result)
    assert len(fig.axes) == 2
    lateral = fig.axes[1]
    red = [p for p in lateral.patches if isinstance(p, Circle) and p.get_edgecolor()[:3] == (1.0, 0.0, 0.0)]
    assert len(red) == 1
    phi = 2 * math.pi / 6  # strap-on 2, seen from strap-on 1's radial direction (azimuth 0)
    np.testing.assert_allclose(red[0].center, (1.1 * math.cos(phi), 1.1 * math.sin(phi)), atol=1e-9)
    labels = [t.get_text() for t in lateral.get_legend().get_texts()]
    assert "strap-on 2 (attached, hit)" in labels
    _assert_legends_off_the_axes(fig)
    plt.close(fig)


def _envelope_like(margin=0.0, slope=0.5):
    a = np.linspace(0.0, 4.0, 21)
    b = np.linspace(-0.8, 0.4, 13)
    A, B = np.meshgrid(a, b, indexing="ij")
    field = np.minimum(0.1, 0.05 * (A - 1) + slope * B)  # -0.05 - 0.8 slope .. 0.1 m
    mc = np.stack([field, field - 0.02])
    return SimpleNamespace(document={"problem": "synthetic"}, margin=margin,
                           axes=[{"label": "a", "values": a}, {"label": "b", "values": b}],
                           scenarios=[{}, {}], min_clearance=mc, safe=mc >= margin,
                           boundaries=[[], []], labels=["one", "two"], specification=None)


def test_envelope_fields_draw_cells_with_even_levels():
    """The fields are the grid's cells (no contour interpolation), and each
    colour bar's levels are evenly spaced and drawn to scale: the safe side
    0-0.1 m, the overlap side down to ten times that."""
    from designer.plots.envelope import field_levels, plot_fields

    fig = plot_fields(_envelope_like(slope=4.0))  # overlaps to -3.25 m
    field_axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"][:2]
    for ax in field_axes:
        meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
        assert len(meshes) == 2
    bars = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    assert len(bars) == 4
    for cb in (ax._colorbar for ax in bars):
        np.testing.assert_allclose(np.diff(cb.norm.boundaries), np.diff(cb.norm.boundaries)[0], rtol=1e-9)
        assert cb.spacing == "proportional"
    safe_bar, overlap_bar = (ax._colorbar for ax in bars[:2])
    assert (safe_bar.norm.boundaries[0], safe_bar.norm.boundaries[-1]) == pytest.approx((0.0, 0.1))
    assert (overlap_bar.norm.boundaries[0], overlap_bar.norm.boundaries[-1]) == pytest.approx((-1.0, 0.0))
    assert overlap_bar.extend == "min"  # deeper overlaps: one colour
    unsafe, safe = field_levels(-3.2, 0.0, 0.1)
    np.testing.assert_allclose(np.diff(safe), 0.02, rtol=1e-9)
    assert safe[0] == 0.0 and unsafe[-1] == 0.0
    plt.close(fig)


def test_montecarlo_histogram_is_log_scaled_and_labels_number_strapons_from_1():
    from designer.plots.montecarlo import plot_clearance_distribution, plot_sensitivity

    rng = np.random.default_rng(1)
    worst = np.where(rng.random(2000) < 0.9, 0.1, rng.normal(0.0, 0.05, 2000))
    doc = {"margin": 0.0, "problem": "synthetic", "ci95": [0.01, 0.02], "p_collision": 0.015,
           "samples": 2000}
    r = SimpleNamespace(document=doc, arrays={"worst": worst},
                        values={"strapons.thrust_factor.0": rng.normal(1, 0.02, 2000),
                                "strapons.thrust.magnitude": rng.uniform(0, 35e3, 2000)})
    fig = plot_clearance_distribution(r)
    assert fig.axes[0].get_yscale() == "log"
    plt.close(fig)
    fig = plot_sensitivity(r)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles[0].startswith("strapons.thrust_factor (strap-on 1)")
    assert titles[1].startswith("strapons.thrust.magnitude")
    assert [ax.get_xlabel() for ax in fig.axes[:2]] == ["factor", "N"]
    plt.close(fig)


def test_comparison_margins_have_distinct_styles():
    """Designs with margins 0 and 0.05 m: two margin lines that differ in
    colour and dashes, each with its value written at the line."""
    from designer.plots.comparison import plot_comparison_clearance

    t = np.linspace(0, 1, 11)
    runs = [SimpleNamespace(design=d, scenario="nominal", margin=m, clearance={"zone": (t, 0.1 + t)},
                            moment=None) for d, m in (("a", 0.0), ("b", 0.05), ("c", 0.0))]
    result = SimpleNamespace(document={"criteria": ["zone"], "designs": [{"name": r.design} for r in runs]},
                             runs=runs)
    fig = plot_comparison_clearance(result)
    ax = fig.axes[0]
    margins = [ln for ln in ax.get_lines() if ln.get_label().startswith("margin")]
    assert [ln.get_label() for ln in margins] == ["margin 0 m (2 designs)", "margin 0.05 m (b)"]
    assert margins[0].get_color() != margins[1].get_color()
    assert margins[0].get_linestyle() != margins[1].get_linestyle()
    assert {"margin 0 m", "margin 0.05 m"} <= {t.get_text() for t in ax.texts}
    _assert_legends_off_the_axes(fig)
    plt.close(fig)


def test_no_core_moment_figure_of_zeros():
    """Side thrusters put no moment on the core: the design and comparison
    figures of it are left out (not drawn as zeros), a spring's is kept."""
    from designer.plots.comparison import has_core_moment as comparison_has_moment
    from designer.plots.design import has_core_moment

    zeros = SimpleNamespace(disturbance=np.zeros((5, 6)))
    noise = SimpleNamespace(disturbance=np.full((5, 6), 1e-10))
    real = SimpleNamespace(disturbance=np.full((5, 6), 3.0))
    assert not has_core_moment([zeros, noise]) and has_core_moment([zeros, real])
    t = np.linspace(0, 1, 5)
    runs = [SimpleNamespace(moment=None), SimpleNamespace(moment=(t, np.zeros(5)))]
    assert not comparison_has_moment(SimpleNamespace(runs=runs))
    runs.append(SimpleNamespace(moment=(t, np.full(5, 2.0))))
    assert comparison_has_moment(SimpleNamespace(runs=runs))


def test_snapshots_draw_the_core_at_its_full_length():
    """The core's rectangle spans its whole aft and forward length (issue
    28: it was cut at the strap-on's aft end + 2 m, so a 10 m aft core
    seemed to end at -6 m), and the view shows its aft end."""
    result = designer.simulate(PROBLEMS / "config-a-example1-case1.toml", estimate_error=False)
    fig = plot_snapshots(result)
    core = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)][0]
    size = result.problem.core
    assert core.get_y() == pytest.approx(-size.aft_length, abs=1e-12)
    assert core.get_height() == pytest.approx(size.aft_length + size.forward_length, abs=1e-12)
    assert fig.axes[0].get_ylim()[0] < -size.aft_length
