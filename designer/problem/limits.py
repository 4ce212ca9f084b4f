"""The documented limits of a problem file (docs/problem-files.md, Limits).

Each is generous for any real vehicle and small enough that the largest
problem they allow runs within the documented time and memory
(tests/unit/test_largest_problem.py), so that an absurd size or magnitude is
refused at validation (exit 2, the key path named) instead of hanging,
exhausting memory or overflowing.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limit:
    """One limit: its value, unit and why it is where it is."""

    value: float
    unit: str
    reason: str

    def text(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        return f"{number(self.value)}{unit} ({self.reason})"


# magnitudes
LENGTH = Limit(1000.0, "m", "no launch vehicle is larger than about 120 m")
SMALLEST_LENGTH = Limit(1e-3, "m", "a body or a spring stroke below a millimetre is no hardware")
TIME = Limit(60.0, "s", "a separation is over in seconds; the integrator's steps grow with the "
             "square of the window when a strap-on spins up")
MASS = Limit(1e13, "kg", "a Saturn V at lift-off was 2.9e6 kg; a 1e12 kg body stands in for an "
             "immovable one (tests/integration/test_compare.py)")
SMALLEST_MASS = Limit(1.0, "kg", "lighter bodies make the equations stiff, not a strap-on")
INERTIA = Limit(1e15, "kg m^2", "a 1e7 kg body 60 m long has about 3e9 kg m^2; an immovable "
                "stand-in 1e14 kg m^2")
SMALLEST_INERTIA = Limit(1e-3, "kg m^2", "lighter bodies make the equations stiff")
FORCE = Limit(1e8, "N", "the largest rocket engines give under 1e7 N")
MOMENT = Limit(1e11, "N m", "the largest force at the largest lever")
STIFFNESS = Limit(1e10, "N/m", "a steel rod 1 m long and 0.1 m thick is 1.6e9 N/m")
RATE = Limit(10.0, "rad/s", "about 570 deg/s; a vehicle tumbling faster has failed")
SPEED = Limit(1000.0, "m/s", "separation mechanisms give a few m/s")
ANGLE = Limit(360.0, "deg", "one turn")
FACTOR = Limit(100.0, "", "a dispersion factor is near 1")
GAIN = Limit(1e14, "N m/rad", "an attitude gain: inertia 1e10 kg m^2 at 100 rad/s; also bounds the "
             "rate gain (N m s/rad) and the integral gain (N m/(rad s))")
FREQUENCY = Limit(200.0, "rad/s", "an attitude loop's bandwidth is a few rad/s; beyond 200 the "
                  "integrator's steps follow the loop, not the separation")
DYNAMIC_PRESSURE = Limit(1e6, "Pa", "launch vehicles reach their max-q at 30 to 80 kPa")
AIRSPEED = Limit(1e4, "m/s", "orbital speed is 7.8 km/s")
MACH = Limit(50.0, "", "re-entry speeds are about Mach 30")
AREA = Limit(1e4, "m^2", "a launch vehicle's cross-section is under 100 m^2")
SMALLEST_AREA = Limit(1e-6, "m^2", "a reference area below a square millimetre is no body's")
COEFFICIENT = Limit(1e4, "", "aerodynamic coefficients are of order 1 to 10; rate-damping "
                    "derivatives of slender bodies on their diameter reach 1e3")
SCALE = Limit(1e12, "", "a design variable's typical magnitude, in its key's unit: beyond every "
              "limit above")

# sizes
OUTPUT_SAMPLES = Limit(20_000, "output steps", "the output grid from 0 to the end of the window: "
                       "13 bodies then simulate in about 1 GB")
DISTANCE_SAMPLES = Limit(4_000, "strap-on samples", "output steps times separating strap-ons "
                         "with the distance criterion: a numerical optimisation at every sample, "
                         "up to 20 ms each when bodies interpenetrate")
STRAPONS = Limit(12, "strap-ons", "real rings have 2 to 9; each strap-on adds 13 states, and "
                 "the compile time grows with their square")
SPRINGS = Limit(16, "springs per strap-on", "real designs use 2 to 4")
THRUSTERS = Limit(16, "thrusters per strap-on", "real designs use 1 to 4")
TIP_PAIRS = Limit(64, "tip pairs", "each pair is one more clearance function per strap-on")
TABLE_ROWS = Limit(1000, "rows", "a table at 1 ms over a second; each row is a branch of the "
                   "compiled model")
AERO_AXIS = Limit(64, "points", "an axis of an aerodynamic table: wind-tunnel grids have 5 to 30 "
                  "incidences")
AERO_GRID = Limit(1024, "grid points", "an aerodynamic table's alpha points times beta points: each "
                  "point is a term of every body's load in the compiled model")
POLYNOMIAL = Limit(10, "coefficients", "degree 9 already fits any measured spring")
SCENARIOS = Limit(1000, "scenarios", "each scenario multiplies the work of a design, an "
                  "envelope or a comparison")
ENVELOPE_CASES = Limit(5_000_000, "cases", "grid points times scenarios: a 2001 x 2001 grid "
                       "in one scenario, or 201 x 201 in 100")
BATCH_STEPS = Limit(1_000_000, "steps", "the batch evaluator's fixed steps over the window")
SAMPLES = Limit(1_000_000, "samples", "a probability of 1e-3 is then known to +/- 6e-5; "
                "samples.csv stays under 1 GB")
INTERVALS = Limit(1000, "intervals", "30 reach micrometres on the bundled designs; the NLP "
                  "grows with intervals times scenarios")
FILE_BYTES = Limit(10_000_000, "bytes", "a problem file at every other limit is under 1 MB")
REFINEMENTS = Limit(8, "mesh refinements", "each one solves the NLP again")


def number(x: float) -> str:
    """A count or a limit as text: ``100,000``; ``1.5e+300`` past 1e12."""
    if float(x).is_integer() and abs(x) < 1e12:
        return f"{int(x):,}"
    return f"{x:.4g}"


def too_many(count: float, limit: Limit) -> str:
    """The message for a size beyond its limit."""
    return (f"{number(count)} {limit.unit}, more than the limit of {number(limit.value)} "
            f"({limit.reason}; docs/problem-files.md, Limits)")


def out_of_range(value: float, low: float, high: float, limit: Limit) -> str:
    """The message for a magnitude outside its limits."""
    return (f"must lie in [{low:g}, {high:g}] {limit.unit} (got {value:g}): "
            f"{limit.reason} (docs/problem-files.md, Limits)")
