"""mesolab.record."""
