"""Macroscopic strain and stress of a lattice specimen (Sect. 4.8).

The model has no forces. Eq. 4.24 sums, over the beams that cross a section with unit
normal n_A, each beam's strain projected on n_A times k_l E. mesolab reports a stress
in Pa that is *mesh-consistent*:

    raw     = sum_i k_l,i E_i eps_i |n_i . n_A| / sum_i k_l,i            (Eq. 4.24, Pa)
    m       = sum_i k_l,i     eps_i |n_i . n_A| / sum_i k_l,i            (dimensionless)
    sigma   = raw / lambda

where the sums run over the beams that crossed the section initially (removed beams
contribute zero), and ``lambda = dm/d(eps_macro)`` is the section's mean projected beam
strain per unit macroscopic strain, fitted on the specimen's own elastic response before
the first beam breaks (see :class:`StressCalibration`). For a one-phase specimen the
elastic slope of sigma(eps) is therefore exactly the E given; for a multi-phase one it
is the strain-weighted mean of the phases' moduli. lambda is geometric: it depends on
the mesh and on the lateral contraction, not on E. Shear stress uses the same traction
vector t = sum k_l E eps n sign(n . n_A) / sum k_l projected on the shear direction,
with the affine normalisation lambda_s = sum k_l (n.e_s)^2 |n.n_A| / sum k_l (no
calibration), so its slope is the lattice's shear stiffness in the units of E.
Torsion reports Saint-Venant's gamma_max and tau_max from the top face's twist and
torque instead (:mod:`mesolab.analysis.torsion`), uncalibrated: tau_max is in Pa.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mesolab.analysis.torsion import twist_angle
from mesolab.errors import InputError
from mesolab.loading.setups import Setup


def crossing_beams(position: np.ndarray, node_a: np.ndarray, node_b: np.ndarray,
                   point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Indices of beams whose end nodes lie on opposite sides of a plane."""
    side_a = (position[node_a] - point) @ normal
    side_b = (position[node_b] - point) @ normal
    return np.flatnonzero(side_a * side_b < 0)


@dataclass
class Row:
    """One recorded step: macroscopic strain, raw section stress, mean projected strain."""

    step: int
    strain: float
    raw_stress: float
    projected_strain: float
    lateral_strain: float
    broken_beams: int


class SpecimenGauge:
    """Measures a specimen under a :class:`Setup` (strain from the loaded faces)."""

    def __init__(self, lattice, setup: Setup):
        s = lattice.state
        self.setup = setup
        self.lattice = lattice
        self.section = crossing_beams(s.position, s.node_a, s.node_b, setup.section_point,
                                      setup.face_normal)
        table = lattice.table
        phase = s.phase[self.section]
        self.k_l = table[phase, 0]
        self.young = table[phase, 6]
        self.k_sum = float(self.k_l.sum()) if len(self.section) else 1.0
        direction = s.direction[self.section]
        cos_n = direction @ setup.face_normal
        cos_s = direction @ setup.load_direction
        self.shear_norm = float(np.sum(self.k_l * cos_s**2 * np.abs(cos_n))) / self.k_sum
        self.initial_gap = self._gap()
        self.initial_lateral = [self._width(lo, hi, n) for lo, hi, n, _ in setup.lateral]
        if setup.kind == "torsion":
            self._init_torsion()

    def _init_torsion(self) -> None:
        """Torsion: twist and torque give Saint-Venant's gamma_max and tau_max
        (:mod:`mesolab.analysis.torsion`), whose elastic slope is G."""
        from mesolab.analysis.forces import force_area
        from mesolab.analysis.torsion import GroupTorque, saint_venant

        s, setup = self.lattice.state, self.setup
        sides = sorted((w for _, _, _, w in setup.lateral), reverse=True)
        if len(sides) != 2:
            raise InputError(f"loading.test 'torsion' needs the four side faces free (got "
                             f"{len(sides)} free pairs)")
        a, b = sides
        beta, k1 = saint_venant(a, b)
        factor = force_area(s, self.lattice.table, setup.section_point, setup.face_normal,
                            a * b)
        self.torque = GroupTorque(s, self.lattice.table, setup.moving, setup.section_point,
                                  setup.face_normal, factor)
        self.initial_moving = s.position[setup.moving].copy()
        #: gamma_max per rad of twist and tau_max per N m of torque (Eq. 1 there)
        self.strain_per_twist = k1 * b / setup.gauge_length
        self.stress_per_torque = k1 / (beta * a * b**2)

    def twist(self) -> float:
        """Torsion: the moving face's rotation about the bar's axis, rad."""
        return twist_angle(self.initial_moving,
                           self.lattice.state.position[self.setup.moving],
                           self.setup.section_point, self.setup.face_normal)

    def _gap(self) -> float:
        p = self.lattice.state.position
        d = self.setup.load_direction
        return float(p[self.setup.moving].mean(axis=0) @ d - p[self.setup.held].mean(axis=0) @ d)

    def _width(self, low, high, normal) -> float:
        p = self.lattice.state.position
        return float(p[high].mean(axis=0) @ normal - p[low].mean(axis=0) @ normal)

    def measure(self) -> Row:
        s = self.lattice.state
        if self.setup.kind == "torsion":
            strain = self.strain_per_twist * self.twist()
            stress = self.stress_per_torque * self.torque.measure()
            return Row(step=s.step, strain=strain, raw_stress=stress,
                       projected_strain=strain, lateral_strain=float("nan"),
                       broken_beams=int(s.n_beams - np.count_nonzero(s.alive)))
        strain_macro = (self._gap() - self.initial_gap) / self.setup.gauge_length
        lateral = [(self._width(lo, hi, n) - w0) / w for (lo, hi, n, w), w0 in
                   zip(self.setup.lateral, self.initial_lateral, strict=True)]
        lateral_strain = float(np.mean(lateral)) if lateral else float("nan")
        beams = self.section
        alive = s.alive[beams]
        strain = np.where(alive, (s.length[beams] - s.initial_length[beams])
                          / s.initial_length[beams], 0.0)
        direction = s.direction[beams]
        cos_n = direction @ self.setup.face_normal
        if self.setup.kind == "shear":
            cos_s = direction @ self.setup.load_direction
            raw = float(np.sum(self.k_l * self.young * strain * cos_s * np.sign(cos_n)))
            projected = float(np.sum(self.k_l * strain * cos_s * np.sign(cos_n)))
        else:
            raw = float(np.sum(self.k_l * self.young * strain * np.abs(cos_n)))
            projected = float(np.sum(self.k_l * strain * np.abs(cos_n)))
        return Row(step=s.step, strain=strain_macro, raw_stress=raw / self.k_sum,
                   projected_strain=projected / self.k_sum, lateral_strain=lateral_strain,
                   broken_beams=int(s.n_beams - np.count_nonzero(s.alive)))


