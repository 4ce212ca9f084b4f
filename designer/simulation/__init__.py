"""Simulation of one separation: the adaptive DOP853 trajectory with exact
events (:mod:`trajectory`), its summary and files (:mod:`run`), and its
figures of merit (:mod:`metrics`)."""
