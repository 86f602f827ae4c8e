"""Named material sets of Chapter 5 (Tables 5.3, 5.4, 5.5, 5.6) with their aggregates.

Each preset gives one :class:`~mesolab.lattice.material.Material` per phase and, where
the thesis gives them, the aggregate settings it used. Values not in a table: ``k_t``
(torsion, 3D only; the tables are for 2D and the 3D runs of Sect. 5.8 give no k_t) is
0.6 k_l, the ratio of the original generator's defaults (k_l 1.0, k_t 0.6,
``LatticeExample.cpp``): the Material default 0.6 with k_l 0.1 would make torsion six
times the longitudinal weight. ``eps_max``, ``tau_max`` and ``chi_max`` stay unset (Sect. 5.1 abandons eps_max). ``p`` is k_b / k_l (Table 5.3 gives
k_b = 0.06 and 0.02 for k_l = 0.1, i.e. p = 0.6 in tension and 0.2 in compression).

=================  =========  ==========================================================
name               table      content
=================  =========  ==========================================================
one-phase          5.3        calibrated one-phase concrete, p 0.6 / 0.2 (Fig. 5.13)
one-phase-local    5.2 row 1  the uncalibrated k_l = 1, k_b = 0.6, eps_min = 0.0002
two-phase          5.4        matrix + aggregate, no interface, 50 %, d50 = 3.5 mm
three-phase-5.5    5.5        matrix + aggregate + bond, p = 0.6 throughout, 50 %
three-phase        5.6        calibrated three-phase, p 0.6 tension / 0.2 compression
=================  =========  ==========================================================

Aliases ``table-5.3`` ... ``table-5.6`` name the same sets.
"""

from __future__ import annotations

from dataclasses import dataclass

from mesolab.errors import InputError
from mesolab.lattice.material import AGGREGATE, BOND, MATRIX, PHASE_NAMES, Material
from mesolab.specimen.aggregates import AggregatesConfig


@dataclass(frozen=True)
class Preset:
    """A named set of phases.

    Attributes
    ----------
    name : str
    phases : dict of str to Material
        ``"matrix"`` always; ``"aggregate"`` and ``"bond"`` where the table has them.
    aggregates : AggregatesConfig or None
        The aggregate settings of the section that uses the table (None: one-phase).
    source : str
        Table and section of every value.
    """

    name: str
    phases: dict[str, Material]
    aggregates: AggregatesConfig | None
    source: str

    def materials_by_id(self) -> list[Material]:
        """Materials ordered by phase id (MATRIX, AGGREGATE, BOND) for ``material_table``.

        A phase the preset lacks falls back to the matrix, so a one-phase preset still
        gives a three-row table whatever ids the beams carry.
        """
        table = [self.phases["matrix"]] * 3
        for phase_id, name in zip((MATRIX, AGGREGATE, BOND), PHASE_NAMES, strict=True):
            if name in self.phases:
                table[phase_id] = self.phases[name]
        return table


def _calibrated_one_phase() -> Preset:
    # Table 5.3 (Sect. 5.1): k_l 0.1, k_b 0.06 tension / 0.02 compression,
    # eps_min 0.002, E 20 GPa (mesh: g 1 mm, r_max 1.9g, alpha 20 deg, s 0.6g).
    matrix = Material(k_l=0.1, k_t=0.06, p=0.6, p_compression=0.2, eps_min=0.002, young=20e9)
    return Preset("one-phase", {"matrix": matrix}, None,
                  "Table 5.3 (Sect. 5.1): k_l 0.1, k_b 0.06 / 0.02, eps_min 0.002, E 20 GPa")


def _local_one_phase() -> Preset:
    # Table 5.2, first row: the parameters before the 10x rescaling of Sect. 5.1.
    matrix = Material(k_l=1.0, k_t=0.6, p=0.6, eps_min=0.0002, young=20e9)
    return Preset("one-phase-local", {"matrix": matrix}, None,
                  "Table 5.2 row 1 (Sect. 5.1): k_l 1, k_b 0.6, eps_min 0.0002, E 20 GPa")


