"""The envelope's box and ellipse stay inside the swept square: the convex
programs keep them in only to their solvers' tolerance, and the
atmospheric envelope's box came out 1.7e-4 Pa below q = 0 (a dynamic
pressure no problem file may hold) before
:func:`designer.studies.region.within_unit_square` cut it."""

from __future__ import annotations

import numpy as np

from designer.studies.region import within_unit_square


def test_a_box_past_an_edge_is_cut_and_one_inside_is_untouched():
    c, w = np.array([0.0733, 0.5]), np.array([0.0733000029, 0.4999998])
    C, d = np.diag([0.05, 0.3]), np.array([0.3, 0.5])
    c2, w2, C2 = within_unit_square(c, w, C, d)
    assert (c2 - w2)[0] == 0.0 and (c2 + w2)[0] == c[0] + w[0]
    assert np.array_equal(C2, C)  # the ellipse was inside
    inside = within_unit_square(np.array([0.5, 0.5]), np.array([0.2, 0.3]), C, d)
    assert np.array_equal(inside[0], [0.5, 0.5]) and np.array_equal(inside[1], [0.2, 0.3])


def test_an_ellipse_past_an_edge_shrinks_about_its_centre():
    C, d = np.array([[0.081, 0.01], [0.0, 0.4]]), np.array([0.08, 0.5])
    _, _, C2 = within_unit_square(np.array([0.5, 0.5]), np.array([0.1, 0.1]), C, d)
    extent = np.sqrt(np.sum(C2 ** 2, axis=1))
    assert abs(extent[0] - d[0]) <= 1e-15  # touches the edge q = 0, no further
    factor = C2[0, 0] / C[0, 0]
    np.testing.assert_allclose(C2, factor * C, rtol=1e-15, atol=0)  # one factor: the shape kept
