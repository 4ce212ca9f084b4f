"""Figures without traps (issue 28, item 4): each test checks one property
in the data a figure plots: the core's full length, short legends outside
the axes with the key paths in a caption, a zoomed panel on a short force
or moment, an excursion axis that a 140 deg curve does not set, and an
animation with axes, units, a time stamp and the contact, on a screen's
size."""

from __future__ import annotations

import math
from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.patches import Polygon

import designer
from designer.plots import comparison, design, disturbance, envelope, excursion, projection
from designer.plots.captions import caption_of, scenario_labels
from designer.plots.zoom import ZOOM_GID, active_interval, zoom_window
from tests.conftest import PROBLEMS

THRUST = "strapons.thrust.magnitude"
DELAY = "strapons.release_delay.1"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


def _legend_boxes(fig):
    fig.canvas.draw()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, "the figure has no legend"
    return legends


def _assert_legends_outside(fig):
    """No legend overlaps any axes (it sits beside or under them)."""
    for legend in _legend_boxes(fig):
        box = legend.get_window_extent()
        for ax in fig.axes:
            if ax.get_label() != "<colorbar>" and ax.get_visible() and ax.axison:
                assert not box.overlaps(ax.get_window_extent()), legend.get_texts()[0].get_text()


def _assert_caption_beneath(fig, *needles):
    """The caption holds ``needles`` and lies below every axes and legend;
    no legend entry spells a key path."""
    caption = caption_of(fig)
    assert caption is not None
    text = caption.get_text().replace("\n", " ")
    for needle in needles:
        assert needle in text, text
    top = caption.get_window_extent().y1
    for legend in _legend_boxes(fig):
        assert top < legend.get_window_extent().y0
        assert not any("strapons." in t.get_text() for t in legend.get_texts())
    for ax in fig.axes:
        assert top < ax.get_tightbbox().y0


# --- short labels and the caption ---------------------------------------------------------

def test_scenario_labels_give_the_values_that_differ():
    """Two thrusts x one delay: the labels are the thrusts with units, the
    caption names the thrust's key path and the delay every scenario sets;
    two keys that both differ are given in file order; nominal stays."""
    labels, caption = scenario_labels([{THRUST: 0.0, DELAY: 0.05}, {THRUST: 20e3, DELAY: 0.05}])
    assert labels == ["0 N", "20 kN"]
    assert caption == ("Scenarios: the legend gives the value of strapons.thrust.magnitude; every "
                       "scenario sets strapons.release_delay (strap-on 2) = 0.05 s.")
    labels, caption = scenario_labels([{THRUST: 0.0, DELAY: 0.0}, {THRUST: 20e3, DELAY: 0.05}])
    assert labels == ["0 N, 0 s", "20 kN, 0.05 s"]
    assert "strapons.thrust.magnitude, strapons.release_delay (strap-on 2), in that order" in caption
    assert scenario_labels([{}]) == (["nominal"], "")
    assert scenario_labels([{THRUST: 5e3}])[0] == ["5 kN"]


def _simulation_like(scale: float):
    t = np.linspace(0.0, 1.5, 31)
    clearance = np.stack([0.1 + scale * t, 0.1 + scale * t], axis=1)
    dist = np.zeros((len(t), 6))
    dist[:, 5] = np.where(t <= 0.1, 400.0 * scale * np.sin(np.pi * t / 0.1), 0.0)
    return SimpleNamespace(clearances={"zone": SimpleNamespace(times=t, clearance=clearance)},
                           problem=SimpleNamespace(separating=[1, 2]),
                           disturbance_times=t, disturbance=dist)


def _design_like():
    sims = [_simulation_like(s) for s in (0.5, 1.0, 1.5)]
    t = sims[0].disturbance_times
    return SimpleNamespace(
        summary={"criteria": ["zone"], "margin": 0.0, "problem": "synthetic", "verified": True},
        scenarios=[{THRUST: v} for v in (0.0, 10e3, 20e3)], verification=sims, start=sims,
        nlp=SimpleNamespace(clearance_history=[{"zone": (t, 0.1 + t)}] * 3,
                            moment_history=[(t, s.disturbance[:, 5]) for s in sims]))


@pytest.mark.parametrize("draw", [design.plot_design_clearance, design.plot_design_comparison],
                         ids=["clearance", "comparison"])
def test_design_legends_are_short_and_the_key_path_is_in_the_caption(draw):
    """Scenarios of a thrust: the legend says "10 kN" beside the axes, the
    caption beneath the figure says which key path it is."""
    fig = draw(_design_like())
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[:3] == ["0 N", "10 kN", "20 kN"]
    _assert_legends_outside(fig)
    _assert_caption_beneath(fig, "strapons.thrust.magnitude")


