"""Assessment: the paper's Table I, geometric error, the decimation baseline, rate against
distortion, and the report."""
