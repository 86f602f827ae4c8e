"""Cellular automata for granular flow in silos (thesis Appendix A).

* :func:`build_silo`, :data:`PRESETS`: 2D/3D silos, inserts, rough walls (Sect. A.3);
* :class:`VoidAutomaton`: the simplified void-migration automaton (Sect. A.2-A.3);
* :class:`LatticeGas`: the improved 13-velocity hexagonal lattice gas (Sect. A.4-A.5);
* :mod:`mesolab.silo.analysis`: flow type, discharge rate, kinematic spreading, spectra.

Run scenarios with ``mesolab silo SCENARIO.toml``; see ``docs/silo.md``.
"""

from mesolab.silo.geometry import PRESETS, SiloGrid, build_silo
from mesolab.silo.voids import VoidAutomaton, make_rule

__all__ = ["PRESETS", "SiloGrid", "build_silo", "VoidAutomaton", "make_rule", "LatticeGas"]


def __getattr__(name):
    if name == "LatticeGas":
        from mesolab.silo.lattice_gas import LatticeGas

        return LatticeGas
    raise AttributeError(name)