def _comparison_like():
    t = np.linspace(0.0, 2.0, 201)
    pulse = np.where(t <= 0.1, 300.0 * np.sin(np.pi * t / 0.1), 0.0)
    runs, designs = [], []
    for name, thrusts in (("a", (10e3, 20e3)), ("b", (10e3,))):
        entries = []
        for v in thrusts:
            scenario = f"strapons.thrust.magnitude = {v / 1e3:g} kN"
            entries.append({"label": scenario, "values": {THRUST: v}})
            runs.append(SimpleNamespace(design=name, scenario=scenario, margin=0.0,
                                        clearance={"zone": (t, 0.1 + t)}, moment=(t, pulse * v / 1e4)))
        designs.append({"name": name, "scenarios": entries})
    return SimpleNamespace(document={"criteria": ["zone"], "designs": designs}, runs=runs)


def test_comparison_legend_names_design_and_value():
    """Design a in two thrusts, b in one: "a: 10 kN", "a: 20 kN", "b"; the
    caption names a's key path."""
    fig = comparison.plot_comparison_clearance(_comparison_like())
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[:3] == ["a: 10 kN", "a: 20 kN", "b"]
    _assert_legends_outside(fig)
    _assert_caption_beneath(fig, "a: strapons.thrust.magnitude.")


def test_envelope_legend_is_short_beside_the_axes():
    a = np.linspace(0.0, 4.0, 21)
    b = np.linspace(-0.8, 0.4, 13)
    A, B = np.meshgrid(a, b, indexing="ij")
    field = np.minimum(0.1, 0.05 * (A - 1) + 0.5 * B)
    mc = np.stack([field, field - 0.02])
    line = np.array([[1.0, -0.3], [3.0, 0.1]])
    result = SimpleNamespace(document={"problem": "synthetic"}, margin=0.0,
                             axes=[{"label": "a", "values": a}, {"label": "b", "values": b}],
                             scenarios=[{THRUST: 0.0}, {THRUST: 20e3}], min_clearance=mc,
                             safe=mc >= 0, boundaries=[[line], [line + 0.1]],
                             labels=[f"{THRUST} = 0 N", f"{THRUST} = 20 kN"], specification=None)
    fig = envelope.plot_envelope(result)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[1:] == ["boundary, 0 N", "boundary, 20 kN"]
    _assert_legends_outside(fig)
    _assert_caption_beneath(fig, "strapons.thrust.magnitude")


# --- zoomed panels on a short force or moment -------------------------------------------------

def test_zoom_window_brackets_the_active_interval():
    """A 0.1 s pulse on a 2 s window: active from the sample before it
    rises above 1 % of the peak to the one after it falls, padded by 15 %;
    no zoom when it acts over half the window or never."""
    t = np.linspace(0.0, 2.0, 401)  # 5 ms
    pulse = np.where((t > 0.5) & (t < 0.6), np.sin(np.pi * (t - 0.5) / 0.1), 0.0)
    lo, hi = active_interval([(t, pulse), (t, 0.5 * pulse)])
    assert lo == pytest.approx(0.5, abs=1e-9) and hi == pytest.approx(0.6, abs=1e-9)
    w0, w1 = zoom_window([(t, pulse)])
    assert (w0, w1) == pytest.approx((0.5 - 0.015, 0.6 + 0.015), abs=1e-9)
    assert zoom_window([(t, np.zeros_like(t))]) is None
    assert zoom_window([(t, np.where(t < 1.0, 1.0, 0.0))]) is None


def _disturbance_like(duration: float):
    t = np.linspace(0.0, 2.0, 401)
    pulse = np.where(t <= duration, np.sin(np.pi * t / duration), 0.0)
    dist = np.zeros((len(t), 6))
    dist[:, 0] = 4000.0 * pulse
    dist[:, 5] = 450.0 * pulse ** 3
    return SimpleNamespace(disturbance_times=t, disturbance=dist, summary={"problem": "synthetic"},
                           problem=SimpleNamespace(strapons=SimpleNamespace(count=2)))


def _zoomed(fig):
    return [ax for ax in fig.axes if ax.get_gid() == ZOOM_GID]


def test_short_disturbance_gains_zoomed_panels():
    """A spring's 0.1 s push on a 2 s window: the force and the moment each
    get a zoomed panel that holds the peak at 0.05 s, spans less than 30 %
    of the window and draws the same data; legends beside the zoom."""
    result = _disturbance_like(0.1)
    fig = disturbance.plot_disturbance(result)
    zooms = _zoomed(fig)
    assert len(zooms) == 2
    for ax, col in zip(zooms, (0, 5)):
        lo, hi = ax.get_xlim()
        assert lo <= 0.05 <= hi and hi - lo < 0.3 * 2.0
        line = ax.get_lines()[0]
        np.testing.assert_array_equal(line.get_ydata(), result.disturbance[:, col])
        assert ax.get_ylim()[1] >= result.disturbance[:, col].max()
    assert fig.axes[0].get_xlim() == pytest.approx((0.0, 2.0))
    _assert_legends_outside(fig)


