"""Sphere discrete element method (thesis Sect. 2.1 and App. B.2: SDEC / YADE's DEM).

* :class:`SphereState`: spheres, contact list with tangential history and bonds, box
  walls (arrays only);
* engines (:mod:`mesolab.dem.engines`): :class:`ForceReset`, :class:`ContactDetection`,
  :class:`ContactLaw`, :class:`Gravity`, :class:`WallMotion`, :class:`StressController`, :class:`NewtonIntegrator`;
* :func:`find_pairs`, :func:`bond_pairs`, :func:`rebuild_contacts` (contact lists);
* :func:`random_packing`: seeded loose packings;
* :mod:`mesolab.dem.tension`, :mod:`mesolab.dem.bending`: grips and the bond ledger of
  a bonded specimen in tension, a bonded beam in three-point bending;
* :mod:`mesolab.dem.runner`: gravity deposition, oedometric and triaxial compression,
  tension and three-point bending of bonded specimens, run with
  ``mesolab dem SCENARIO.toml`` (:mod:`mesolab.dem.cli`).
"""

from mesolab.dem.contacts import bond_pairs, find_pairs, find_wall_contacts, rebuild_contacts
from mesolab.dem.engines import (
    ContactDetection,
    ContactLaw,
    ForceReset,
    Gravity,
    NewtonIntegrator,
    StressController,
    WallMotion,
    standard_engines,
)
from mesolab.dem.packing import draw_radii, random_packing
from mesolab.dem.state import WALL_NAMES, SphereState

__all__ = ["WALL_NAMES", "ContactDetection", "ContactLaw", "ForceReset", "Gravity",
           "NewtonIntegrator", "SphereState", "StressController", "WallMotion", "bond_pairs", "draw_radii",
           "find_pairs", "find_wall_contacts", "random_packing", "rebuild_contacts",
           "standard_engines"]
