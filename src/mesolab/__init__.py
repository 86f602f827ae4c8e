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
core      The engine framework: a state, ordered engines, one loop (App. B).
dem       Sphere discrete element method on the framework (App. B).
fem       Explicit tetrahedral finite elements on the framework (App. B).
coupling  DEM spheres on an FEM solid in one loop (App. B's further step).
"""

__version__ = "0.1.0"

# before any kernel module: Numba's cache folder is keyed on the package source
from mesolab import _numba_cache  # noqa: E402, F401
