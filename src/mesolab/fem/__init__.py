"""Explicit finite elements: the linear 4-node tetrahedron of the thesis's YADE FEM
(App. B.2, Fig. B.5: a beam in uniaxial extension).

* :class:`TetraMesh`, :func:`box_mesh`, :func:`read_mesh`: meshes (:mod:`.mesh`);
* :class:`ElasticState`, :func:`elastic_state`: the body's arrays (:mod:`.state`);
* :class:`InternalForce`, :class:`Gravity`, :class:`PulseLoad`, :class:`PrescribedMotion`,
  :class:`CentralDifference`: the engines of the explicit loop (:mod:`.engines`);
* test setups: :func:`uniaxial_extension` of Fig. B.5 (:mod:`.setups`), a stress pulse
  along a bar against 1D wave theory (:func:`bar_wave`, :mod:`.wave`), a cantilever
  under gravity against Timoshenko's beam (:func:`cantilever`, :mod:`.cantilever`).

Run scenarios with ``mesolab fem SCENARIO.toml`` (:mod:`.cli`).
"""

from mesolab.fem.cantilever import cantilever
from mesolab.fem.engines import (
    CentralDifference,
    Gravity,
    InternalForce,
    PrescribedMotion,
    PulseLoad,
)
from mesolab.fem.mesh import TetraMesh, box_mesh, read_mesh
from mesolab.fem.setups import uniaxial_extension
from mesolab.fem.state import (
    ElasticState,
    elastic_state,
    element_groups,
    internal_force,
    kinetic_energy,
    mean_axial_stress,
    strain_energy,
    strain_stress,
)
from mesolab.fem.wave import bar_wave

__all__ = ["CentralDifference", "ElasticState", "Gravity", "InternalForce", "PrescribedMotion",
           "PulseLoad", "TetraMesh", "bar_wave", "box_mesh", "cantilever", "elastic_state",
           "element_groups", "internal_force", "kinetic_energy", "mean_axial_stress",
           "read_mesh", "strain_energy", "strain_stress", "uniaxial_extension"]
