"""DEM scenario files: the ``[packing]``, ``[material]``, ``[test]`` and ``[run]`` tables.

Each table maps onto the keyword arguments of the call it configures (SI units, angles
in degrees): ``[packing]`` onto :func:`mesolab.dem.random_packing`, ``[material]`` onto
:class:`mesolab.dem.ContactLaw` (plus the density and the bond range), ``[run]`` onto
the time step, :class:`~mesolab.dem.ContactDetection` and
:class:`~mesolab.dem.NewtonIntegrator`. Bad values fail at load time with one line that
names the key.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from mesolab.config import Strict, check_tables, validate
from mesolab.errors import InputError

TABLES = ("packing", "material", "test", "run")
#: tests on a specimen bonded after consolidation
BONDED = ("tension", "three_point_bending")
#: [test] keys with defaults that only the servo-controlled consolidation reads
#: (triaxial and the bonded tests)
CONSOLIDATION_KEYS = ("consolidation_tolerance", "consolidation_checks",
                      "consolidation_steps", "servo_fraction")
#: [material] keys that only bonds read (a cohesive material)
BOND_KEYS = ("interaction_range", "bond_friction_angle")


class PackingTable(Strict):
    """``[packing]``: a seeded random loose packing in the box ``[0, box]``."""

    box: list[float] = Field(min_length=3, max_length=3)
    count: int | None = Field(default=None, ge=1, le=10_000_000)
    radius: float | None = Field(default=None, gt=0)
    radius_min: float | None = Field(default=None, gt=0)
    radius_max: float | None = Field(default=None, gt=0)
    radii: list[float] | None = None
    seed: int = Field(default=1, ge=0, lt=2**63)
    attempts: int = Field(default=2000, ge=1)

    @field_validator("box")
    @classmethod
    def _box(cls, box):
        if any(not side > 0 for side in box):
            raise ValueError("box sides must be > 0 m")
        return box

    @model_validator(mode="after")
    def _radii(self):
        given = [self.radius is not None, self.radius_min is not None or
                 self.radius_max is not None, self.radii is not None]
        if sum(given) != 1:
            raise ValueError("give exactly one of radius, radius_min with radius_max, radii")
        if self.radii is not None:
            if not self.radii or any(not r > 0 for r in self.radii):
                raise ValueError(f"radii must be a non-empty list of values > 0 m (got "
                                 f"{self.radii})")
            if self.count is not None and self.count != len(self.radii):
                raise ValueError(f"count {self.count} differs from len(radii) {len(self.radii)}")
        else:
            if self.count is None:
                raise ValueError("count is required with radius or radius_min/radius_max")
            if given[1]:
                if self.radius_min is None or self.radius_max is None:
                    raise ValueError("give both radius_min and radius_max")
                if self.radius_min > self.radius_max:
                    raise ValueError(f"radius_min {self.radius_min} must be <= radius_max "
                                     f"{self.radius_max}")
        return self


class MaterialTable(Strict):
    """``[material]``: density and the contact law of Sect. 2.1 (Eq. 2.2, Fig. 2.4)."""

    density: float = Field(gt=0)
    normal_stiffness: float = Field(gt=0)
    #: default: half the normal stiffness
    tangential_stiffness: float | None = Field(default=None, ge=0)
    friction_angle: float = Field(default=30.0, ge=0, lt=90)
    damping_ratio: float = Field(default=0.0, ge=0, lt=1)
    tensile_strength: float = Field(default=0.0, ge=0)
    cohesion: float = Field(default=0.0, ge=0)
    bond_friction_angle: float | None = Field(default=None, ge=0, lt=90)
    interaction_range: float = Field(default=1.0, ge=1, le=2)
    #: false: contacts that are not bonded only push (the dashpot cannot pull)
    dashpot_pulls: bool = True

    @property
    def cohesive(self) -> bool:
        """True when bonds are made before loading (a strength is given)."""
        return self.tensile_strength > 0 or self.cohesion > 0

    def law_arguments(self) -> dict:
        """Keyword arguments of :class:`mesolab.dem.ContactLaw`."""
        tangential = (0.5 * self.normal_stiffness if self.tangential_stiffness is None
                      else self.tangential_stiffness)
        return {"normal_stiffness": self.normal_stiffness,
                "tangential_stiffness": tangential, "friction_angle": self.friction_angle,
                "damping_ratio": self.damping_ratio, "tensile_strength": self.tensile_strength,
                "cohesion": self.cohesion, "bond_friction_angle": self.bond_friction_angle,
                "dashpot_pulls": self.dashpot_pulls}


class LoadingTable(Strict):
    """``[test]``: the test setup.

    ``gravity_deposition``: the spheres settle in the box for ``settle_steps``.
    ``oedometric_compression``: after settling (bonds made then, if the material is
    cohesive) the top wall is put on the packing and moves down at ``strain_rate`` until
    ``final_strain``; the side walls stay put.
    ``triaxial`` (Fig. B.3): after settling the top wall is put on the packing; the four
    lateral walls and the top wall are servo-controlled to ``confining_pressure`` [Pa]
    (isotropic consolidation, contact friction ``consolidation_friction_angle``) until
    all six wall stresses stay within ``consolidation_tolerance`` of it for
    ``consolidation_checks`` successive checks (``run.record_every`` steps apart; at most
    ``consolidation_steps``); then the top wall moves down at ``strain_rate`` up to
    ``final_strain`` while the lateral walls keep the confinement. The servo removes
    ``servo_fraction`` of a wall's stress error per step at most
    ``servo_max_velocity`` [m/s] (default: the top wall's shearing speed x 10).
    ``tension`` (Sect. 2.1, Figs. 2.3-2.4): after settling, the packing is consolidated
    as for the triaxial test to ``consolidation_pressure`` [Pa], every pair within the
    interaction range is bonded (stress-free, at rest), the walls are removed and the
    spheres whose centres lie within ``grip_layer`` [m] of the bottom and of the top are
    gripped: the bottom ones held, the top ones pulled up at ``strain_rate`` times the
    specimen height until ``final_strain`` (:mod:`mesolab.dem.tension`); the servo's
    default largest speed there is ``0.01 r_min / time_step``.
    ``three_point_bending`` (Fig. B.4): as ``tension``, on a beam along x; the spheres
    within ``grip_layer`` of the bottom and ``support_length`` [m] of either end are held
    (supports), those within ``grip_layer`` of the top and ``support_length / 2`` of
    mid-span are pushed down at ``strain_rate`` times the span until the deflection is
    ``final_strain`` times the span (:mod:`mesolab.dem.bending`); ``supports``:
    ``"contact"`` (default: supports and punch touch the beam by contact only, a simply
    supported beam) or ``"bonded"`` (they stay bonded to it, a partial clamp).
    A key that the type does not read is refused, the consolidation's too
    (:data:`CONSOLIDATION_KEYS`, for deposition and oedometric compression).
    """

    type: Literal["gravity_deposition", "oedometric_compression", "triaxial", "tension",
                  "three_point_bending"]
    gravity: float = Field(default=9.81, ge=0)
    settle_steps: int = Field(default=10_000, ge=0)
    strain_rate: float | None = Field(default=None, gt=0)
    final_strain: float | None = Field(default=None, gt=0, lt=1)
    confining_pressure: float | None = Field(default=None, gt=0)
    consolidation_friction_angle: float | None = Field(default=None, ge=0, lt=90)
    consolidation_tolerance: float = Field(default=0.01, gt=0, lt=1)
    consolidation_checks: int = Field(default=5, ge=1)
    consolidation_steps: int = Field(default=200_000, ge=1)
    servo_fraction: float = Field(default=0.2, gt=0, le=1)
    servo_max_velocity: float | None = Field(default=None, gt=0)
    consolidation_pressure: float | None = Field(default=None, gt=0)
    grip_layer: float | None = Field(default=None, gt=0)
    support_length: float | None = Field(default=None, gt=0)
    supports: Literal["contact", "bonded"] | None = None

    @model_validator(mode="after")
    def _loading(self):
        loading = self.type != "gravity_deposition"
        for key in ("strain_rate", "final_strain"):
            if loading and getattr(self, key) is None:
                raise ValueError(f"{key} is required for type {self.type!r}")
            if not loading and getattr(self, key) is not None:
                raise ValueError(f"{key} does not apply to type {self.type!r}")
        triaxial = self.type == "triaxial"
        if triaxial and self.confining_pressure is None:
            raise ValueError("confining_pressure is required for type 'triaxial'")
        if not triaxial and self.confining_pressure is not None:
            raise ValueError(f"confining_pressure does not apply to type {self.type!r}")
        consolidated = self.type in ("triaxial", *BONDED)
        for key in ("consolidation_friction_angle", "servo_max_velocity"):
            if not consolidated and getattr(self, key) is not None:
                raise ValueError(f"{key} does not apply to type {self.type!r}")
        # these have defaults, so only a key written in the file tells: without servo
        # walls (deposition, oedometric) nothing reads them, and silence would hide that
        for key in CONSOLIDATION_KEYS:
            if not consolidated and key in self.model_fields_set:
                raise ValueError(f"{key} does not apply to type {self.type!r} (no servo "
                                 f"consolidation; got {getattr(self, key)!r})")
        for key, types in (("consolidation_pressure", BONDED), ("grip_layer", BONDED),
                           ("support_length", ("three_point_bending",))):
            if self.type in types and getattr(self, key) is None:
                raise ValueError(f"{key} is required for type {self.type!r}")
            if self.type not in types and getattr(self, key) is not None:
                raise ValueError(f"{key} does not apply to type {self.type!r}")
        if self.type == "three_point_bending" and self.supports is None:
            self.supports = "contact"
        if self.type != "three_point_bending" and self.supports is not None:
            raise ValueError(f"supports does not apply to type {self.type!r}")
        return self


class RunTable(Strict):
    """``[run]``: numerics, recording and checkpoints."""

    time_step: float | Literal["auto"] = "auto"
    #: fraction of the critical time step (a proven bound, mesolab.dem.timestep) used
    #: with time_step = "auto"
    safety: float = Field(default=0.9, gt=0, le=1)
    #: Verlet margin as a fraction of the smallest radius
    margin: float = Field(default=0.1, gt=0, le=1)
    local_damping: float = Field(default=0.3, ge=0, lt=1)
    record_every: int = Field(default=100, ge=1)
    #: VTU snapshots at evenly spaced steps (plus the first and the last)
    snapshots: int = Field(default=4, ge=0, le=1000)
    checkpoint_seconds: float = Field(default=60.0, gt=0)

    @field_validator("time_step")
    @classmethod
    def _step(cls, time_step):
        if time_step != "auto" and not time_step > 0:
            raise ValueError("must be > 0 s or 'auto'")
        return time_step


class Scenario(Strict):
    """A whole DEM scenario file."""

    packing: PackingTable
    material: MaterialTable
    test: LoadingTable
    run: RunTable


def load(data: dict) -> Scenario:
    """Validate a parsed scenario table by table; one-line :class:`InputError` if bad."""
    check_tables(data, TABLES, required=("packing", "material", "test"))
    packing = validate(PackingTable, data["packing"], prefix="packing")
    material = validate(MaterialTable, data["material"], prefix="material")
    test = validate(LoadingTable, data["test"], prefix="test")
    run = validate(RunTable, data.get("run", {}), prefix="run")
    if material.cohesive and test.type not in ("oedometric_compression", *BONDED):
        raise InputError(f"material.tensile_strength/cohesion need test.type = "
                         f"'oedometric_compression', 'tension' or 'three_point_bending' "
                         f"(bonds are made after settling; got {test.type!r})")
    if not material.cohesive:
        # no bond is made without a strength, so these would be read by nothing
        for key in BOND_KEYS:
            if key in material.model_fields_set:
                raise InputError(f"material.{key} applies only to a cohesive material "
                                 f"(tensile_strength or cohesion > 0: bonds); got "
                                 f"{getattr(material, key)!r} with neither")
    if test.type in BONDED and not material.tensile_strength > 0:
        raise InputError(f"material.tensile_strength must be > 0 N for test.type = "
                         f"{test.type!r} (got {material.tensile_strength})")
    return Scenario(packing=packing, material=material, test=test, run=run)
