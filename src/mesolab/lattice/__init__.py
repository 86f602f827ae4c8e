"""mesolab.lattice."""
