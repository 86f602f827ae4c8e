"""mesolab.specimen."""
