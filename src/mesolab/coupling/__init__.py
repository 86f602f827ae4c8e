"""DEM-FEM coupling: spheres on the boundary of an elastic tetrahedral solid (App. B).

The thesis's App. B ends: "Further step is to couple FEM with DEM" -- multi-scale
modelling made easy because both models live in one framework. Here they do:

* :class:`CoupledState` (a :class:`~mesolab.dem.SphereState` ``spheres``, an
  :class:`~mesolab.fem.ElasticState` ``solid`` and the :class:`SurfaceContacts` list) and
  :class:`On` (runs any DEM or FEM engine on its part) (:mod:`.state`);
* :class:`SurfaceContact`: sphere-triangle contacts with the DEM contact law, reactions
  on the triangle nodes; :class:`EnergyProbe`; :func:`coupled_engines` (:mod:`.contact`);
* test setups ``impact`` and ``granular_load`` run by ``mesolab couple SCENARIO.toml``
  (:mod:`.runner`, :mod:`.cli`).
"""

from mesolab.coupling import timestep
from mesolab.coupling.contact import (
    EnergyProbe,
    SurfaceContact,
    contact_geometry,
    coupled_engines,
    rebuild_surface,
)
from mesolab.coupling.state import CoupledState, On, SurfaceContacts, boundary_faces

__all__ = ["CoupledState", "EnergyProbe", "On", "SurfaceContact", "SurfaceContacts",
           "boundary_faces", "contact_geometry", "coupled_engines", "rebuild_surface",
           "timestep"]
