"""mesolab: meso-scale discrete models of brittle and granular materials.

Subpackages
-----------
lattice   Lattice Geometrical Model (Kozicki 2007, Ch. 4), 2D and 3D.
specimen  Lattice meshes, notches, aggregates, phases (Sect. 2.2, 4.5).
loading   Test setups and boundary conditions (Ch. 5).
analysis  Stress, strain, Poisson's ratio, size effect.
record    CSV, VTK and PNG outputs.
dic       Digital image correlation (Ch. 3).
silo      Cellular automata for granular flow in silos (App. A).
"""

__version__ = "0.1.0"

# before any kernel module: Numba's cache folder is keyed on the package source
from mesolab import _numba_cache  # noqa: E402, F401
