"""Layout of the model's state vector and of its output rows, named once.

The state is the core's block then one block per strap-on (1-based ``j``):

* core (:data:`CORE_STATES` = 6): position [m] and velocity [m/s] of its
  centre of mass in the C frame (its attitude is prescribed, not a state);
* strap-on (:data:`STRAPON_STATES` = 13): position [m] and velocity [m/s]
  of its centre of mass in C, the unit quaternion (scalar first) of its body
  frame relative to its S frame, and its body rates [rad/s] in body axes.

With ``[core.control]`` a block of :data:`CONTROL_STATES` = 13 follows the
last strap-on: the core's quaternion in C (4), its rate offset
ω − ω_ref(0) [rad/s] (3), the applied control moment [N m] (3) and the
integral of the attitude error [rad s] (3) (:mod:`designer.model.control`).

The output rows (``trajectory.csv``, docs/conventions.md §5) hold for each
body: position [m] (C), 3-2-1 angles [rad] (B relative to S, or to C for the
core), velocity relative to C in body axes [m/s] and body rates [rad/s].
"""

from __future__ import annotations

CORE_STATES = 6
STRAPON_STATES = 13
CONTROL_STATES = 13

POSITION = slice(0, 3)
"""Centre of mass in C [m], within a core or strap-on block."""
VELOCITY = slice(3, 6)
"""Velocity in C [m/s], within a core or strap-on block."""
QUATERNION = slice(6, 10)
"""Body-to-S unit quaternion (scalar first), within a strap-on block."""
RATES = slice(10, 13)
"""Body rates [rad/s], within a strap-on block."""

ROW_ANGLES = slice(3, 6)
ROW_RATES = slice(9, 12)
"""Columns of one body's output row (see the module docstring): angles and
body rates (position 0:3 and velocity 6:9 before them)."""


def strapon_block(j: int) -> slice:
    """Strap-on ``j``'s block (1-based) in the state vector."""
    start = CORE_STATES + STRAPON_STATES * (j - 1)
    return slice(start, start + STRAPON_STATES)


def within(block: slice, part: slice) -> slice:
    """``part`` of a block as a slice of the whole state vector."""
    return slice(block.start + part.start, block.start + part.stop)


def control_block(n: int) -> slice:
    """The core control loop's block after ``n`` strap-ons' blocks."""
    start = CORE_STATES + STRAPON_STATES * n
    return slice(start, start + CONTROL_STATES)
