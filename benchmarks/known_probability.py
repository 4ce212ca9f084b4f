"""Do the rare-event intervals keep their promise? (issue 23, item 3)

On limit states of known probability, over many seeds: the mean estimate
against the truth, the seeds' spread against the CoV the runs report, and
how many 95 % intervals hold the truth.

1. Analytic limit states in 4-D standard normal space (those of
   ``tests/integration/test_known_probability.py``): subset simulation
   (2,000 samples per level) over 100 seeds, NAIS over 20.
2. A separation: ``tests/data/known-p-thruster.toml``, whose P(contact)
   was computed once by 2,000,000 plain samples (:data:`SEPARATION_P`);
   subset (10,000 per level) over 10 seeds, importance over 5, FORM over 3.

Run: ``python benchmarks/known_probability.py`` (about 10 minutes on 2 cores).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import designer  # noqa: E402  (after the path insert)
from designer.studies.rare_events import estimate, rare_event  # noqa: E402
from designer.studies.subset import subset_simulation  # noqa: E402
from tests.integration.test_known_probability import CASES, DIM  # noqa: E402

SEPARATION = HERE.parent / "tests" / "data" / "known-p-thruster.toml"
SEPARATION_P = 1190 / 2_000_000
"""Its P(contact) (zone, margin 0): 1,190 contacts in 2,000,000 plain samples
(10 runs of 200,000, seeds 1000-1009; exact 95 % interval [5.62e-4, 6.30e-4]),
none inconclusive. The same number as the test's."""


def _row(name: str, method: str, truth: float, runs: list, seconds: float) -> str:
    est = np.array([r["probability"] for r in runs])
    cov = np.array([r["cov"] if r["cov"] is not None else np.nan for r in runs])
    inside = sum(r["ci95"] is not None and r["ci95"][0] <= truth <= r["ci95"][1] for r in runs)
    flagged = sum(r["status"] != "ok" for r in runs)
    return (f"| {name} | {method} | {truth:.3e} | {len(runs)} | {est.mean() / truth - 1:+.1%} | "
            f"{est.std() / est.mean():.3f} | {np.nanmean(cov):.3f} | {inside}/{len(runs)} | {flagged} | "
            f"{seconds / len(runs):.1f} |")


def main() -> None:
    print("| limit state | method | P | seeds | mean error | spread (CoV) | reported CoV | "
          "intervals holding P | unreliable | s per run |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (g, P) in CASES.items():
        tic = time.perf_counter()
        runs = [subset_simulation(g, DIM, samples=2000, seed=s) for s in range(100)]
        print(_row(name, "subset", P, [{"probability": r.probability, "cov": r.cov, "ci95": r.ci95,
                                        "status": r.status} for r in runs], time.perf_counter() - tic))
        tic = time.perf_counter()
        runs = [estimate(g, DIM, "importance", seed=s)[0].describe() for s in range(20)]
        print(_row(name, "importance", P, runs, time.perf_counter() - tic), flush=True)
    problem = designer.load_problem(SEPARATION)
    for method, seeds in (("subset", 10), ("importance", 5), ("form", 3)):
        tic = time.perf_counter()
        runs = [rare_event(problem, method, seed=s) for s in range(seeds)]
        print(_row("known-p-thruster", method, SEPARATION_P, runs, time.perf_counter() - tic), flush=True)


if __name__ == "__main__":
    main()
