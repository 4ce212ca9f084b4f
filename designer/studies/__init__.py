"""Studies built on simulation and the batch evaluator: specification
envelopes, comparisons of designs and Monte Carlo dispersions."""