def _two_phase() -> Preset:
    # Table 5.4 (Sect. 5.2): ratios of E and strength from van Mier's Table 2.1.
    phases = {
        "matrix": Material(k_l=0.1, k_t=0.06, p=0.6, eps_min=0.002, young=20e9),
        "aggregate": Material(k_l=0.3, k_t=0.18, p=0.6, eps_min=0.00133, young=60e9),
    }
    # Sect. 5.2: aggregate density 50 %, d50 = 3.5 mm (grading of Fig. 5.16, 2-8 mm).
    aggregates = AggregatesConfig(grading="fig5.17", fraction=0.5, d_min=0.002, d_max=0.008)
    return Preset("two-phase", phases, aggregates,
                  "Table 5.4 (Sect. 5.2); aggregates: Sect. 5.2, 50 %, d50 3.5 mm, 2-8 mm")


def _three_phase_5_5() -> Preset:
    # Table 5.5 (Sect. 5.3): the interface bond is the weakest phase.
    phases = {
        "matrix": Material(k_l=0.1, k_t=0.06, p=0.6, eps_min=0.002, young=20e9),
        "aggregate": Material(k_l=0.3, k_t=0.18, p=0.6, eps_min=0.00133, young=60e9),
        "bond": Material(k_l=0.07, k_t=0.042, p=0.6, eps_min=0.0005, young=14e9),
    }
    # Sect. 5.3 ran 25 % and 50 % with 2-8 mm (d50 3.5) and 2-16 mm (d50 12);
    # Figs. 5.17 and 5.21 (size effect) use 50 %, d50 = 3.5 mm.
    aggregates = AggregatesConfig(grading="fig5.17", fraction=0.5, d_min=0.002, d_max=0.008)
    return Preset("three-phase-5.5", phases, aggregates,
                  "Table 5.5 (Sect. 5.3); aggregates: Fig. 5.17, 50 %, d50 3.5 mm, 2-8 mm")


def _three_phase() -> Preset:
    # Table 5.6 (Sect. 5.6): Table 5.5 with p 0.6 in tension, 0.2 in compression.
    phases = {
        "matrix": Material(k_l=0.1, k_t=0.06, p=0.6, p_compression=0.2, eps_min=0.002, young=20e9),
        "aggregate": Material(k_l=0.3, k_t=0.18, p=0.6, p_compression=0.2, eps_min=0.00133,
                              young=60e9),
        "bond": Material(k_l=0.07, k_t=0.042, p=0.6, p_compression=0.2, eps_min=0.0005, young=14e9),
    }
    # Sect. 5.7 uses Table 5.6 with the grading of Figs. 5.17 and 3.14 (gravel); the
    # 2D default here is Fig. 5.17 at 50 % (Sect. 5.3). The 3D runs of Sect. 5.8 use
    # Fig. 5.18 at 45 %: AggregatesConfig(grading="fig5.18", fraction=0.45).
    aggregates = AggregatesConfig(grading="fig5.17", fraction=0.5, d_min=0.002, d_max=0.008)
    return Preset("three-phase", phases, aggregates,
                  "Table 5.6 (Sect. 5.6); aggregates: Fig. 5.17, 50 %, d50 3.5 mm, 2-8 mm")


_BUILDERS = {
    "one-phase": _calibrated_one_phase,
    "one-phase-local": _local_one_phase,
    "two-phase": _two_phase,
    "three-phase-5.5": _three_phase_5_5,
    "three-phase": _three_phase,
}
_ALIASES = {"table-5.2": "one-phase-local", "table-5.3": "one-phase",
            "table-5.4": "two-phase", "table-5.5": "three-phase-5.5",
            "table-5.6": "three-phase"}

#: Every accepted preset name.
PRESET_NAMES = tuple(_BUILDERS) + tuple(_ALIASES)


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (see the module table); a fresh copy each call."""
    key = _ALIASES.get(str(name).strip().lower(), str(name).strip().lower())
    if key not in _BUILDERS:
        raise InputError(f"preset must be one of {', '.join(PRESET_NAMES)} (got {name!r})")
    return _BUILDERS[key]()


def phase_materials(name: str) -> dict[str, Material]:
    """Phase name -> :class:`Material` of preset ``name``."""
    return get_preset(name).phases
