"""The phase structure of a separation, read off a forward simulation.

Within a phase the hybrid mode is fixed, so the right-hand side is smooth;
a phase ends at a *time event* (a release, a thruster's ignition or
cut-off, the end of a finite black box, an attitude-table node), whose time
is an expression of the parameters, or at a *state event* (a spring leaving
or regaining contact), where a spring's deflection is zero. The collocation
designer gives each phase a free duration and imposes the event condition
at its end: exact event handling, no smoothing of the switches.

The sequence of modes is the one the forward simulation of the starting
design shows; the designer keeps it (every phase duration >= 0 and the
spring deflections keep their sign within a phase), and the verification by
forward simulation catches a design whose real sequence would differ.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from designer.simulation.trajectory import Trajectory, event_time


@dataclass
class Boundary:
    """What ends a phase.

    Attributes
    ----------
    time_events : list of tuple
        Time events ``(kind, j, k)`` (see :func:`designer.simulation.trajectory.event_time`).
    springs : list of (j, k)
        State events: springs whose deflection is zero here.
    releases : list of int
        Strap-ons released here (a jump of the state).
    """

    time_events: list = field(default_factory=list)
    springs: list = field(default_factory=list)
    releases: list = field(default_factory=list)


@dataclass
class Phase:
    """One phase: its mode, its times in the starting simulation [s], and
    what ends it (None for the last phase, which ends with the window)."""

    mode: np.ndarray
    start: float
    end: float
    boundary: Boundary | None


def phases_of(traj: Trajectory, tol: float = 1e-9) -> list[Phase]:
    """The phases of a simulated separation (see the module docstring)."""
    model = traj.model
    L = model.modes
    out: list[Phase] = []
    for i in range(len(traj.t0)):
        mode = traj.mode[i]
        if out and np.array_equal(out[-1].mode, mode):
            out[-1].end = float(traj.t1[i])
            continue
        out.append(Phase(mode.copy(), float(traj.t0[i]), float(traj.t1[i]), None))
    for a, b in zip(out[:-1], out[1:]):
        bd = Boundary()
        changed = np.nonzero(a.mode != b.mode)[0]
        for idx in changed:
            for j in range(1, model.n + 1):
                if idx == L.released(j):
                    bd.releases.append(j)
                    bd.time_events.append(("release", j, None))
                if idx == L.black_box(j):
                    bd.time_events.append(("black_box_end", j, None))
                for k in range(len(model.springs)):
                    if idx == L.contact(j, k):
                        bd.springs.append((j, k))
                for k in range(len(model.thrusters)):
                    if idx == L.thruster(j, k):
                        bd.time_events.append(("ignition" if b.mode[idx] else "cutoff", j, k))
            for k in range(model.n_table):
                if idx == L.table_segment(k) and b.mode[idx]:
                    bd.time_events.append(("table", None, k))
            for c, use in enumerate(getattr(model, "curves", ())):
                for i in range(use.nodes):
                    if idx == L.curve_segment(c, i) and b.mode[idx]:
                        bd.time_events.append(("curve", c, i))
        # a spring whose contact flag changed at a time event (e.g. at release)
        # is not a state event
        if bd.releases:
            bd.springs = [(j, k) for (j, k) in bd.springs if j not in bd.releases]
        a.boundary = bd
    # check the time events against the schedule (they must coincide)
    for ph in out[:-1]:
        for ev in ph.boundary.time_events:
            te = float(event_time(model, traj.p, ev))
            if abs(te - ph.end) > 1e-6:
                raise RuntimeError(f"phase boundary at {ph.end:.6g} s does not match {ev} at {te:.6g} s")
    return out
