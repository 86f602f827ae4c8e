"""mesolab.core: the engine framework of App. B (YADE's design), shared by DEM and FEM.

A simulation is a *state* (arrays only, :class:`State`), an ordered list of *engines*
that act on it once per step (:class:`Engine`), and *recorders* that a trigger calls
(:class:`Every`); :class:`Simulation` writes the loop once. :mod:`.checkpoint` holds the
periodic atomic saves, ``--resume`` and the deferred Ctrl-C / SIGTERM of every run.

The lattice model keeps its own loop (:mod:`mesolab.lattice.runner`): a pure lattice
step runs many steps inside one compiled call, which a Python loop over engines cannot
match. DEM and FEM steps are a few compiled passes each, so one Python call per engine
and step costs little beside them.
"""

from mesolab.core.engines import Engine, State
from mesolab.core.simulation import Simulation
from mesolab.core.triggers import Every, Recorder

__all__ = ["Engine", "Every", "Recorder", "Simulation", "State"]
