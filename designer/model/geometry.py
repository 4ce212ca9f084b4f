"""Geometry of the vehicle at t = 0 (docs/conventions.md §2), written once.

The functions take numbers or CasADi symbols; the model uses them with
symbolic parameters, validation with the problem's numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from designer.model.rotations import rot_x


def _vec(v):
    return ca.DM(list(v)) if isinstance(v, (list, tuple)) else v


def strapon_azimuth(azimuth_1, count: int, number: int):
    """Azimuth φ_j [rad] of strap-on ``number`` (1-based) in a ring of
    ``count``, from φ_1 = ``azimuth_1`` [rad], equally spaced toward X_C3."""
    return azimuth_1 + (number - 1) * 2 * math.pi / count


def strapon_initial_position(radius, height, azimuth):
    """Strap-on centre of mass at t = 0 in the C frame [m]."""
    return ca.vertcat(height, radius * ca.cos(azimuth), radius * ca.sin(azimuth))


def spring_attachments(x_strapon, R_CB_strapon, x_core, R_CB_core, azimuth, core_point, strapon_point):
    """Spring end points in the C frame (paper Eqs. 7-8).

    Parameters
    ----------
    x_strapon, x_core : 3-vectors
        Centres of mass in the C frame [m].
    R_CB_strapon, R_CB_core : 3x3
        Body-to-C rotations.
    azimuth : scalar
        Strap-on azimuth φ_j [rad]; ``core_point`` is given for a strap-on at
        azimuth 0 and turns with φ_j about X_C1.
    core_point, strapon_point : 3-vectors
        e_p (core body frame) and f_p (strap-on body frame) [m].

    Returns
    -------
    alpha, beta : 3-vectors
        Strap-on end α_p and core end β_p in the C frame [m].
    """
    alpha = x_strapon + ca.mtimes(R_CB_strapon, _vec(strapon_point))
    beta = x_core + ca.mtimes(R_CB_core, ca.mtimes(rot_x(azimuth), _vec(core_point)))
    return alpha, beta


@dataclass(frozen=True)
class BodyDimensions:
    """Sizes of the core and of the (identical) strap-ons [m] at one
    parameter vector: what the figures draw, so that a run with
    ``values={"strapons.diameter": ...}`` draws the bodies it simulated."""

    core_diameter: float
    core_forward_length: float
    core_aft_length: float
    strapon_diameter: float
    strapon_forward_length: float
    strapon_aft_length: float


def body_dimensions(model, p) -> BodyDimensions:
    """The :class:`BodyDimensions` of parameter vector ``p`` of ``model``
    (a :class:`designer.model.dynamics.SeparationModel`)."""
    return BodyDimensions(**{f"{body}_{size}": model.value(p, f"{section}.{size}")
                             for body, section in (("core", "core"), ("strapon", "strapons"))
                             for size in ("diameter", "forward_length", "aft_length")})


def radial_plane(core, strapon):
    """A strap-on in its current radial plane through the core's axis.

    Parameters
    ----------
    core, strapon : designer.model.dynamics.Body
        (or any object with ``x``, the centre of mass in C [m], and ``R``,
        the body-to-C rotation).

    Returns
    -------
    r : SX
        Distance of the strap-on's centre of mass from the core's axis [m].
    h : SX
        Its height above the core's centre of mass along that axis [m].
    theta3 : SX
        Tilt of its axis from the core's axis in that plane [rad],
        positive nose outward.

    :func:`radial_frame` gives the plane's unit vectors and the tilt out
    of it as well.
    """
    axis = core.R[:, 0]
    d = strapon.x - core.x
    h = ca.dot(d, axis)
    d_perp = d - h * axis
    r = ca.norm_2(d_perp)
    e_r = d_perp / r
    s = strapon.R[:, 0]
    theta3 = ca.atan2(ca.dot(s, e_r), ca.dot(s, axis))
    return r, h, theta3


def radial_frame(core, strapon):
    """The radial plane of :func:`radial_plane` with its unit vectors and
    the tilt out of it.

    Returns
    -------
    r, h, theta3 : SX
        As :func:`radial_plane` [m, m, rad].
    theta2 : SX
        Tilt of the strap-on's axis out of the radial plane [rad],
        ``asin(s · e_t)`` with ``e_t = e_1 × e_r`` (e_1 the core's axis,
        e_r the radial direction, both C axes): positive toward e_t.
    """
    axis = core.R[:, 0]
    d = strapon.x - core.x
    h = ca.dot(d, axis)
    d_perp = d - h * axis
    r = ca.norm_2(d_perp)
    e_r = d_perp / r
    e_t = ca.cross(axis, e_r)
    s = strapon.R[:, 0]
    along, out, across = ca.dot(s, axis), ca.dot(s, e_r), ca.dot(s, e_t)
    theta3 = ca.atan2(out, along)
    theta2 = ca.atan2(across, ca.sqrt(along ** 2 + out ** 2))
    return r, h, theta3, theta2