def test_long_disturbance_has_no_zoom():
    assert _zoomed(disturbance.plot_disturbance(_disturbance_like(1.2))) == []


def test_design_and_comparison_moments_gain_a_zoomed_panel():
    """The design's (alone and against its start) and the comparison's
    moment on the core act 0.1 s of the window: a zoomed panel holds the
    peak (0.05 s) and spans less than 30 % of the window."""
    for fig, window in ((design.plot_design_moment(_design_like()), 1.5),
                        (design.plot_design_comparison(_design_like()), 1.5),
                        (comparison.plot_comparison_moment(_comparison_like()), 2.0)):
        (zoom,) = _zoomed(fig)
        lo, hi = zoom.get_xlim()
        assert lo <= 0.05 <= hi and hi - lo < 0.3 * window
        _assert_legends_outside(fig)


# --- the excursion's axis and its core ---------------------------------------------------------

def _excursion_like(zeta_end_deg: float = 6.0, forward_end_deg: float = 140.0):
    t = np.linspace(0.0, 1.5, 151)
    zeta = np.radians(1.0 + (zeta_end_deg - 1.0) * t / 1.5)
    forward = np.radians(1.5 + (forward_end_deg - 1.5) * (t / 1.5) ** 3)
    aft = np.maximum(zeta, np.radians(1.2))
    zeta = np.minimum(aft, forward)
    col = np.stack([zeta, zeta], axis=1)
    at = {"r": 1.1, "h": 1.0, "theta3": 0.0, "zeta": float(zeta[0]), "direction": 1.0,
          "contact_r": 0.6, "contact_h": -4.0}
    entry = {"separating": True, "min": float(zeta[0]), "min_time": 0.0, "at_min": at}
    return {"times": t, "zeta": col, "zeta_aft": np.stack([aft, aft], axis=1),
            "zeta_forward": np.stack([forward, forward], axis=1), "min_strapon": 1,
            "strapons": {1: entry, 2: dict(entry)}, "problem": "synthetic",
            "geometry": {"core_diameter": 1.0, "core_forward_length": 10.0, "core_aft_length": 15.0,
                         "strapon_diameter": 1.0, "strapon_forward_length": 6.0,
                         "strapon_aft_length": 4.0}}


def test_excursion_axis_is_set_by_the_permissible_excursion():
    """The forward end's excursion climbs to 140 deg while ζ stays below
    6 deg: the axis ends just above 6 deg, and the caption says how far the
    forward end's curve climbs."""
    hist = _excursion_like()
    fig = excursion.plot_excursion(hist)
    top = fig.axes[0].get_ylim()[1]
    zeta_max = math.degrees(float(hist["zeta"].max()))
    assert zeta_max <= top < 1.2 * zeta_max
    assert "up to 140.0° at 1.500 s" in caption_of(fig).get_text().replace("\n", " ")


def test_excursion_axis_is_capped_and_shows_the_requirement():
    """When ζ itself climbs to 140 deg the axis stops at 30 deg (+10 %);
    a required excursion is drawn and kept on the axis."""
    fig = excursion.plot_excursion(_excursion_like(zeta_end_deg=140.0, forward_end_deg=160.0),
                                   required_deg=2.0)
    ax = fig.axes[0]
    assert ax.get_ylim()[1] == pytest.approx(1.1 * excursion.AXIS_MOST_DEG)
    required = [ln for ln in ax.get_lines() if ln.get_label() == "required ≥ 2°"]
    assert len(required) == 1 and list(required[0].get_ydata()) == [2.0, 2.0]


def test_excursion_geometry_draws_the_core_at_its_full_length():
    """The 15 m aft, 10 m forward core of the geometry panel spans -15 m to
    +10 m, while the view is clipped to the strap-on's reach."""
    fig = excursion.plot_excursion(_excursion_like())
    gx = fig.axes[1]
    core = [p for p in gx.patches if isinstance(p, Polygon) and p.get_label() == "core"][0]
    heights = core.get_xy()[:, 1]
    assert (heights.min(), heights.max()) == pytest.approx((-15.0, 10.0), abs=1e-12)
    assert gx.get_ylim()[0] > -15.0


