"""The core's attitude control loop, written once with CasADi operations
(issue 27; docs/conventions.md, "The core's control loop").

With ``[core.control]`` the core's rotation is no longer prescribed: it
follows Euler's equation (paper Eq. 2) under the mechanism's reaction
(Eq. 14b), a constant ``disturbance_moment`` and the control moment, which
tracks the prescribed attitude of ``[core]`` (its ``rates`` or
``attitude_table``, the reference).

Frames and signs (core body axes B_0 throughout):

* attitude error ``e = vee(½ (R_e − R_eᵀ))`` with ``R_e = R_refᵀ R``, the
  actual body frame relative to the reference one; ``e = sin(φ) n`` for a
  rotation φ about the unit axis n, so ``e ≈ φ n`` for small errors and the
  error angle is ``φ = atan2(|e|, (tr R_e − 1)/2)``;
* rate error ``ė = ω − R_eᵀ ω_ref`` (the reference rates seen in the
  actual body axes);
* command per axis ``u_i = −(kp_i e_i + kd_i ė_i + ki_i z_i)``, with
  ``dz/dt = e`` the integral of the error;
* saturation ``sat(u_i) = min(max(u_i, −u_max,i), u_max,i)``;
* actuator ``τ dM/dt = sat(u) − M`` (the applied moment M); with τ = 0 the
  applied moment is ``sat(u)`` itself;
* Euler ``I ω̇ = M_dist + M − ω × I ω`` (I the diagonal ``core.inertia``).

The loop's states are a block at the end of the state vector
(:data:`designer.model.state.CONTROL_STATES`): the quaternion of B_0 in C,
the rate offset ``δω = ω − ω_ref(0)`` (zero at t = 0 whatever the
reference, so the initial state is one constant vector), the applied
moment and the error integral; all zero but the quaternion's scalar at
t = 0: the loop starts on its reference, trimmed.
"""

from __future__ import annotations

import casadi as ca

from designer.model.rotations import quat_derivative

OUTPUTS = ("attitude_error", "rate_error", "applied_moment", "command", "error_angle",
           "rate_error_magnitude")
"""Columns of the model's ``control`` function, in order: the attitude
error e (3) [rad], the rate error ė (3) [rad/s], the applied moment M (3)
[N m], the unsaturated command u (3) [N m], the error angle φ [rad] and
|ė| [rad/s] (14 values in all)."""

ERROR = slice(0, 3)
RATE = slice(3, 6)
APPLIED = slice(6, 9)
COMMAND = slice(9, 12)
ANGLE = 12
RATE_MAGNITUDE = 13
"""The columns of :data:`OUTPUTS` by name."""


def vee_skew(R):
    """``vee(½ (R − Rᵀ))``: ``sin(φ) n`` of the rotation R (φ about n)."""
    return 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])


def errors(R, w, R_ref, w_ref):
    """Attitude error e [rad], rate error ė [rad/s] and error angle φ [rad]
    of the core (body axes) against its reference."""
    R_e = ca.mtimes(R_ref.T, R)
    e = vee_skew(R_e)
    rate = w - ca.mtimes(R_e.T, w_ref)
    angle = ca.atan2(ca.norm_2(e), 0.5 * (R_e[0, 0] + R_e[1, 1] + R_e[2, 2] - 1))
    return e, rate, angle


def modal_gains(inertia, bandwidth, damping) -> tuple:
    """(kp, kd) per axis [N m/rad, N m s/rad] of the bandwidth ω_n [rad/s]
    and damping ratio ζ: ``kp = I ω_n²``, ``kd = 2 ζ ω_n I``."""
    return inertia * bandwidth ** 2, 2 * damping * bandwidth * inertia


def command(kp, kd, ki, e, rate, z):
    """The unsaturated control command u [N m] per body axis."""
    return -(kp * e + kd * rate + ki * z)


def saturate(u, u_max):
    """u clipped to ±u_max per axis (``u_max`` None: unsaturated)."""
    if u_max is None:
        return u
    return ca.fmin(ca.fmax(u, -u_max), u_max)


def applied_moment(M_state, u_sat, tau):
    """The moment the actuators apply [N m]: the lag's state, or the
    saturated command itself when τ = 0."""
    return ca.if_else(tau > 0, M_state, u_sat)


def block_derivative(q, w, M_state, e, u_sat, tau, inertia, M_dist):
    """d/dt of the loop's block (quaternion, rate offset, applied moment,
    error integral), given the disturbance M_dist [N m] on the core."""
    M = applied_moment(M_state, u_sat, tau)
    w_dot = (M_dist + M - ca.cross(w, inertia * w)) / inertia
    M_dot = ca.if_else(tau > 0, (u_sat - M_state) / ca.fmax(tau, 1e-300), ca.SX.zeros(3))
    return ca.vertcat(quat_derivative(q, w), w_dot, M_dot, e)


def attitude(block, w_ref0):
    """Quaternion ``q_CB0`` and body rates [rad/s] of the core from the
    loop's block (its rate offset plus the reference's rates at t = 0)."""
    return block[0:4], block[4:7] + w_ref0
