"""mesolab.loading."""
