"""Hand-written numpy + scipy baseline for the strap-on separation equations.

This is what a user would write without ``designer``: the paper's Eqs. 1-5,
15 and 16 (Lochan, Adimurthy, Kumar) for a side-thruster mechanism and a
non-rotating core, integrated with ``scipy.integrate.solve_ivp`` (DOP853).
It reads the TOML problem file with ``tomllib`` and does NOT import designer.

Model (SI units throughout; gravity ignored, the C frame is inertial):

* core (body 0): translation only, thrust ``core.thrust`` [N] along X_C1,
  attitude fixed to the C frame, mass ``core.mass`` [kg];
* separating strap-ons (bodies 1..N): 6-DOF.  State per strap-on: centre of
  mass position [m] and velocity [m/s] in the C frame, the unit quaternion
  (scalar first) of the body frame B relative to its S frame, and body rates
  [rad/s] driven by Euler's equations with principal inertia [kg m^2];
* attached (non-separating) strap-ons ride rigidly with the core (geometry
  only; their mass is already in ``core.mass``).

Strap-on forces in body axes: residual thrust T (cos eta, sin eta cos psi,
sin eta sin psi) at point b (moment b x F), plus every side thruster likewise
while ``burn[0] <= t < burn[1]``.  Release times must be zero.  Thruster
switching is handled by splitting the integration at the burn start/end
times, so the integrator never steps across a discontinuity.
"""
from __future__ import annotations

import tomllib

import numpy as np
from scipy.integrate import solve_ivp


def thrust_vector(magnitude, cant_deg, cant_azimuth_deg):
    """Body-axis thrust vector [N] of Eq. 4: T (cos eta, sin eta cos psi, sin eta sin psi)."""
    eta, psi = np.radians(cant_deg), np.radians(cant_azimuth_deg)
    return magnitude * np.array([np.cos(eta), np.sin(eta) * np.cos(psi), np.sin(eta) * np.sin(psi)])


def quat_to_matrix(q):
    """Rotation matrix (body -> S components) of the quaternion q = (w, x, y, z), normalised here."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quat_rate(q, w):
    """Quaternion derivative q' = 1/2 q (x) (0, w), w the body rates [rad/s]."""
    q0, q1, q2, q3 = q
    w1, w2, w3 = w
    return 0.5 * np.array([
        -q1 * w1 - q2 * w2 - q3 * w3,
        q0 * w1 + q2 * w3 - q3 * w2,
        q0 * w2 - q1 * w3 + q3 * w1,
        q0 * w3 + q1 * w2 - q2 * w1,
    ])


def load(path):
    """Read a thrusters-type, non-rotating-core problem into a plain dict of numpy arrays."""
    with open(path, "rb") as f:
        p = tomllib.load(f)
    core, so, mech = p["core"], p["strapons"], p["mechanism"]
    if mech["type"] != "thrusters":
        raise ValueError("baseline supports mechanism.type = 'thrusters' only")
    if any(core.get("rates", [0.0, 0.0, 0.0])):
        raise ValueError("baseline supports a non-rotating core only (core.rates = 0)")
    if so.get("release_time", 0.0) != 0.0:
        raise ValueError("baseline supports release_time = 0 only")
    n = so["count"]
    sep = so.get("separating", "all")
    separating = list(range(1, n + 1)) if sep == "all" else sorted(sep)
    phi = np.radians(so.get("azimuth_deg", 0.0)) + np.arange(n) * 2 * np.pi / n
    r, h = so["radius"], so.get("height", 0.0)
    # R_CS[j]: columns are X_S1, X_S2, X_S3 of strap-on j in C components.
    R_CS = np.array([[[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]] for a in phi])
    t = so["thrust"]
    thrusters = [dict(point=np.array(m["point"], float),
                      force=thrust_vector(m["thrust"], m["cant_deg"], m["cant_azimuth_deg"]),
                      burn=tuple(m["burn"])) for m in mech.get("thrusters", [])]
    return dict(
        n=n, separating=separating, duration=p["problem"]["duration"],
        output_step=p["problem"]["output_step"],
        core_mass=core["mass"], core_thrust=core["thrust"],
        mass=so["mass"], inertia=np.array(so["inertia"], float),
        pos0=np.array([[h, r * np.cos(a), r * np.sin(a)] for a in phi]), R_CS=R_CS,
        main_force=thrust_vector(t["magnitude"], t["cant_deg"], t["cant_azimuth_deg"]),
        main_point=np.array(t["point"], float), thrusters=thrusters,
    )


