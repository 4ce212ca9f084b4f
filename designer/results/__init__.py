"""Writing results: atomic files (temporary file, then rename), JSON and CSV.
It imports nothing of the model and nothing of its presentation."""
