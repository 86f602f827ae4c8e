"""mesolab.core."""
