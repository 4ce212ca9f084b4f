"""The numbers the README and the docs quote are those of the bundled
results, so they cannot drift from what the tool computes.

Each claim is the text a document must contain, formatted from the result
file it quotes (``python -m designer.examples`` regenerates those files).
A stale number in a document, or a result regenerated without updating the
document, fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from designer.problem.scenarios import label

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"


def _doc(name: str) -> str:
    """A document of the repository (``README.md``, ``docs/design.md``)."""
    return (ROOT / name).read_text(encoding="utf-8")


def _json(path: str) -> dict:
    return json.loads((RESULTS / path).read_text(encoding="utf-8"))


def _signed(x: float, spec: str = ".4f") -> str:
    """A clearance as the docs print it: a typographic minus for negatives."""
    return f"{x:{spec}}".replace("-", "−")


def _example1_rows() -> list[str]:
    rows = []
    for case in (1, 2, 3):
        s = _json(f"config-a-example1-case{case}/summary.json")
        least = {c: min(e["min_clearance"][c] for e in s["strapons"] if e["separating"])
                 for c in ("zone", "tips", "projection", "distance")}
        cells = " | ".join(_signed(least[c]) for c in ("zone", "tips", "projection", "distance"))
        rows.append(f"| `config-a-example1-case{case}` | {{}} | {s['outcome']} | {cells} |")
    return rows


def test_readme_example1_table():
    """Outcome and least clearance of every criterion, 4 decimals [m]."""
    readme = _doc("README.md")
    for row, thrust in zip(_example1_rows(), ("5 kN", "4.5 kN", "15 kN")):
        assert row.format(thrust) in readme, row.format(thrust)


def test_readme_example1_contacts():
    """The zone criterion's first contacts of cases 2 and 3 (location, time)."""
    readme = _doc("README.md")
    for case in (2, 3):
        contact = _json(f"config-a-example1-case{case}/summary.json")["strapons"][0]["contacts"]["zone"]
        assert f"| {contact['location']} at {contact['time']:.4f} s |" in readme


def test_readme_montecarlo_probability():
    """P(contact) and its 95 % interval of the bundled Monte Carlo run."""
    doc = _json("config-a-thruster-montecarlo/montecarlo.json")
    lo, hi = doc["ci95"]
    claim = f"{doc['p_collision']:.4f}, 95 % interval [{lo:.4f}, {hi:.4f}]"
    assert claim in _doc("README.md")


@pytest.mark.parametrize("name", ["config-a-thruster-design"])
def test_readme_design_objective(name):
    """The objective line the README shows from ``designer solve``."""
    doc = _json(f"{name}/design.json")
    objective = doc["objective"]
    claim = f"objective {objective['name']} ({objective['scenario']} scenario) = {objective['value']:.5g}"
    assert claim in _doc("README.md")


def test_readme_design_table():
    """Each bundled design's objective (as the README's table rounds it),
    its certificate's best improvement and simulation count."""
    readme = _doc("README.md")
    for name, fmt in (("config-a-thruster-design", "{:,.0f} N s"), ("config-a-spring-design", "{:.2f} N m"),
                      ("six-strapon-spring-design", "{:.1f} N m"),
                      ("eight-strapon-spring-design", "{:.1f} N m")):
        doc = _json(f"{name}/design.json")
        value = doc["objective"]["value_sim"] if doc["objective"].get("value_sim") else doc["objective"]["value"]
        assert fmt.format(value) in readme, (name, fmt.format(value))
        opt = doc["optimality"]
        assert opt["certified"] is True and doc["status"] == "optimal"
        claim = f"{100 * opt['best_improvement_found']:.3f} % in {opt['evaluations']} simulations"
        assert claim.replace("0.000 %", "0.000 %") in readme or \
            f"{100 * opt['best_improvement_found']:.2g} %" in readme, (name, claim)


def test_readme_reliability_numbers():
    """The reliability design's impulse, price and certificate."""
    rel = _json("config-a-thruster-reliability/design.json")["reliability"]
    cert, price = rel["certificate"], rel["price"]
    readme = _doc("README.md")
    assert rel["certified"] and cert["upper_bound"] <= rel["max_probability"]
    assert f"{price['objective']:,.0f} N s (+{price['increase']:,.0f} N s, {price['relative']:+.1%})".replace(
        "%", " %") in readme
    assert f"{cert['failures']} contacts in {cert['samples']:,} fresh samples: P ≤ {cert['upper_bound']:.1e}" \
        .replace("e-04", "e-4").replace("e-03", "e-3") in readme
    rare = _json("config-a-thruster-rare/rare_event.json")
    assert f"P(contact) = {rare['probability']:.1e} (CoV {rare['cov']:.2f}) in {rare['separations']:,} separations" \
        .replace("e-08", "e-8") in readme
    spring = _json("config-a-spring-reliability/design.json")["reliability"]
    assert spring["certified"] and spring["price"]["increase"] == 0.0  # "the price of reliability is 0 N m"


def test_montecarlo_doc_quotes_the_bundled_run():
    doc = _json("config-a-thruster-montecarlo/montecarlo.json")
    lo, hi = doc["ci95"]
    quoted = (f"P(contact) = {doc['p_collision']:.4f} ({doc['collisions']} of "
              f"{doc['samples']:,}),\n95 % interval [{lo:.4f}, {hi:.4f}]")
    assert quoted in _doc("docs/montecarlo.md")