class StressCalibration:
    """The factor lambda of the module docstring, fitted on the elastic response.

    Rows are used while the macroscopic strain is below ``strain_limit`` (an eighth of
    the smallest eps_min in the runner: well inside the linear part even for concrete,
    whose bond beams start breaking first); the first half of those rows is skipped
    while the deformation wave crosses the specimen; then lambda is frozen. A stray
    early beam removal (a tiny beam at a notch tip) does not stop the calibration.
    """

    def __init__(self, kind: str, strain_limit: float, shear_norm: float):
        self.kind = kind
        self.strain_limit = strain_limit
        self.shear_norm = shear_norm
        self.strains: list[float] = []
        self.projected: list[float] = []
        self.frozen = False
        self.factor = float("nan")

    def update(self, row: Row, nominal_strain: float | None = None) -> None:
        """Add a row; ``nominal_strain`` (imposed displacement over gauge length) decides
        the window when given, so that round-off cannot move a row in or out of it."""
        if self.kind == "shear":
            self.factor = self.shear_norm if self.shear_norm > 0 else 1.0
            self.frozen = True
            return
        if self.kind == "torsion":  # tau_max from the torque in N m: in Pa already
            self.factor = 1.0
            self.frozen = True
            return
        if self.frozen:
            return
        window_strain = abs(row.strain if nominal_strain is None else nominal_strain)
        if window_strain > self.strain_limit:
            self.frozen = True
            return
        if row.strain != 0.0:
            self.strains.append(row.strain)
            self.projected.append(row.projected_strain)
            self.factor = self._fit()

    def _fit(self) -> float:
        x = np.asarray(self.strains)
        y = np.asarray(self.projected)
        if len(x) == 1:
            return float(y[0] / x[0])
        # skip the first half: the deformation wave is still crossing the specimen
        half = len(x) // 2
        x, y = x[half:], y[half:]
        if len(x) < 2 or np.ptp(x) == 0:
            return float(y[-1] / x[-1])
        slope = np.polyfit(x, y, 1)[0]
        return float(slope) if slope != 0 else float(y[-1] / x[-1])

    def stress(self, raw_stress: float) -> float:
        factor = self.factor if np.isfinite(self.factor) and self.factor > 0 else 1.0
        return raw_stress / factor

    def state(self) -> dict:
        return {"strains": list(self.strains), "projected": list(self.projected),
                "frozen": self.frozen, "factor": self.factor}

    def restore(self, data: dict) -> None:
        self.strains = list(data["strains"])
        self.projected = list(data["projected"])
        self.frozen = bool(data["frozen"])
        self.factor = float(data["factor"])


