"""Rotations written once with CasADi operations.

Every function accepts CasADi symbols (SX/MX) as well as numbers; numbers
come back as ``casadi.DM``. Conventions (docs/conventions.md §2):

* ``R_AB`` maps components in frame B to components in frame A
  (columns of ``R_AB`` are B's axes expressed in A).
* Quaternions are scalar-first ``[w, x, y, z]``; ``q_AB`` rotates B into A,
  so that ``quat_to_matrix(q_AB) == R_AB``.
* The paper's matrix ``[B]`` (S components -> body components) is
  ``R_SB.T``; the 3-2-1 angles are θ3 about X3, θ2 about the new X2, θ1 about
  the newest X1.
"""

from __future__ import annotations

import casadi as ca


def skew(v):
    """Cross-product matrix: ``skew(a) @ b == a x b``."""
    return ca.vertcat(
        ca.horzcat(0, -v[2], v[1]),
        ca.horzcat(v[2], 0, -v[0]),
        ca.horzcat(-v[1], v[0], 0),
    )


def rot_x(angle):
    """Active rotation about X1 by ``angle`` [rad] (the S frame of a
    strap-on at azimuth ``angle`` expressed in C: ``R_CS``)."""
    c, s = ca.cos(angle), ca.sin(angle)
    return ca.vertcat(
        ca.horzcat(1, 0, 0),
        ca.horzcat(0, c, -s),
        ca.horzcat(0, s, c),
    )


def quat_to_matrix(q):
    """Rotation matrix ``R_AB`` of the quaternion ``q_AB`` (normalised here,
    so integration drift of |q| never distorts a body)."""
    q = q / ca.sqrt(ca.dot(q, q))
    w, x, y, z = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
        ca.horzcat(2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
        ca.horzcat(2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)),
    )


def quat_multiply(p, q):
    """Hamilton product ``p ⊗ q`` (``q_AC = q_AB ⊗ q_BC``)."""
    pw, px, py, pz = p[0], p[1], p[2], p[3]
    qw, qx, qy, qz = q[0], q[1], q[2], q[3]
    return ca.vertcat(
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def quat_derivative(q, w_body):
    """Kinematics ``dq/dt = ½ q ⊗ [0, ω]`` with ω in body axes [rad/s]."""
    return 0.5 * quat_multiply(q, ca.vertcat(0, w_body))


def _axis_quat(axis: int, angle):
    half = angle / 2
    v = [0, 0, 0]
    v[axis] = ca.sin(half)
    return ca.vertcat(ca.cos(half), *v)


def quat_from_321(theta):
    """Quaternion ``q_SB`` of the 3-2-1 angles ``theta = (θ1, θ2, θ3)`` [rad]."""
    return quat_multiply(
        quat_multiply(_axis_quat(2, theta[2]), _axis_quat(1, theta[1])),
        _axis_quat(0, theta[0]),
    )


def angles_321(R_SB):
    """3-2-1 angles ``(θ1, θ2, θ3)`` [rad] of the body relative to S, from
    ``R_SB``. θ2 is singular at ±90°, which a separating strap-on never
    reaches; attitude is integrated as a quaternion, not as these angles."""
    B = R_SB.T  # the paper's [B]
    theta3 = ca.atan2(B[0, 1], B[0, 0])
    theta2 = ca.atan2(-B[0, 2], ca.sqrt(B[0, 0] ** 2 + B[0, 1] ** 2))
    theta1 = ca.atan2(B[1, 2], B[2, 2])
    return ca.vertcat(theta1, theta2, theta3)


def rates_from_321(theta, theta_dot):
    """Body rates ω [rad/s] from 3-2-1 angles and their time derivatives."""
    t1, t2 = theta[0], theta[1]
    d1, d2, d3 = theta_dot[0], theta_dot[1], theta_dot[2]
    return ca.vertcat(
        d1 - d3 * ca.sin(t2),
        d2 * ca.cos(t1) + d3 * ca.cos(t2) * ca.sin(t1),
        -d2 * ca.sin(t1) + d3 * ca.cos(t2) * ca.cos(t1),
    )


def quat_constant_rate(w_body, t):
    """Attitude ``q(t)`` reached from identity at constant body rates ``w_body``.

    Closed form ``[cos(a), sin(a) ω/|ω|]`` with ``a = |ω| t / 2``, written
    with Taylor series near ``a = 0`` so that it stays finite and smooth
    (and differentiable) at zero rate.
    """
    a2 = ca.dot(w_body, w_body) * t * t / 4
    a = ca.sqrt(ca.fmax(a2, 1e-12))
    small = a2 < 1e-12
    cos_a = ca.if_else(small, 1 - a2 / 2 + a2 * a2 / 24, ca.cos(a))
    sinc_a = ca.if_else(small, 1 - a2 / 6 + a2 * a2 / 120, ca.sin(a) / a)
    return ca.vertcat(cos_a, sinc_a * (t / 2) * w_body)