def test_compare_doc_quotes_the_margins_kept():
    doc = _json("comparison-example1/comparison.json")
    design = next(d for d in doc["designs"] if d["name"] == "config-a-thruster-design")
    kept = {sc["label"]: sc["min_clearance"]["zone"]["value"] - design["margin"]
            for sc in design["scenarios"]}
    low = kept[label({"strapons.thrust.magnitude": 0.0})]  # "strapons.thrust.magnitude = 0 N"
    high = kept[label({"strapons.thrust.magnitude": 35e3})]
    text = _doc("docs/compare.md")
    assert f"keep it by {low * 1e6:.0f} µm (0 N) and {high * 1e6:.0f} µm (35 kN)" in text
    for scenario in kept:
        assert f"| `config-a-thruster-design` | {scenario} |" in text


def test_reliability_doc_quotes_the_bundled_design():
    rel = _json("config-a-thruster-reliability/design.json")["reliability"]
    cert = rel["certificate"]
    text = _doc("docs/reliability.md")
    assert f"{rel['price']['objective']:,.0f} N s ({rel['price']['relative']:+.1%})".replace("%", " %") in text
    assert f"by {cert['failures']} contacts in {cert['samples']:,} fresh samples" in text


def test_readme_control_table():
    """The README's ideal-against-closed-loop table (docs/control.md): each
    design's impulse, the core's peak error, its least permissible
    excursion and its least zone clearance over the three scenarios, from
    results/comparison-control/comparison.json; the Monte Carlo's two
    probabilities from its montecarlo.json."""
    readme = _doc("README.md")
    designs = _json("comparison-control/comparison.json")["designs"]
    ideal, under, closed = designs
    least = lambda d, f: min(f(sc) for sc in d["scenarios"])  # noqa: E731
    zone = lambda sc: sc["min_clearance"]["zone"]["value"]  # noqa: E731
    excursion = lambda sc: sc["permissible_excursion"]["min_deg"]  # noqa: E731
    error = lambda d: max(sc["core_attitude_error_deg"] for sc in d["scenarios"])  # noqa: E731
    assert f"| {ideal['scenarios'][0]['impulse']:,.0f} N s | 0 (prescribed) | {least(ideal, excursion):.3f} deg " \
           f"| {least(ideal, zone):.4f} m |" in readme
    assert f"| {error(under):.3f} deg | {least(under, excursion):.3f} deg | **{least(under, zone):.4f} m**: " \
           f"misses the 0.05 m margin by {1000 * (0.05 - least(under, zone)):.1f} mm" in readme
    cost = closed["scenarios"][0]["impulse"] / ideal["scenarios"][0]["impulse"] - 1
    assert f"| {closed['scenarios'][0]['impulse']:,.0f} N s (+{100 * cost:.2f} %) | {error(closed):.3f} deg " \
           f"| {least(closed, excursion):.3f} deg | {least(closed, zone):.4f} m (optimal" in readme
    mc = _json("config-a-thruster-control-montecarlo/montecarlo.json")
    lo, hi = mc["ci95"]
    assert f"P(collision) = {mc['p_collision']:.2g} [{lo:.2g}, {hi:.2g}]" in readme
    cc = mc["core_control"]
    lo, hi = cc["ci95_excursion_exceeded"]
    assert f"= {cc['p_excursion_exceeded']:.2g} [{lo:.2g}, {hi:.2g}]" in readme


def test_readme_spring_control_energy():
    """The spring design under the loop: its certified least energy [J]."""
    d = _json("config-a-spring-control/design.json")
    assert d["optimality"]["certified"]
    assert f"under a slow loop: {d['objective']['value']:.1f} J, the" in _doc("README.md")


def _flat(text: str) -> str:
    """A document's text with its line breaks as spaces (the README wraps its lists)."""
    return " ".join(text.split())


def test_readme_atmosphere_numbers():
    """The atmospheric section: the robust design's impulse (N s, whole
    units), its certificate, the dispersed probability with its interval
    (4 decimals), the samples, and the Sobol total indices of contact (2
    decimals) of the bundled runs."""
    readme = _flat(_doc("README.md"))
    design = _json("config-a-atmosphere-design/design.json")
    assert design["status"] == "optimal" and design["verified"] and design["optimality"]["certified"]
    assert f"needs **{design['objective']['value']:,.0f} N s**" in readme
    mc = _json("config-a-atmosphere-montecarlo/montecarlo.json")
    lo, hi = mc["ci95"]
    assert f"P(collision) = {mc['p_collision']:.4f}, 95 % interval [{lo:.4f}, {hi:.4f}], in " \
           f"{mc['samples']:,} samples ({mc['inconclusive']} more inconclusive" in readme
    st = {k: v["ST"] for k, v in mc["sensitivity"]["contact"].items()}
    assert f"give the tail-off {st['strapons.thrust.magnitude']:.2f}" in readme
    for name, key in (("α", "aerodynamics.alpha_deg"), ("β", "aerodynamics.beta_deg"),
                      ("the strap-ons' coefficients", "aerodynamics.strapons.force_factor"),
                      ("q", "aerodynamics.q"), ("the core's", "aerodynamics.core.force_factor")):
        assert f"{name} {st[key]:.2f}" in readme, name


def test_readme_atmosphere_window():
    """The q-alpha window: the common safe fraction (%, 1 decimal), the
    verified box's q range (kPa, 2 decimals, from 0) and its worst
    re-simulated clearance (m, 4 decimals)."""
    readme = _flat(_doc("README.md"))
    env = _json("config-a-atmosphere-envelope/envelope.json")
    spec = env["specification"]
    assert spec["verified"] and spec["box"]["lower"][0] == 0.0
    assert f"Safe in both: {100 * env['common_safe_fraction']:.1f} % of the grid" in readme
    assert f"q from 0 to {spec['box']['upper'][0] / 1e3:.2f} kPa" in readme
    assert f"worst clearance {spec['verification']['box']['worst_clearance']:.4f} m" in readme
