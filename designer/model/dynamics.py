"""Equations of motion of a core and N strap-ons (paper Eqs. 1-5, 7-16).

The model is written once, symbolically (CasADi SX), in terms of

``x``     the state (below),
``t``     time since separation initiation [s],
``p``     the parameter vector (every number of the problem, by key path;
          see :mod:`designer.problem.paths`),
``mode``  0/1 flags of the hybrid system: which strap-ons are released,
          which springs are in contact, which thrusters burn, whether a
          finite black box pushes, which segment of the core's attitude
          table is running.

Within a mode the right-hand side is smooth; the simulator locates every
switch exactly (time events from the schedule, state events from the spring
deflections) and the collocation designer puts phase boundaries there.

State (all in SI units):

* core (body 0): ``x_c`` centre of mass in the C frame [m], ``v_c`` its
  velocity in the C frame [m/s];
* strap-on j = 1..N: ``x_j`` [m] and ``v_j`` [m/s] in the C frame,
  ``q_j`` the quaternion of B_j relative to S_j, ``w_j`` body rates in B_j
  [rad/s].

* with ``[core.control]``, the core's control loop after the strap-ons
  (:mod:`designer.model.control`): its attitude is then integrated, not
  prescribed.

With ``[aerodynamics]`` every body with coefficients takes its isolated
aerodynamic force and moment (:mod:`designer.model.aerodynamics`): the
strap-ons from their release, the core from t = 0 (its translation, and
its rotation under ``[core.control]``). Without it the model is built
exactly as before: no term is added.

Newton's law is integrated in the C frame, which is the paper's Eq. 1
(written in body axes, with the ε v ω term) rotated into C. Eq. 2 (Euler)
is integrated in body axes. A strap-on not yet released is not integrated:
its state is the rigid motion with the core (:meth:`attached_state`), and
the release jump sets its integrated state from it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from designer.model import aerodynamics, control, forces, geometry
from designer.model.rotations import (
    angles_321,
    quat_constant_rate,
    quat_derivative,
    quat_from_321,
    quat_to_matrix,
    rates_from_321,
    rot_x,
)
from designer.model.state import (
    CONTROL_STATES,
    CORE_STATES,
    POSITION,
    QUATERNION,
    RATES,
    STRAPON_STATES,
    VELOCITY,
    control_block,
    strapon_block,
    within,
)
from designer.problem.aerodynamics import COEFFICIENTS
from designer.problem.paths import numeric_leaves, problem_data

DEG = math.pi / 180


@dataclass(frozen=True)
class Body:
    """Kinematics of one body, symbolic.

    Attributes
    ----------
    x : SX 3
        Centre of mass in the C frame [m].
    v : SX 3
        Velocity relative to the C frame, in C axes [m/s].
    R : SX 3x3
        Body-to-C rotation ``R_CB``.
    w : SX 3
        Body rates in body axes [rad/s].
    q : SX 4
        Quaternion of the body relative to its S frame (C for the core).
    """

    x: ca.SX
    v: ca.SX
    R: ca.SX
    w: ca.SX
    q: ca.SX


@dataclass(frozen=True)
class Curve:
    """One use of a thrust-time curve (:class:`designer.problem.vehicle.ThrustCurve`).

    Attributes
    ----------
    prefix : str
        Key path of the curve (``strapons.thrust.curve``,
        ``mechanism.thrusters.<k>.curve``, ``core.thrust_curve``).
    start : tuple or None
        The time event the curve's time counts from (``("release", j,
        None)``, ``("ignition", j, k)``), None for t = 0.
    nodes : int
        Its number of nodes; one mode flag per segment, the last one the
        hold after the last node.
    strapon : int or None
        The strap-on it acts on (None: the core).
    """

    prefix: str
    start: tuple | None
    nodes: int
    strapon: int | None


@dataclass(frozen=True)
class ModeLayout:
    """Positions of the hybrid-mode flags in the ``mode`` vector."""

    n_strapons: int
    n_springs: int
    n_thrusters: int
    n_table: int
    curves: tuple = ()  # (strap-on or None, nodes) of each curve use, in the model's order

    @property
    def size(self) -> int:
        n = self.n_strapons
        return n + n * self.n_springs + n * self.n_thrusters + n + self.n_table + \
            sum(nodes for _, nodes in self.curves)

    def released(self, j: int) -> int:
        return j - 1

    def contact(self, j: int, spring: int) -> int:
        return self.n_strapons + (j - 1) * self.n_springs + spring

    def thruster(self, j: int, k: int) -> int:
        return self.n_strapons * (1 + self.n_springs) + (j - 1) * self.n_thrusters + k

    def black_box(self, j: int) -> int:
        return self.n_strapons * (1 + self.n_springs + self.n_thrusters) + j - 1

    def table_segment(self, k: int) -> int:
        return self.n_strapons * (2 + self.n_springs + self.n_thrusters) + k

    def curve_segment(self, c: int, i: int) -> int:
        """Flag of segment i of curve use c (on from node i to node i+1;
        the last one from the last node on)."""
        return self.n_strapons * (2 + self.n_springs + self.n_thrusters) + self.n_table + \
            sum(nodes for _, nodes in self.curves[:c]) + i

    def of_strapon(self, j: int) -> list[int]:
        """Every flag of strap-on j: released, its springs' contacts, its
        thrusters, its black box, its curves' segments."""
        own = [self.curve_segment(c, i) for c, (owner, nodes) in enumerate(self.curves)
               if owner == j for i in range(nodes)]
        return ([self.released(j)] + [self.contact(j, k) for k in range(self.n_springs)]
                + [self.thruster(j, k) for k in range(self.n_thrusters)] + [self.black_box(j)] + own)


