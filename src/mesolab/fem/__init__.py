"""Explicit finite elements: the linear 4-node tetrahedron of the thesis's YADE FEM
(App. B.2, Fig. B.5: a beam in uniaxial extension).

* :class:`TetraMesh`, :func:`box_mesh`, :func:`read_mesh`: meshes (:mod:`.mesh`);
* :class:`ElasticState`, :func:`elastic_state`: the body's arrays (:mod:`.state`);
* :class:`InternalForce`, :class:`Gravity`, :class:`PrescribedMotion`,
  :class:`CentralDifference`: the engines of the explicit loop (:mod:`.engines`);
* :func:`uniaxial_extension`: the test setup of Fig. B.5 (:mod:`.setups`).

Run scenarios with ``mesolab fem SCENARIO.toml`` (:mod:`.cli`).
"""

from mesolab.fem.engines import CentralDifference, Gravity, InternalForce, PrescribedMotion
from mesolab.fem.mesh import TetraMesh, box_mesh, read_mesh
from mesolab.fem.state import (
    ElasticState,
    elastic_state,
    internal_force,
    kinetic_energy,
    strain_energy,
    strain_stress,
)

__all__ = ["CentralDifference", "ElasticState", "Gravity", "InternalForce", "PrescribedMotion",
           "TetraMesh", "box_mesh", "elastic_state", "internal_force", "kinetic_energy",
           "read_mesh", "strain_energy", "strain_stress"]
