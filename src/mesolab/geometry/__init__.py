"""mesolab.geometry."""
