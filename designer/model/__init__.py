"""The one symbolic model of the separation (CasADi): rotations, geometry,
forces and the equations of motion, shared by simulation, batch evaluation
and optimisation."""
