"""Native code: C generated from the CasADi functions, compiled once into a
bounded cache, and the DOP853 driver that integrates a whole segment in C."""
