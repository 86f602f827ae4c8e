"""Material parameters of lattice beams (Tables 4.1, 4.6, 5.6).

A phase (matrix, aggregate, bond, or the single phase of a one-phase specimen) is one
:class:`Material`. Beams carry a small integer ``phase``; the kernels look the
parameters up in a per-phase table, so memory per beam stays small.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field, model_validator

from mesolab.config import Strict

#: Phase ids used by specimens with aggregates (Sect. 2.2).
MATRIX, AGGREGATE, BOND = 0, 1, 2
PHASE_NAMES = ("matrix", "aggregate", "bond")


class Material(Strict):
    """Dimensionless lattice stiffnesses, fracture strains and the modulus of one phase.

    Attributes
    ----------
    k_l : float
        Longitudinal stiffness parameter k_l (weight of the stretch term D, Eq. 4.10).
    p : float
        Bending-to-longitudinal ratio k_b / k_l in tension (Eq. 4.25).
    p_compression : float or None
        k_b / k_l in compression. When given, k_b varies linearly from
        ``p_compression*k_l`` at beam strain ``-eps_min/3`` to ``p*k_l`` at
        ``+eps_min/3`` (Fig. 5.13, and the original code). None: k_b = p*k_l always.
    k_t : float
        Torsional stiffness parameter k_t (3D only; 0 switches torsion off).
    eps_min : float
        Critical tensile strain: a beam with strain above it is removed (Eq. 4.12).
    eps_max : float or None
        Critical compressive strain (Table 4.6): removed when strain < -eps_max.
    young : float
        Young's modulus E of the phase, Pa (Eq. 4.24).
    tau_max, chi_max : float or None
        Critical shearing and bending angles, rad (Eq. 4.22-4.23, Table 4.6): a beam
        is removed when |(alpha_A + alpha_B) / 2| > tau_max or
        |(alpha_A - alpha_B) / 2| > chi_max, alpha at an end being the mean angular
        deviation of the beam from its initial angles to the other beams at that node
        (in 3D a rotation vector; see ``_kernels2d.end_angle_scale``).
    """

    k_l: float = Field(1.0, gt=0)
    p: float = Field(0.6, ge=0)
    p_compression: float | None = Field(None, ge=0)
    k_t: float = Field(0.6, ge=0)
    eps_min: float = Field(0.0002, gt=0)
    eps_max: float | None = Field(None, gt=0)
    young: float = Field(20e9, gt=0)
    tau_max: float | None = Field(None, gt=0)
    chi_max: float | None = Field(None, gt=0)

    @model_validator(mode="after")
    def _finite(self) -> Material:
        for name, value in self:
            if value is not None and not np.isfinite(value):
                raise ValueError(f"{name} must be finite (got {value})")
        return self

    @property
    def k_b(self) -> float:
        """Bending stiffness parameter in tension, k_b = p k_l."""
        return self.p * self.k_l


#: Columns of the per-phase parameter table handed to the kernels.
TABLE_COLUMNS = ("k_l", "k_b_tension", "k_b_compression", "k_t", "eps_min", "eps_max",
                 "young", "tau_max", "chi_max")


def material_table(materials: list[Material]) -> np.ndarray:
    """Pack phases into the float64 table the kernels read, shape (n_phases, 9).

    ``eps_max``, ``tau_max`` and ``chi_max`` are +inf when not set; ``k_b_compression``
    equals the tension value when ``p_compression`` is not set (then the transition of
    Fig. 5.13 is flat).
    """
    table = np.empty((len(materials), len(TABLE_COLUMNS)), dtype=np.float64)
    for row, m in enumerate(materials):
        kb_c = m.k_b if m.p_compression is None else m.p_compression * m.k_l
        table[row] = (m.k_l, m.k_b, kb_c, m.k_t, m.eps_min, _limit(m.eps_max), m.young,
                      _limit(m.tau_max), _limit(m.chi_max))
    return table


def _limit(value: float | None) -> float:
    """An optional fracture limit: +inf (never reached) when not set."""
    return np.inf if value is None else value