def thesis_section_stress(strain: np.ndarray, direction: np.ndarray, k_l: np.ndarray,
                          young: np.ndarray, normal: np.ndarray,
                          alive: np.ndarray | None = None, per_beam: bool = False) -> float:
    """Eq. 4.24 taken literally: the section force per unit section area, Pa.

    The thesis writes F = A sum_i eps_i (n_i . n_A) k_l,i E_i over the beams that cross
    the section A, so F / A is the plain sum

        sigma_4.24 = sum_i eps_i |n_i . n_A| k_l,i E_i                           (Pa)

    with k_l dimensionless and E in Pa. The absolute value is the original code's
    (``StrainRecorder``/``BeamRecorder`` of the 2007 implementation sum
    ``strain * |direction[1]| * longitudinalStiffness``; a beam's direction sign is
    arbitrary). Unlike the calibrated stress of this module, this sum grows with the
    number of beams crossing the section (the thesis's Fig. 4.34: "a more dense mesh
    can carry a higher load"), so it is a mesh-dependent quantity; ``per_beam=True``
    divides it by that number (the mean per crossing beam, the normalisation that makes
    curves of different meshes comparable, Sect. 4.9.3). It is provided to compare
    with the thesis's MPa values, not as mesolab's stress.

    Parameters
    ----------
    strain : (n,) array_like
        Strain (d - d_init) / d_init of each crossing beam, dimensionless.
    direction : (n, dim) array_like
        Unit direction n_i of each beam.
    k_l : (n,) array_like
        Longitudinal stiffness parameter of each beam (Tables 5.3-5.6), dimensionless.
    young : (n,) array_like
        Young's modulus E_i of each beam's phase, Pa.
    normal : (dim,) array_like
        Unit normal n_A of the section.
    alive : (n,) array_like of bool, optional
        Live beams; a removed beam contributes zero but still counts in ``per_beam``
        (it crossed the section initially, as in :class:`SpecimenGauge`).
    per_beam : bool
        Divide by the number of crossing beams.

    Returns
    -------
    float
        sigma_4.24 in Pa (NaN for an empty section with ``per_beam``).
    """
    strain = np.asarray(strain, dtype=np.float64)
    direction = np.asarray(direction, dtype=np.float64)
    k_l = np.asarray(k_l, dtype=np.float64)
    young = np.asarray(young, dtype=np.float64)
    normal = np.asarray(normal, dtype=np.float64)
    n = strain.shape[0] if strain.ndim == 1 else -1
    if n < 0 or k_l.shape != (n,) or young.shape != (n,):
        raise InputError(f"strain, k_l and young must be 1-D arrays of one length "
                         f"(got shapes {strain.shape}, {k_l.shape}, {young.shape})")
    if normal.ndim != 1 or direction.shape != (n, normal.shape[0]):
        raise InputError(f"direction must have shape (n, dim) matching normal (dim,) "
                         f"(got {direction.shape} and {normal.shape})")
    if not abs(float(np.linalg.norm(normal)) - 1.0) < 1e-9:
        raise InputError(f"normal must be a unit vector (got norm "
                         f"{float(np.linalg.norm(normal))!r})")
    if alive is not None:
        alive = np.asarray(alive, dtype=bool)
        if alive.shape != (n,):
            raise InputError(f"alive must have shape ({n},) (got {alive.shape})")
        strain = np.where(alive, strain, 0.0)
    total = float(np.sum(strain * np.abs(direction @ normal) * k_l * young))
    if per_beam:
        return total / n if n else float("nan")
    return total


def thesis_stress_from_calibrated(stress: np.ndarray | float, factor: float,
                                  k_l_sum: float, count: int | None = None
                                  ) -> np.ndarray | float:
    """Eq. 4.24 literal stress (:func:`thesis_section_stress`) from mesolab's stress.

    The calibrated stress of this module is ``sigma = raw / lambda`` with
    ``raw = sum_i k_l,i E_i eps_i |n_i . n_A| / sum_i k_l,i`` over the same crossing
    beams, so the literal sum is exactly ``sigma * lambda * sum_i k_l,i`` (and, per
    crossing beam, that over their number). Exact for every recorded row, because both
    are linear in the beam strains of one fixed section.

    Parameters
    ----------
    stress : float or ndarray
        mesolab's calibrated normal stress, Pa.
    factor : float
        The calibration factor lambda (``summary.json``: ``stress_scale_lambda``).
    k_l_sum : float
        Sum of k_l over the beams that crossed the section initially
        (``SpecimenGauge.k_sum``).
    count : int, optional
        Number of those beams; when given, the result is per crossing beam.

    Returns
    -------
    float or ndarray
        The literal Eq. 4.24 stress, Pa.
    """
    if not (np.isfinite(factor) and factor > 0):
        raise InputError(f"factor (lambda) must be finite and > 0 (got {factor!r})")
    if not (np.isfinite(k_l_sum) and k_l_sum > 0):
        raise InputError(f"k_l_sum must be finite and > 0 (got {k_l_sum!r})")
    if count is not None and not count > 0:
        raise InputError(f"count must be a positive number of beams (got {count!r})")
    literal = np.asarray(stress, dtype=np.float64) * factor * k_l_sum
    if count is not None:
        literal = literal / count
    return float(literal) if literal.ndim == 0 else literal
