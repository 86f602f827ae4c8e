"""mesolab.analysis."""
