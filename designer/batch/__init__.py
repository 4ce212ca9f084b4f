"""The batch evaluator: many separations at once through one compiled,
fixed-step function per hybrid mode, for envelopes and Monte Carlo runs
(docs/envelope.md, docs/montecarlo.md)."""