def make_rhs(m, active):
    """Right-hand side f(t, y) with the set of burning side thrusters fixed to ``active``.

    State y = [core x (3), core v (3)] + per separating strap-on
    [x (3), v (3), q (4), w (3)], positions [m] and velocities [m/s] in C.
    """
    F_b = m["main_force"] + sum(th["force"] for th in active)          # body-axis force [N]
    M_b = np.cross(m["main_point"], m["main_force"]) + sum(
        np.cross(th["point"], th["force"]) for th in active)            # body-axis moment [N m]
    I = m["inertia"]
    core_acc = np.array([m["core_thrust"] / m["core_mass"], 0.0, 0.0])
    R_CS = [m["R_CS"][j - 1] for j in m["separating"]]

    def rhs(t, y):
        dy = np.empty_like(y)
        dy[0:3] = y[3:6]
        dy[3:6] = core_acc
        for k, Rcs in enumerate(R_CS):
            s = 6 + 13 * k
            v, q, w = y[s + 3:s + 6], y[s + 6:s + 10], y[s + 10:s + 13]
            dy[s:s + 3] = v
            dy[s + 3:s + 6] = Rcs @ quat_to_matrix(q) @ F_b / m["mass"]
            dy[s + 6:s + 10] = quat_rate(q, w)
            dy[s + 10:s + 13] = (M_b - np.cross(w, I * w)) / I         # Euler's equations
        return dy

    return rhs


def simulate_baseline(path, rtol=1e-10, atol=1e-10, t_eval=None):
    """Simulate the problem at ``path``; return centre-of-mass positions [m] in the C frame.

    ``t_eval`` [s] defaults to 0, output_step, ..., duration.  The result has
    shape (len(t_eval), N+1, 3), body 0 the core.  Integration is split at every
    side-thruster ignition/cut-off inside the window.
    """
    m = load(path)
    T = m["duration"]
    if t_eval is None:
        t_eval = np.arange(0.0, T + 0.5 * m["output_step"], m["output_step"])
    t_eval = np.asarray(t_eval, float)
    ns = len(m["separating"])
    y = np.zeros(6 + 13 * ns)
    for k, j in enumerate(m["separating"]):                              # at rest relative to C
        y[6 + 13 * k:9 + 13 * k] = m["pos0"][j - 1]
        y[12 + 13 * k] = 1.0                                             # identity quaternion
    t_end = max(T, t_eval.max())
    cuts = sorted({0.0, t_end} | {b for th in m["thrusters"] for b in th["burn"] if 0.0 < b < t_end})
    Y = np.empty((len(t_eval), y.size))
    for a, b in zip(cuts[:-1], cuts[1:]):
        mid = 0.5 * (a + b)
        active = [th for th in m["thrusters"] if th["burn"][0] <= mid < th["burn"][1]]
        sel = (t_eval >= a) & (t_eval <= b)
        t_seg = t_eval[sel] if sel.any() and t_eval[sel][-1] == b else np.r_[t_eval[sel], b]
        sol = solve_ivp(make_rhs(m, active), (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                        t_eval=t_seg)
        if not sol.success:
            raise RuntimeError(sol.message)
        Y[sel] = sol.y[:, :sel.sum()].T
        y = sol.y[:, -1]                                                 # state at the cut
    pos = np.empty((len(t_eval), m["n"] + 1, 3))
    pos[:, 0] = Y[:, 0:3]
    for j in range(1, m["n"] + 1):                                      # attached: rigid with core
        pos[:, j] = Y[:, 0:3] + m["pos0"][j - 1]
    for k, j in enumerate(m["separating"]):
        pos[:, j] = Y[:, 6 + 13 * k:9 + 13 * k]
    return pos


def main(argv=None) -> int:
    """Run as a script: ``python benchmarks/scipy_baseline.py FILE [--rtol R]``
    simulates FILE and prints each body's final centre-of-mass position [m]
    (what a user's twenty-line script would do, whole process)."""
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("file")
    parser.add_argument("--rtol", type=float, default=1e-8, help="rtol = atol of DOP853 (default 1e-8)")
    args = parser.parse_args(argv)
    pos = simulate_baseline(args.file, args.rtol, args.rtol)
    for j, x in enumerate(pos[-1]):
        print(f"body {j}: final position {x[0]:.6f} {x[1]:.6f} {x[2]:.6f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