def test_snapshot_and_projection_draw_the_core_at_its_full_length():
    """A 15 m aft core: the snapshot's rectangle and the projection's core
    (the same length) span -15 m to +10 m, not the strap-on's reach."""
    from matplotlib.patches import Rectangle

    from designer.plots.snapshots import plot_snapshots

    result = designer.simulate(PROBLEMS / "config-a-example1-case1.toml", estimate_error=False,
                               values={"core.aft_length": 15.0})
    for fig in (plot_snapshots(result), projection.plot_projection(result)):
        core = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)][0]
        assert core.get_y() == pytest.approx(-15.0, abs=1e-12)
        assert core.get_y() + core.get_height() == pytest.approx(10.0, abs=1e-12)


# --- the animation -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def collision():
    """Example 1 case 2: strap-on 1's aft end strikes the core at 0.46 s."""
    return designer.simulate(designer.load_problem(PROBLEMS / "config-a-example1-case2.toml"),
                             estimate_error=False)


def test_animation_frames_have_axes_units_time_and_contact(collision):
    """Every frame labels both views' axes in metres and stamps its time;
    the contact's frame is held, and from it on a red cross marks the point
    and the text says what struck what, when; before it, nothing."""
    fig, draw, samples = projection.separation_figure(collision, frames=8)
    t = collision.times
    contact = projection.first_contact(collision)
    assert contact["strapon"] == 1 and contact["location"] == "core"
    k = int(np.argmin(np.abs(t - contact["time"])))
    assert list(samples).count(k) == projection.CONTACT_HOLD
    texts = lambda: [x.get_text() for x in fig.texts]  # noqa: E731
    draw(0)
    for ax in fig.axes:
        assert ax.get_xlabel().endswith("(m)") and ax.get_ylabel().endswith("(m)")
    assert "t = 0.000 s" in texts() and not any(x.startswith("CONTACT") for x in texts())
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    draw(list(samples).index(k))
    assert f"t = {t[k]:.3f} s" in texts()
    assert any(x.startswith("CONTACT: strap-on 1 strikes the core at 0.461 s") for x in texts())
    point = projection.contact_point(collision, k, contact)
    e1, e_r, _ = projection._planes(collision)
    (cross,) = [ln for ln in fig.axes[0].get_lines() if ln.get_marker() == "x"]
    assert (cross.get_xdata()[0], cross.get_ydata()[0]) == pytest.approx((point @ e_r, point @ e1))
    size = collision.problem.core.diameter / 2 + collision.problem.strapons.diameter / 2
    assert abs(point @ e_r) == pytest.approx(size, abs=0.02)  # on the core's enlarged outline
    assert point @ e1 < 0  # the aft end
    plt.close(fig)


def test_animation_reads_on_a_screen(tmp_path):
    """The GIF's frames are at least 1000 pixels wide."""
    from PIL import Image

    result = designer.simulate(designer.load_problem(PROBLEMS / "config-a-example1-case1.toml"),
                               estimate_error=False)
    path = projection.animate_separation(result, filename=tmp_path / "separation.gif", frames=3)
    with Image.open(path) as image:
        assert image.size[0] >= 1000 and image.size[1] >= 500
        assert image.n_frames == 3


def test_montecarlo_legends_sit_under_the_axes():
    """The histogram's margin and the Sobol panels' keys are under their
    axes, not on the bars (the tail of a histogram sits at its left)."""
    from designer.plots.montecarlo import plot_clearance_distribution, plot_sobol

    rng = np.random.default_rng(1)
    worst = np.where(rng.random(500) < 0.9, 0.1, rng.normal(0.0, 0.05, 500))
    doc = {"margin": 0.0, "problem": "synthetic", "ci95": [0.01, 0.02], "p_collision": 0.015,
           "samples": 500}
    _assert_legends_outside(plot_clearance_distribution(SimpleNamespace(document=doc,
                                                                        arrays={"worst": worst})))
    index = {"S1": 0.4, "S1_conf": 0.05, "ST": 0.5, "ST_conf": 0.05}
    sens = {"separations": 100, "min_clearance": {THRUST: index, DELAY: index},
            "contact": {THRUST: index}}
    _assert_legends_outside(plot_sobol({"problem": "synthetic", "sensitivity": sens}))


def test_histogram_of_samples_equal_to_rounding_draws():
    """Every sample keeping the initial gap to the last bits (0.1 and
    0.1 + 9e-17 m): numpy refuses 44 bins over that range ("Too many bins
    for data range"), which stopped a spring Monte Carlo after its
    montecarlo.json; the histogram gets one bin around the values."""
    import matplotlib.pyplot as plt

    from designer.plots.montecarlo import histogram_bins

    v = np.array([0.1, 0.10000000000000009] * 1000)
    edges = histogram_bins(v)
    counts, _, _ = plt.hist(v, bins=edges)
    plt.close("all")
    assert len(edges) == 2 and edges[0] < 0.1 and edges[1] > 0.10000000000000009
    assert counts.sum() == 2000
    assert histogram_bins(np.linspace(0.0, 1.0, 2500)) == 50  # sqrt(n) bins otherwise
