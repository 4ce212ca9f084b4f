"""The optimisation-based designer: ``[design]`` problems transcribed by
direct collocation of the one symbolic model and solved with IPOPT, then
verified by the forward simulator."""
