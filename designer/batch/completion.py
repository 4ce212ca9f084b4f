"""The completion test for many cases at once (docs/conventions.md §3,
"When a separation is complete"): the batch evaluator's counterpart of
:mod:`designer.simulation.completion`.

The cases that are clear in their window are run again with their windows
continued past the end, by an evaluator that observes the same channels
plus :mod:`designer.criteria.passage` and masks each strap-on's clearance
samples once it has passed the vehicle's aft end. A case is complete when
every separating strap-on has passed by the end of the continued window
and its continued minima are not below the window's (to twice the batch
tolerance: the two runs' step grids differ in their last segment) nor
below the margin. A case that has not passed is continued again, twice as
long, up to the limit of :func:`designer.simulation.completion.continuation_limit`
(T + max(10 x duration, 10 s)); one still not past it is inconclusive.
"""

from __future__ import annotations

import numpy as np

from designer.batch.evaluator import BatchEvaluator, BatchResult
from designer.simulation.completion import CONTINUATION_FACTOR, FIRST_CONTINUATION, MIN_CONTINUATION
from designer.simulation.trajectory import event_time

NOT_PASSED = -1.0e3
"""m; the least clearance a separation not over by the continuation's limit
stands at in a clearance field (finite, so that fields stay numbers; far
below any margin)."""


def continuation_evaluator(evaluator: BatchEvaluator) -> BatchEvaluator:
    """The evaluator of the continued windows: the same problem, criteria,
    margin, step and channels, plus the passage, masked after it (kept on
    ``evaluator.continuation``)."""
    ext = evaluator.continuation
    if ext is None:
        ext = BatchEvaluator(evaluator.problem, evaluator.criteria, margin=evaluator.margin,
                             step=evaluator.step, tolerance=evaluator.tolerance,
                             threads=evaluator.threads, chunk=evaluator.chunk,
                             reduce=evaluator.allow_reduction, core_moment=evaluator.core_moment,
                             passage=True)
        ext.mask_after_passage = True
        evaluator.continuation = ext
    return ext


def window_ends(model, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each case's window end T (latest release + duration) and duration [s]."""
    PT = P.T
    duration = PT[model.index["problem.duration"]]
    release = [np.asarray(event_time(model, PT, ("release", j, None)), dtype=float)
               for j in model.separating]
    end = np.max(np.stack(release), axis=0) + duration if release else duration.copy()
    return end, duration


def inconclusive(evaluator: BatchEvaluator, P: np.ndarray, result: BatchResult,
                 continued: dict | None = None) -> np.ndarray:
    """Which cases of ``result`` (the window's results of parameter
    vectors ``P``) are clear in their window but not complete (n,) bool.

    Sets ``result.inconclusive`` too. ``continued``, when given, is filled
    with criterion -> (n,) least clearance of the separation up to the
    strap-ons' passage (the window's where no continuation ran or it came
    no closer; :data:`NOT_PASSED` where a strap-on had not passed by the
    limit).
    """
    model = evaluator.model
    n = len(P)
    out = np.zeros(n, dtype=bool)
    if continued is not None:
        continued.update({c: result.min_clearance[c].min(axis=1).copy() for c in evaluator.criteria})
    pending = np.flatnonzero(~result.collision)
    if not len(pending):
        result.inconclusive = out
        return out
    ext = continuation_evaluator(evaluator)
    index = model.index["problem.duration"]
    end, duration = window_ends(model, P)
    limit = end + np.maximum(CONTINUATION_FACTOR * duration, MIN_CONTINUATION)
    length = np.maximum(FIRST_CONTINUATION, duration)
    tol = 2.0 * evaluator.tolerance
    while len(pending):
        Pe = P[pending].copy()
        reach = np.minimum(end[pending] + length[pending], limit[pending])
        Pe[:, index] += reach - end[pending]
        cont = ext.evaluate(Pe, step=evaluator.step)
        closer = np.zeros(len(pending), dtype=bool)
        for c in evaluator.criteria:
            later, window = cont.min_clearance[c], result.min_clearance[c][pending]
            closer |= np.any((later < window - tol) | (later < evaluator.margin), axis=1)
        assert cont.passage_final is not None  # the continuation observes the passage
        passed = np.all(cont.passage_final > 0.0, axis=1)
        out[pending[closer]] = True
        at_limit = reach >= limit[pending] - 1e-12
        out[pending[~closer & ~passed & at_limit]] = True
        if continued is not None:
            for c in evaluator.criteria:
                later = cont.min_clearance[c].min(axis=1)
                rows = pending[closer]
                continued[c][rows] = np.minimum(continued[c][rows], later[closer])
                continued[c][pending[~closer & ~passed & at_limit]] = NOT_PASSED
        again = ~closer & ~passed & ~at_limit
        length[pending[again]] *= 2.0
        pending = pending[again]
    result.inconclusive = out
    return out


def separation_worst(evaluator: BatchEvaluator, values, step: float | None = None) -> np.ndarray:
    """Least clearance of each case's separation over the criteria and the
    separating strap-ons (n,) [m]: the window's, and after it up to the
    strap-ons' passage (:func:`inconclusive`'s ``continued``)."""
    res = evaluator.evaluate(values, step=step)
    continued: dict = {}
    inconclusive(evaluator, evaluator.parameter_matrix(values), res, continued)
    return np.min(np.stack(list(continued.values())), axis=0)


__all__ = ["NOT_PASSED", "continuation_evaluator", "inconclusive", "separation_worst", "window_ends"]
