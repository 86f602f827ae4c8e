"""Coupled DEM-FEM scenario files: ``[solid]``, ``[spheres]`` or ``[packing]``,
``[contact]``, ``[test]`` and ``[run]`` tables (SI units, angles in degrees).

* ``[solid]``: the elastic block ``[0, length] x [0, width] x [0, height]`` meshed by
  :func:`mesolab.fem.box_mesh`, or ``mesh = "file.msh"`` (any tetrahedral mesh that
  :func:`mesolab.fem.read_mesh` reads; impact only), its material, and ``support``
  (``"free"``, or ``"base"``: every node of the lowest ``z`` held);
* ``[spheres]`` (``impact``): ``positions`` of the thrown spheres, one ``radius``,
  ``density`` and ``velocity``;
* ``[packing]`` (``granular_load``): a seeded random packing of ``count`` spheres
  (radii uniform in ``radius_min..radius_max``) in the box ``fill_height`` tall above the
  column's top face, within the column's footprint (DEM side walls there);
* ``[contact]``: one contact law (Eq. 2.2) for sphere-surface, sphere-sphere and
  sphere-wall contacts;
* ``[test]``: ``type = "impact"`` (``duration``, ``gravity``) or ``"granular_load"``
  (``settle_time``, ``gravity``, ``solid_gravity``);
* ``[run]``: time step, damping, records, snapshots, checkpoints.

Every bad value is a one-line :class:`InputError` that names its key.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from mesolab.config import Strict, check_tables, validate
from mesolab.errors import InputError
from mesolab.fem.scenario import check_mesh_source

TABLES = ("solid", "spheres", "packing", "contact", "test", "run")


class SolidTable(Strict):
    """``[solid]``: an elastic block meshed from the box keys, or any tetrahedral mesh
    file (``mesh``: what :func:`mesolab.fem.read_mesh` reads; ``mesolab couple`` makes a
    relative path relative to the scenario file), its material and its support."""

    mesh: str | None = None
    length: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    width: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    height: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    divisions: list[int] | None = None
    scheme: Literal["five", "six"] = "six"
    young_modulus: float = Field(gt=0, allow_inf_nan=False)
    poisson_ratio: float = Field(gt=-1, lt=0.5)
    density: float = Field(gt=0, allow_inf_nan=False)
    support: Literal["free", "base"] = "free"

    @field_validator("divisions")
    @classmethod
    def _divisions(cls, value):
        if value is not None and (len(value) != 3 or min(value) < 1 or max(value) > 200):
            raise ValueError("must be 3 integers in 1..200")
        return value

    def check_source(self) -> None:
        """InputError unless the table gives either ``mesh`` or all of the box keys."""
        check_mesh_source(self, "solid", "mesh")


def _vector(value):
    if len(value) != 3:
        raise ValueError("must be 3 numbers")
    return value


class SpheresTable(Strict):
    """``[spheres]``: the spheres of an impact, all alike."""

    positions: list[list[float]] = Field(min_length=1, max_length=10_000)
    radius: float = Field(gt=0, allow_inf_nan=False)
    density: float = Field(gt=0, allow_inf_nan=False)
    velocity: list[float] = Field(default_factory=lambda: [0.0, 0.0, -1.0])

    @field_validator("positions")
    @classmethod
    def _positions(cls, value):
        if any(len(row) != 3 for row in value):
            raise ValueError("must be a list of [x, y, z] in m")
        return value

    _velocity = field_validator("velocity")(_vector)


class PackingTable(Strict):
    """``[packing]``: a seeded loose packing above the column."""

    count: int = Field(ge=1, le=100_000)
    radius_min: float = Field(gt=0, allow_inf_nan=False)
    radius_max: float = Field(gt=0, allow_inf_nan=False)
    density: float = Field(gt=0, allow_inf_nan=False)
    fill_height: float = Field(gt=0, allow_inf_nan=False)
    seed: int = Field(default=1, ge=0, lt=2**63)


class ContactTable(Strict):
    """``[contact]``: the DEM contact law (Sect. 2.1, Eq. 2.2) of every contact."""

    normal_stiffness: float = Field(gt=0, allow_inf_nan=False)
    #: default: half the normal stiffness
    tangential_stiffness: float | None = Field(default=None, ge=0, allow_inf_nan=False)
    friction_angle: float = Field(default=0.0, ge=0, lt=90)
    damping_ratio: float = Field(default=0.0, ge=0, lt=1)
    #: false: contacts only push (the dashpot cannot pull)
    dashpot_pulls: bool = True


class ImpactTable(Strict):
    """``[test]`` of ``type = "impact"``."""

    type: Literal["impact"]
    #: run time [s]; default: until the first sphere has had time to come back to its
    #: start, ``2 gap / speed + 3 pi sqrt(m / K_n)``
    duration: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    gravity: float = Field(default=0.0, ge=0, allow_inf_nan=False)


class GranularLoadTable(Strict):
    """``[test]`` of ``type = "granular_load"``."""

    type: Literal["granular_load"]
    settle_time: float = Field(default=0.2, gt=0, allow_inf_nan=False)
    gravity: float = Field(default=9.81, gt=0, allow_inf_nan=False)
    #: the column's own weight too (then the expected mid-third strain includes it)
    solid_gravity: bool = False


TestTable = Annotated[ImpactTable | GranularLoadTable, Field(discriminator="type")]
TEST_TABLES = {"impact": ImpactTable, "granular_load": GranularLoadTable}


class RunTable(Strict):
    """``[run]``: time step, damping, records and checkpoints."""

    time_step: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    #: fraction of the combined critical time step (the engines' omega^2 added, each a
    #: proven bound) when time_step is not given
    safety: float = Field(default=0.8, gt=0, le=1)
    #: Verlet margins, as a fraction of the smallest sphere radius
    margin: float = Field(default=0.1, gt=0, le=1)
    #: Cundall's local damping of the spheres; default 0 (impact), 0.3 (granular_load)
    sphere_damping: float | None = Field(default=None, ge=0, lt=1)
    #: Cundall's local damping of the solid's nodes; default as sphere_damping
    solid_damping: float | None = Field(default=None, ge=0, lt=1)
    record_every: int | None = Field(default=None, ge=1)
    #: VTU snapshots (spheres and solid), evenly spaced from step 0 to the last
    snapshots: int = Field(default=3, ge=0, le=1000)
    checkpoint_seconds: float = Field(default=60.0, gt=0)


class Scenario(Strict):
    """A whole coupled scenario."""

    solid: SolidTable
    spheres: SpheresTable | None = None
    packing: PackingTable | None = None
    contact: ContactTable
    test: TestTable
    run: RunTable = Field(default_factory=RunTable)


def load(data: dict) -> Scenario:
    """Validate a parsed scenario table by table; one-line :class:`InputError` if bad."""
    check_tables(data, TABLES, required=("solid", "contact", "test"))
    test = data["test"]
    kind = test.get("type") if isinstance(test, dict) else None
    if kind not in TEST_TABLES:
        raise InputError(f"test.type must be one of {', '.join(map(repr, TEST_TABLES))} "
                         f"(got {kind!r})")
    bodies = "spheres" if kind == "impact" else "packing"
    other = "packing" if kind == "impact" else "spheres"
    if bodies not in data:
        raise InputError(f"[{bodies}] table is required by test.type = {kind!r} but missing")
    if other in data:
        raise InputError(f"[{other}] does not apply to test.type = {kind!r} (give [{bodies}])")
    solid = validate(SolidTable, data["solid"], prefix="solid")
    solid.check_source()
    if kind == "granular_load" and solid.mesh is not None:
        raise InputError("solid.mesh does not apply to test.type = 'granular_load' (its "
                         "column's top face, base and middle third come from the box keys; "
                         f"got {solid.mesh!r})")
    tables = {"solid": solid,
              "contact": validate(ContactTable, data["contact"], prefix="contact"),
              "test": validate(TEST_TABLES[kind], test, prefix="test"),
              "run": validate(RunTable, data.get("run"), prefix="run")}
    if kind == "impact":
        tables["spheres"] = validate(SpheresTable, data["spheres"], prefix="spheres")
    else:
        packing = validate(PackingTable, data["packing"], prefix="packing")
        if packing.radius_min > packing.radius_max:
            raise InputError(f"packing.radius_min must be <= packing.radius_max "
                             f"{packing.radius_max} m (got {packing.radius_min})")
        tables["packing"] = packing
    return Scenario(**tables)