def curve_uses(problem) -> list[Curve]:
    """Every use of a thrust-time curve in ``problem``: the core's, then per
    separating strap-on its tail-off and its thrusters' curves."""
    out = []
    if problem.core.thrust_curve is not None:
        out.append(Curve("core.thrust_curve", None, len(problem.core.thrust_curve.time), None))
    m = problem.mechanism
    thrusters = list(m.thrusters) if m.type == "thrusters" else []
    tail = problem.strapons.thrust.curve
    for j in problem.separating:
        if tail is not None:
            out.append(Curve("strapons.thrust.curve", ("release", j, None), len(tail.time), j))
        for k, thruster in enumerate(thrusters):
            if thruster.curve is not None:
                out.append(Curve(f"mechanism.thrusters.{k}.curve", ("ignition", j, k),
                                 len(thruster.curve.time), j))
    return out


class SeparationModel:
    """The symbolic model of one problem's structure.

    Structure (number of strap-ons, which separate, mechanism type, number
    of springs and thrusters, force-law kinds and table sizes) is fixed by
    the problem; every number is a parameter, so the compiled functions
    serve any values (scenarios, sweeps, design variables).

    Parameters
    ----------
    problem : designer.problem.Problem
    smooth_tables : bool
        Interpolate the aerodynamic tables by C1 cubic Hermite weights
        (:func:`designer.model.aerodynamics.smooth_weights`), the design
        NLP's form; False (the simulator's and every study's): linearly.

    Attributes
    ----------
    paths : list of str
        Key path of each entry of the parameter vector.
    p_nominal : ndarray
        The problem's own values of the parameter vector.
    functions : dict of casadi.Function
        ``rhs(x, t, p, mode) -> dx/dt``, ``effective(x, t, p, mode) -> x``
        (attached strap-ons replaced by their rigid motion),
        ``release_<j>(x, t, p, impulsive) -> x`` (release jump of strap-on j),
        ``deflection(x, t, p, mode) -> δ`` (N*S spring deflections [m]),
        ``spring_force(x, t, p, mode) -> S`` (N*S spring forces [N]),
        ``outputs(x, t, p, mode) -> (N+1)x12`` rows of trajectory.csv,
        ``disturbance(x, t, p, mode) -> [F; M]`` mechanism reaction on the
        core in core body axes [N, N m] (Eqs. 14a, 14b),
        ``poses(x, t, p, mode) -> (N+1)x12`` position and ``R_CB`` of every
        body (for numeric geometry such as collision libraries); with
        ``[core.control]`` ``control(x, t, p, mode)``
        (:data:`designer.model.control.OUTPUTS`); with ``[aerodynamics]``
        ``aerodynamics(x, t, p, mode) -> (N+1)x9`` each body's incidence,
        dynamic pressure and load
        (:data:`designer.model.aerodynamics.LOAD_COLUMNS`; zeros for a body
        without coefficients; a strap-on's row before its release is the
        load it would take, which acts from its release).
    """

    def __init__(self, problem, smooth_tables: bool = False):
        self.problem = problem
        self.smooth_tables = bool(smooth_tables)  # the design NLP's C1 form of the aerodynamic tables
        s = problem.strapons
        m = problem.mechanism
        self.n = s.count
        self.separating = problem.separating
        self.mechanism = m.type
        self.springs = list(m.springs) if m.type == "springs" else []
        self.thrusters = list(m.thrusters) if m.type == "thrusters" else []
        table = problem.core.attitude_table
        self.n_table = len(table.time) if table is not None else 0
        self.curves = curve_uses(problem)
        self.modes = ModeLayout(self.n, len(self.springs), len(self.thrusters), self.n_table,
                                tuple((c.strapon, c.nodes) for c in self.curves))
        self.control = problem.core.control
        self.aero = problem.aerodynamics
        self.nx = CORE_STATES + STRAPON_STATES * self.n + (CONTROL_STATES if self.control else 0)

        values = numeric_leaves(problem_data(problem))
        self.paths = list(values)
        self.index = {path: i for i, path in enumerate(self.paths)}
        self.p_nominal = np.array(list(values.values()), dtype=float)

        self.p = ca.SX.sym("p", len(self.paths))
        self.x = ca.SX.sym("x", self.nx)
        self.t = ca.SX.sym("t")
        self.mode = ca.SX.sym("mode", self.modes.size)
        self.functions = self._build()

    # ------------------------------------------------------------------
    # parameters

    def par(self, path: str) -> ca.SX:
        """The parameter at ``path`` (symbolic)."""
        return self.p[self.index[path]]

    def vec(self, path: str, n: int = 3) -> ca.SX:
        return ca.vertcat(*[self.par(f"{path}.{i}") for i in range(n)])

    def value(self, p_values: np.ndarray, path: str) -> float:
        """Numeric value of ``path`` in a parameter vector."""
        return float(p_values[self.index[path]])

    def parameter_vector(self, values: dict[str, float] | None = None) -> np.ndarray:
        """The nominal parameter vector with some entries replaced.

        Raises
        ------
        KeyError
            A path that is not a numeric key of this problem.
        """
        p = self.p_nominal.copy()
        for path, v in (values or {}).items():
            if path not in self.index:
                raise KeyError(path)
            p[self.index[path]] = v
        return p

    # ------------------------------------------------------------------
    # state slices

    @staticmethod
    def strapon_slice(j: int) -> slice:
        """Strap-on j's block in the state (:mod:`designer.model.state`)."""
        return strapon_block(j)

    @staticmethod
    def strapon_rate_slice(j: int) -> slice:
        """Strap-on j's body rates [rad/s] in the state."""
        return within(strapon_block(j), RATES)

    def control_slice(self) -> slice:
        """The core control loop's block in the state (with ``[core.control]``)."""
        return control_block(self.n)

    def azimuth(self, j: int):
        return geometry.strapon_azimuth(self.par("strapons.azimuth_deg") * DEG, self.n, j)

    def initial_offset(self, j: int):
        """Strap-on j's centre of mass relative to the core's at t = 0, C frame [m]."""
        return geometry.strapon_initial_position(
            self.par("strapons.radius"), self.par("strapons.height"), self.azimuth(j))

    # ------------------------------------------------------------------
    # core attitude (prescribed, Eq. 3, or closed-loop)

    def core_attitude(self, x, t, mode):
        """Quaternion ``q_CB0`` and body rates [rad/s] of the core at ``t``:
        the prescribed ones (ideal control), or the control loop's states."""
        if self.control is None:
            return self.core_reference(t, mode)
        return control.attitude(x[self.control_slice()], self._reference_rates_at_start())

    def _reference_rates_at_start(self):
        """The reference's body rates at t = 0 [rad/s]."""
        if self.n_table == 0:
            return self.vec("core.rates")
        slope = (self.vec("core.attitude_table.angles_deg.1") - self.vec("core.attitude_table.angles_deg.0")) \
            * DEG / (self.par("core.attitude_table.time.1") - self.par("core.attitude_table.time.0"))
        return rates_from_321(self.vec("core.attitude_table.angles_deg.0") * DEG, slope)

    def core_reference(self, t, mode):
        """The prescribed quaternion ``q_CB0`` and body rates [rad/s] at ``t``
        (``core.rates`` or ``core.attitude_table``; the control loop's
        reference)."""
        if self.n_table == 0:
            w = self.vec("core.rates")
            return quat_constant_rate(w, t), w
        K = self.n_table
        times = [self.par(f"core.attitude_table.time.{k}") for k in range(K)]
        angles = [self.vec(f"core.attitude_table.angles_deg.{k}") * DEG for k in range(K)]
        theta = mode[self.modes.table_segment(K - 1)] * angles[K - 1]
        theta_dot = ca.SX.zeros(3)
        for k in range(K - 1):
            flag = mode[self.modes.table_segment(k)]
            slope = (angles[k + 1] - angles[k]) / (times[k + 1] - times[k])
            theta = theta + flag * (angles[k] + slope * (t - times[k]))
            theta_dot = theta_dot + flag * slope
        return quat_from_321(theta), rates_from_321(theta, theta_dot)

    # ------------------------------------------------------------------
    # thrust-time curves

    def curve_factor(self, prefix: str, strapon: int | None, t, mode, start_time=0.0):
        """The factor of the curve at ``prefix`` used on ``strapon`` at
        ``t`` (its segment's flag times the linear interpolation, the last
        value held); None when there is no such curve (the thrust is then
        built exactly as without curves). ``start_time`` [s] (symbolic) is
        the time the curve counts from."""
        use = next((c for c, u in enumerate(self.curves) if u.prefix == prefix and u.strapon == strapon),
                   None)
        if use is None:
            return None
        K = self.curves[use].nodes
        times = [self.par(f"{prefix}.time.{i}") for i in range(K)]
        factors = [self.par(f"{prefix}.factor.{i}") for i in range(K)]
        tau = t - start_time
        value = mode[self.modes.curve_segment(use, K - 1)] * factors[K - 1]
        for i in range(K - 1):
            slope = (factors[i + 1] - factors[i]) / (times[i + 1] - times[i])
            value = value + mode[self.modes.curve_segment(use, i)] * (factors[i] + slope * (tau - times[i]))
        return value

    def _release_time(self, j: int):
        return self.par("strapons.release_time") + self.par(f"strapons.release_delay.{j - 1}")

    @staticmethod
    def _times(level, factor):
        """``level`` times a curve's factor (``level`` itself without a curve)."""
        return level if factor is None else level * factor

    # ------------------------------------------------------------------
    # kinematics

    def attached_state(self, x, t, mode, j: int):
        """State of strap-on j riding rigidly with the core (13-vector)."""
        q0, w0 = self.core_attitude(x, t, mode)
        R0 = quat_to_matrix(q0)
        r0 = self.initial_offset(j)
        R_CS = rot_x(self.azimuth(j))
        pos = x[POSITION] + ca.mtimes(R0, r0)
        vel = x[VELOCITY] + ca.mtimes(R0, ca.cross(w0, r0))
        # q_SB = q_SC ⊗ q_CB0 ⊗ q_CS: conjugation rotates the vector part.
        q = ca.vertcat(q0[0], ca.mtimes(R_CS.T, q0[1:4]))
        w = ca.mtimes(R_CS.T, w0)
        return ca.vertcat(pos, vel, q, w)

    def effective_state(self, x, t, mode):
        """``x`` with every unreleased strap-on replaced by its attached state."""
        parts = [x[0:CORE_STATES]]
        for j in range(1, self.n + 1):
            rel = mode[self.modes.released(j)]
            parts.append(rel * x[self.strapon_slice(j)] + (1 - rel) * self.attached_state(x, t, mode, j))
        if self.control is not None:
            parts.append(x[self.control_slice()])
        return ca.vertcat(*parts)

    def bodies(self, xe, t, mode) -> list[Body]:
        """Kinematics of the core and every strap-on from an effective state."""
        q0, w0 = self.core_attitude(xe, t, mode)
        out = [Body(xe[POSITION], xe[VELOCITY], quat_to_matrix(q0), w0, q0)]
        for j in range(1, self.n + 1):
            s = xe[self.strapon_slice(j)]
            q = s[QUATERNION]
            R = ca.mtimes(rot_x(self.azimuth(j)), quat_to_matrix(q))
            out.append(Body(s[POSITION], s[VELOCITY], R, s[RATES], q))
        return out

    # ------------------------------------------------------------------
    # aerodynamics (designer.model.aerodynamics)

    def _aero_coefficients(self, key: str) -> aerodynamics.BodyCoefficients | None:
        """Body ``key``'s (``core`` or ``strapons``) coefficients as
        symbols, or None when it has none (or there is no [aerodynamics])."""
        spec = getattr(self.aero, key, None) if self.aero is not None else None
        if spec is None:
            return None
        base = f"aerodynamics.{key}"
        par = lambda name: self.par(f"{base}.{name}")  # noqa: E731
        table = None
        if spec.table is not None:
            tb, t = f"{base}.table", spec.table
            na, nb = len(t.alpha_deg), len(t.beta_deg)
            grid = lambda name: [[self.par(f"{tb}.{name}.{i}.{k}") for k in range(nb)]  # noqa: E731
                                 for i in range(na)]
            table = ([self.par(f"{tb}.alpha_deg.{i}") for i in range(na)],
                     [self.par(f"{tb}.beta_deg.{k}") for k in range(nb)],
                     [grid(name) if getattr(t, name) is not None else None for name in COEFFICIENTS])
        return aerodynamics.BodyCoefficients(
            par("reference_area"), par("reference_length"), self.vec(f"{base}.moment_reference_point"),
            [par(f"{name}0") for name in COEFFICIENTS],
            par("CN_alpha"), par("CY_beta"), par("Cm_alpha"), par("Cn_beta"), par("Cmq"), par("Cnr"),
            table, par("force_factor"), par("moment_factor"), self.smooth_tables)

    def aero_load(self, body: Body, key: str):
        """Force [N] and moment about the centre of mass [N m], body axes,
        and the :data:`designer.model.aerodynamics.LOAD_COLUMNS` row of
        ``body`` with the coefficients of ``key`` (``core`` or
        ``strapons``); None when that body has none."""
        c = self._aero_coefficients(key)
        if c is None:
            return None
        a = "aerodynamics"
        speed = self.par(f"{a}.speed")
        air = speed * aerodynamics.free_stream_direction(self.par(f"{a}.alpha_deg") * DEG,
                                                         self.par(f"{a}.beta_deg") * DEG)
        return aerodynamics.loads(c, body.R, body.w, body.v, air, self.par(f"{a}.q"), speed)

    def aero_rows(self, xe, t, mode):
        """Rows of the ``aerodynamics`` function for bodies 0..N: each
        body's isolated load plus, with ``[aerodynamics.proximity]``, a
        strap-on's increment load and the core's reaction to the released
        strap-ons' increments (force and moment columns)."""
        bodies = self.bodies(xe, t, mode)
        prox = self.proximity_loads(bodies, mode)
        rows = []
        for j, b in enumerate(bodies):
            load = self.aero_load(b, "core" if j == 0 else "strapons")
            row = load[2] if load is not None else ca.SX.zeros(len(aerodynamics.LOAD_COLUMNS))
            if prox is not None:
                if j == 0:
                    F0 = sum((prox[k][2] for k in prox), ca.SX.zeros(3))
                    M0 = sum((prox[k][3] for k in prox), ca.SX.zeros(3))
                    row = ca.vertcat(row[0:3], row[3:6] + F0, row[6:9] + M0)
                else:
                    row = ca.vertcat(row[0:3], row[3:6] + prox[j][0], row[6:9] + prox[j][1])
            rows.append(row.T)
        return ca.vertcat(*rows)

    def _proximity_table(self) -> aerodynamics.ProximityIncrements | None:
        """``[aerodynamics.proximity]`` as symbols, or None."""
        t = getattr(self.aero, "proximity", None) if self.aero is not None else None
        if t is None:
            return None
        base = "aerodynamics.proximity"
        shape = t.shape()

        def nested(name, level=0, prefix=""):
            if level == len(shape):
                return self.par(f"{base}.{name}{prefix}")
            return [nested(name, level + 1, f"{prefix}.{i}") for i in range(shape[level])]

        return aerodynamics.ProximityIncrements(
            list(t.axes), [[self.par(f"{base}.{a}.{i}") for i in range(n)] for a, n in zip(t.axes, shape)],
            [nested(name) if getattr(t, name) is not None else None for name in COEFFICIENTS],
            self.par(f"{base}.factor"), self.smooth_tables)

    def proximity_coordinates(self, bodies, j: int) -> dict:
        """Strap-on j's coordinates relative to the core (gap [m], axial [m],
        theta2, theta3 [deg]; :func:`designer.model.aerodynamics.proximity_coordinates`)."""
        return aerodynamics.proximity_coordinates(bodies[0], bodies[j], self.par("core.diameter"),
                                                  self.par("strapons.diameter"), self.par("strapons.height"))

    def proximity_loads(self, bodies, mode) -> dict | None:
        """Per strap-on j: ``(F, M, F0, M0)``, its increment force [N] and
        moment about its centre of mass [N m] in its body axes, and the
        reaction on the core [N, N m about the core's centre of mass, core
        body axes], the reaction only once j is released; None without
        ``[aerodynamics.proximity]``."""
        table = self._proximity_table()
        if table is None:
            return None
        c = self._aero_coefficients("strapons")
        assert c is not None  # the checks require [aerodynamics.strapons] with a proximity table
        q = self.par("aerodynamics.q")
        out = {}
        core = bodies[0]
        for j in range(1, self.n + 1):
            b = bodies[j]
            dC = aerodynamics.increments(table, self.proximity_coordinates(bodies, j))
            F, M_ref, M = aerodynamics.increment_wrench(c, dC, q)
            point = b.x + ca.mtimes(b.R, c.reference_point)
            F0, M0 = aerodynamics.reaction_on_core(F, M_ref, b.R, point, core.R, core.x)
            rel = mode[self.modes.released(j)]
            out[j] = (F, M, rel * F0, rel * M0)
        return out

    def proximity_outputs(self, xe, t, mode):
        """Rows (N x axes) of every strap-on's proximity coordinates on the
        table's axes, in the table's units (the ``proximity`` function)."""
        bodies = self.bodies(xe, t, mode)
        axes = self.aero.proximity.axes
        rows = []
        for j in range(1, self.n + 1):
            coords = self.proximity_coordinates(bodies, j)
            rows.append(ca.horzcat(*[coords[a] for a in axes]))
        return ca.vertcat(*rows)

    # ------------------------------------------------------------------
    # mechanism

    def _spring_law(self, k: int, deflection):
        spring = self.springs[k]
        base = f"mechanism.springs.{k}"
        if spring.law == "linear":
            return forces.spring_force_linear(deflection, self.par(f"{base}.stiffness"))
        if spring.law == "polynomial":
            n = len(spring.force_polynomial)
            return forces.spring_force_polynomial(
                deflection, [self.par(f"{base}.force_polynomial.{i}") for i in range(n)])
        n = len(spring.force_table.deflection)
        return forces.spring_force_table(
            deflection,
            [self.par(f"{base}.force_table.deflection.{i}") for i in range(n)],
            [self.par(f"{base}.force_table.force.{i}") for i in range(n)])

    def spring_geometry(self, bodies: list[Body], j: int, k: int):
        """Deflection δ [m] and unit vector ν (core to strap-on, C frame) of
        spring k of strap-on j (Eqs. 7-12)."""
        base = f"mechanism.springs.{k}"
        e = self.vec(f"{base}.core_point")
        f = self.vec(f"{base}.strapon_point")
        phi = self.azimuth(j)
        core, sj = bodies[0], bodies[j]
        alpha, beta = geometry.spring_attachments(sj.x, sj.R, core.x, core.R, phi, e, f)
        alpha0, beta0 = geometry.spring_attachments(
            self.initial_offset(j), rot_x(phi), ca.SX.zeros(3), ca.SX.eye(3), phi, e, f)
        q = ca.norm_2(alpha - beta)
        Q = ca.norm_2(alpha0 - beta0)
        deflection = self.par(f"{base}.compression") - (q - Q)
        return deflection, (alpha - beta) / q

    def spring_forces(self, bodies, mode):
        """Per (j, k): (δ, S, ν) with S the force [N] acting while in
        contact: the spring law times strap-on j's ``spring_force_factor``
        (1 unless a scenario makes one strap-on's springs weaker)."""
        out = {}
        for j in range(1, self.n + 1):
            for k in range(len(self.springs)):
                deflection, nu = self.spring_geometry(bodies, j, k)
                S = mode[self.modes.contact(j, k)] * mode[self.modes.released(j)] * \
                    self.par(f"strapons.spring_force_factor.{j - 1}") * self._spring_law(k, deflection)
                out[j, k] = (deflection, S, nu)
        return out

    def strapon_body_loads(self, bodies, j: int, mode, t=None):
        """Force and moment on strap-on j from residual thrust, side thrusters
        and a finite black box, in its body axes [N, N m] (Eqs. 4, 5, 15);
        ``t`` [s] for thrust-time curves."""
        own = lambda key: self.par(f"strapons.{key}.{j - 1}")  # noqa: E731  (this strap-on's entry)
        release = self._release_time(j)
        F = forces.thrust_vector(
            self._times(self.par("strapons.thrust.magnitude") * own("thrust_factor"),
                        self.curve_factor("strapons.thrust.curve", j, t, mode, release)),
            (self.par("strapons.thrust.cant_deg") + own("cant_error_deg")) * DEG,
            (self.par("strapons.thrust.cant_azimuth_deg") + own("cant_azimuth_error_deg")) * DEG)
        M = ca.cross(self.vec("strapons.thrust.point"), F)
        for k in range(len(self.thrusters)):
            base = f"mechanism.thrusters.{k}"
            ignition = release + self.par(f"{base}.burn.0") + self.par(f"{base}.ignition_delay")
            Fk = mode[self.modes.thruster(j, k)] * forces.thrust_vector(
                self._times(self.par(f"{base}.thrust"), self.curve_factor(f"{base}.curve", j, t, mode, ignition)),
                self.par(f"{base}.cant_deg") * DEG,
                self.par(f"{base}.cant_azimuth_deg") * DEG)
            F = F + Fk
            M = M + ca.cross(self.vec(f"{base}.point"), Fk)
        if self.mechanism == "black_box":
            on = mode[self.modes.black_box(j)]
            tau = ca.fmax(self.par("mechanism.duration"), 1e-12)
            F = F + on * self.par("strapons.mass") * self.vec("mechanism.delta_velocity") / tau
            M = M + on * self.vec("strapons.inertia") * self.vec("mechanism.delta_rate") / tau
        return F, M

    # ------------------------------------------------------------------
    # equations of motion

    def rhs(self, x, t, mode):
        """dx/dt (Eqs. 1, 2, 16 with 3 for the core)."""
        xe = self.effective_state(x, t, mode)
        bodies = self.bodies(xe, t, mode)
        springs = self.spring_forces(bodies, mode)
        core = bodies[0]
        F_core = ca.mtimes(core.R, ca.vertcat(
            self._times(self.par("core.thrust"), self.curve_factor("core.thrust_curve", None, t, mode)), 0, 0))
        parts = []
        I = self.vec("strapons.inertia")
        m = self.par("strapons.mass")
        prox = self.proximity_loads(bodies, mode) if self.aero is not None else None
        for j in range(1, self.n + 1):
            b = bodies[j]
            F_b, M_b = self.strapon_body_loads(bodies, j, mode, t)
            load = self.aero_load(b, "strapons") if self.aero is not None else None
            if load is not None:
                F_b, M_b = F_b + load[0], M_b + load[1]
            if prox is not None:  # its proximity increment (the core takes the reaction)
                F_b, M_b = F_b + prox[j][0], M_b + prox[j][1]
            F_c = ca.mtimes(b.R, F_b)
            for k in range(len(self.springs)):
                _, S, nu = springs[j, k]
                F_c = F_c + S * nu
                F_core = F_core - S * nu
                f = self.vec(f"mechanism.springs.{k}.strapon_point")
                M_b = M_b + ca.cross(f, ca.mtimes(b.R.T, S * nu))
            w = b.w
            w_dot = (M_b - ca.cross(w, I * w)) / I
            rel = mode[self.modes.released(j)]
            parts.append(rel * ca.vertcat(b.v, F_c / m, quat_derivative(b.q, w), w_dot))
        if prox is not None:  # the reaction to the released strap-ons' increments
            for j in range(1, self.n + 1):
                F_core = F_core + ca.mtimes(core.R, prox[j][2])
        load = self.aero_load(core, "core") if self.aero is not None else None
        if load is not None:
            F_core = F_core + ca.mtimes(core.R, load[0])
        core_dot = ca.vertcat(core.v, F_core / self.par("core.mass"))
        if self.control is not None:
            parts.append(self._control_derivative(xe, t, mode, bodies, springs,
                                                  None if load is None else load[1], prox))
        return ca.vertcat(core_dot, *parts)

    # ------------------------------------------------------------------
    # the core's control loop (designer.model.control)

    def _control_parameters(self) -> dict:
        """The loop's gains, limits and lag as symbols."""
        c = self.control
        inertia = self.vec("core.inertia")
        base = "core.control"
        if c.modal:
            kp, kd = control.modal_gains(inertia, self.vec(f"{base}.bandwidth_rad_s"),
                                         self.vec(f"{base}.damping_ratio"))
        else:
            kp, kd = self.vec(f"{base}.kp"), self.vec(f"{base}.kd")
        return {"kp": kp, "kd": kd, "ki": self.vec(f"{base}.ki"), "inertia": inertia,
                "u_max": None if c.max_moment is None else self.vec(f"{base}.max_moment"),
                "tau": self.par(f"{base}.actuator_time_constant"),
                "disturbance": self.vec(f"{base}.disturbance_moment")}

    def _control_law(self, xe, t, mode, bodies):
        """(e, ė, φ, u, sat(u), M applied) of the loop at an effective state."""
        c = self._control_parameters()
        block = xe[self.control_slice()]
        q_ref, w_ref = self.core_reference(t, mode)
        e, rate, angle = control.errors(bodies[0].R, bodies[0].w, quat_to_matrix(q_ref), w_ref)
        u = control.command(c["kp"], c["kd"], c["ki"], e, rate, block[10:13])
        u_sat = control.saturate(u, c["u_max"])
        return e, rate, angle, u, u_sat, control.applied_moment(block[7:10], u_sat, c["tau"])

    def _control_derivative(self, xe, t, mode, bodies, springs, M_aero=None, proximity=None):
        """d/dt of the loop's block; the core's disturbance is the springs'
        reaction (Eq. 14b) with, under ``[aerodynamics.proximity]``, the
        reaction to the strap-ons' increments (``proximity``:
        :meth:`proximity_loads`), the constant ``disturbance_moment`` and,
        with ``[aerodynamics.core]``, the core's aerodynamic moment
        ``M_aero`` about its centre of mass [N m, body axes]."""
        c = self._control_parameters()
        block = xe[self.control_slice()]
        e, _, _, _, u_sat, _ = self._control_law(xe, t, mode, bodies)
        _, M_mech = self._core_reaction(bodies, springs, proximity)
        M_dist = M_mech + c["disturbance"]
        if M_aero is not None:
            M_dist = M_dist + M_aero
        return control.block_derivative(block[0:4], bodies[0].w, block[7:10], e, u_sat, c["tau"],
                                        c["inertia"], M_dist)

    def control_outputs(self, xe, t, mode):
        """The loop's row (:data:`designer.model.control.OUTPUTS`): e [rad],
        ė [rad/s], applied moment [N m], command [N m], φ [rad], |ė| [rad/s]."""
        bodies = self.bodies(xe, t, mode)
        e, rate, angle, u, _, M = self._control_law(xe, t, mode, bodies)
        return ca.vertcat(e, rate, M, u, angle, ca.norm_2(rate))

    def release(self, x, t, mode, j: int, impulsive):
        """State right after strap-on j is released at ``t``.

        It starts from its rigid motion with the core; a black box then adds
        Δx (S axes) to the position and Δθ to the 3-2-1 angles, and, when
        ``impulsive`` is 1, Δv to the body-axis velocity and Δω to the rates
        (Eq. 6, docs/conventions.md §2).
        """
        s = self.attached_state(x, t, mode, j)
        if self.mechanism != "black_box":
            return self._replace_strapon(x, j, s)
        R_CS = rot_x(self.azimuth(j))
        pos = s[POSITION] + ca.mtimes(R_CS, self.vec("mechanism.delta_position"))
        R_old = ca.mtimes(R_CS, quat_to_matrix(s[QUATERNION]))
        v_body = ca.mtimes(R_old.T, s[VELOCITY])
        theta = angles_321(quat_to_matrix(s[QUATERNION])) + self.vec("mechanism.delta_angle_deg") * DEG
        q = quat_from_321(theta)
        R_new = ca.mtimes(R_CS, quat_to_matrix(q))
        v = ca.mtimes(R_new, v_body + impulsive * self.vec("mechanism.delta_velocity"))
        w = s[RATES] + impulsive * self.vec("mechanism.delta_rate")
        return self._replace_strapon(x, j, ca.vertcat(pos, v, q, w))

    def _replace_strapon(self, x, j, s):
        sl = self.strapon_slice(j)
        return ca.vertcat(x[0:sl.start], s, x[sl.stop:])

    def outputs(self, xe, t, mode):
        """Rows of trajectory.csv for bodies 0..N: position [m] (C frame),
        3-2-1 angles [rad] (B rel. S, or C for the core), velocity relative
        to C in body axes [m/s], body rates [rad/s]."""
        rows = []
        for b in self.bodies(xe, t, mode):
            R_rel = quat_to_matrix(b.q)
            rows.append(ca.horzcat(b.x.T, angles_321(R_rel).T, ca.mtimes(b.R.T, b.v).T, b.w.T))
        return ca.vertcat(*rows)

    def poses(self, xe, t, mode):
        """Rows for bodies 0..N: centre of mass in C [m] and the body-to-C
        rotation ``R_CB`` flattened column by column (12 columns)."""
        return ca.vertcat(*[ca.horzcat(b.x.T, ca.vec(b.R).T) for b in self.bodies(xe, t, mode)])

    def disturbance(self, xe, t, mode):
        """Reaction of the strap-ons on the core in core body axes: force
        [N] (Eq. 14a) and moment about its centre of mass [N m] (Eq. 14b),
        the springs' and, with ``[aerodynamics.proximity]``, the reaction
        to the released strap-ons' increment loads."""
        bodies = self.bodies(xe, t, mode)
        prox = self.proximity_loads(bodies, mode) if self.aero is not None else None
        return ca.vertcat(*self._core_reaction(bodies, self.spring_forces(bodies, mode), prox))

    def _core_reaction(self, bodies, springs, proximity=None):
        """The springs' force [N] and moment about the centre of mass [N m]
        on the core, core body axes (Eqs. 14a, 14b), plus the reaction to
        the strap-ons' proximity increments (``proximity``:
        :meth:`proximity_loads`)."""
        R0 = bodies[0].R
        F = ca.SX.zeros(3)
        M = ca.SX.zeros(3)
        for (j, k), (_, S, nu) in springs.items():
            e_j = ca.mtimes(rot_x(self.azimuth(j)), self.vec(f"mechanism.springs.{k}.core_point"))
            Fk = -S * ca.mtimes(R0.T, nu)
            F = F + Fk
            M = M + ca.cross(e_j, Fk)
        if proximity is not None:
            for j in sorted(proximity):
                F = F + proximity[j][2]
                M = M + proximity[j][3]
        return F, M

    # ------------------------------------------------------------------

    def _build(self) -> dict[str, ca.Function]:
        x, t, p, mode = self.x, self.t, self.p, self.mode
        xe = self.effective_state(x, t, mode)
        bodies = self.bodies(xe, t, mode)
        springs = self.spring_forces(bodies, mode)
        deflection = ca.vertcat(*[springs[key][0] for key in sorted(springs)]) if springs else ca.SX.zeros(0)
        force = ca.vertcat(*[springs[key][1] for key in sorted(springs)]) if springs else ca.SX.zeros(0)
        impulsive = ca.SX.sym("impulsive")
        fns = {
            "rhs": ca.Function("rhs", [x, t, p, mode], [self.rhs(x, t, mode)]),
            "effective": ca.Function("effective", [x, t, p, mode], [xe]),
            "deflection": ca.Function("deflection", [x, t, p, mode], [deflection]),
            "spring_force": ca.Function("spring_force", [x, t, p, mode], [force]),
            "outputs": ca.Function("outputs", [x, t, p, mode], [self.outputs(xe, t, mode)]),
            "disturbance": ca.Function("disturbance", [x, t, p, mode], [self.disturbance(xe, t, mode)]),
            "poses": ca.Function("poses", [x, t, p, mode], [self.poses(xe, t, mode)]),
        }
        if self.control is not None:
            fns["control"] = ca.Function("control", [x, t, p, mode], [self.control_outputs(xe, t, mode)])
        if self.aero is not None:
            fns["aerodynamics"] = ca.Function("aerodynamics", [x, t, p, mode], [self.aero_rows(xe, t, mode)])
            if self.aero.proximity is not None:
                fns["proximity"] = ca.Function("proximity", [x, t, p, mode],
                                               [self.proximity_outputs(xe, t, mode)])
        for j in self.separating:
            fns[f"release_{j}"] = ca.Function(
                f"release_{j}", [x, t, p, mode, impulsive], [self.release(x, t, mode, j, impulsive)])
        return fns

    def initial_state(self) -> np.ndarray:
        """State at t = 0 before any release: the core at the origin at rest
        relative to C (and on its reference attitude, with a control loop);
        strap-on entries are filled at release."""
        x0 = self.__dict__.get("_initial_state")
        if x0 is None:
            x0 = np.zeros(self.nx)
            for j in range(1, self.n + 1):
                x0[self.strapon_slice(j).start + 6] = 1.0  # identity quaternion
            if self.control is not None:  # on its reference (identity at t = 0), trimmed
                x0[self.control_slice().start] = 1.0
            self.__dict__["_initial_state"] = x0
        return x0.copy()
