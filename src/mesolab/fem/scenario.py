"""FEM scenario files: the ``[mesh]``, ``[material]``, ``[test]`` and ``[run]`` tables (SI).

``[mesh]`` maps onto :func:`mesolab.fem.box_mesh` (or :func:`mesolab.fem.read_mesh` with
``file``); ``[material]`` and ``[test]`` onto the setup that ``test.type`` names:

* ``"uniaxial_extension"`` (default): :func:`mesolab.fem.setups.uniaxial_extension`
  (Fig. B.5), keys ``strain``, ``strain_rate``, ``ramp_fraction``, ``gravity``;
* ``"wave"``: :func:`mesolab.fem.wave.bar_wave`, keys ``pulse_stress``,
  ``pulse_duration``, ``far_end``, ``stations``, ``duration``;
* ``"cantilever"``: :func:`mesolab.fem.cantilever.cantilever`, keys ``gravity``,
  ``periods``;

``[run]`` onto the time step, the damping of :class:`mesolab.fem.CentralDifference` and
what is recorded. A key of another test type is refused like any unknown key. Every bad
value is a one-line :class:`InputError` naming its key.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, field_validator

from mesolab.config import Strict, check_tables, validate
from mesolab.errors import InputError
from mesolab.memory import too_large

#: Bytes a running mesh takes per linear tetrahedron: 167 of state and 96 of force
#: scratch (4 nodes x 3 components x 8 bytes), as ``benchmarks/bench_fem.py`` measures
#: them on its 100 800-element beam
LEAST_BYTES_PER_TETRAHEDRON = 167.0 + 4 * 3 * 8.0

TABLES = ("mesh", "material", "test", "run")
BOX_KEYS = ("length", "width", "height", "divisions")
#: keys of the box mesher (:func:`mesolab.fem.box_mesh`) that have defaults
MESHER_KEYS = ("scheme", "distortion", "seed")


def check_mesh_source(table, name: str, file_key: str) -> None:
    """InputError unless the table ``[name]`` gives either a mesh file (``file_key``) or
    all of the box keys (:data:`BOX_KEYS`), not both (``mesolab fem``'s ``[mesh]``,
    ``mesolab couple``'s ``[solid]``). The box mesher's own keys with defaults
    (:data:`MESHER_KEYS`) are refused with a file too: nothing would read them."""
    file = getattr(table, file_key)
    given = [key for key in BOX_KEYS if getattr(table, key) is not None]
    given += [key for key in MESHER_KEYS
              if key in table.model_fields_set and key in type(table).model_fields]
    if file is not None and given:
        raise InputError(f"{name}.{given[0]} does not apply with {name}.{file_key} (the file "
                         f"gives the mesh; got {getattr(table, given[0])!r})")
    missing = [key for key in BOX_KEYS if getattr(table, key) is None]
    if file is None and missing:
        raise InputError(f"{name}.{missing[0]} is required (or give {name}.{file_key})")


class MeshTable(Strict):
    """``[mesh]``: a structured beam ``length x width x height`` [m], or a mesh file."""

    file: str | None = None
    length: float | None = Field(default=None, gt=0)
    width: float | None = Field(default=None, gt=0)
    height: float | None = Field(default=None, gt=0)
    divisions: list[int] | None = None
    scheme: Literal["five", "six"] = "six"
    distortion: float = Field(default=0.0, ge=0, lt=0.3)
    seed: int = Field(default=1, ge=0, lt=2**63)

    @field_validator("divisions")
    @classmethod
    def _divisions(cls, value):
        if value is not None and (len(value) != 3 or min(value) < 1 or max(value) > 2000):
            raise ValueError("must be 3 integers in 1..2000")
        if value is not None:
            # five tetrahedra a box at the least (scheme "five"; "six" has six)
            reason = too_large(5 * math.prod(value), LEAST_BYTES_PER_TETRAHEDRON,
                               "tetrahedra")
            if reason:
                raise ValueError(f"would make {reason}")
        return value

    def check_source(self) -> None:
        """InputError unless the table gives either ``file`` or all of the box's keys."""
        check_mesh_source(self, "mesh", "file")


class MaterialTable(Strict):
    """``[material]``: isotropic linear elasticity."""

    young_modulus: float = Field(gt=0, allow_inf_nan=False)
    poisson_ratio: float = Field(gt=-1, lt=0.5)
    density: float = Field(gt=0, allow_inf_nan=False)


def _three_numbers(value):
    if len(value) != 3:
        raise ValueError("must be 3 numbers in m/s^2")
    return value


class SetupTable(Strict):
    """``[test]`` of ``type = "uniaxial_extension"`` (Fig. B.5, the default)."""

    type: Literal["uniaxial_extension"] = "uniaxial_extension"
    strain: float = Field(default=1e-3, ge=-0.05, le=0.05)
    strain_rate: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    ramp_fraction: float = Field(default=0.1, ge=0, lt=1)
    gravity: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0])

    @field_validator("strain")
    @classmethod
    def _nonzero(cls, value):
        if value == 0:
            raise ValueError("must be nonzero")
        return value

    _vector = field_validator("gravity")(_three_numbers)


class WaveTable(Strict):
    """``[test]`` of ``type = "wave"``: a sin^2 stress pulse along a bar
    (:func:`mesolab.fem.wave.bar_wave`)."""

    type: Literal["wave"]
    #: peak axial stress at the struck end [Pa]; < 0 is a blow (compression)
    pulse_stress: float = Field(default=-1e6, allow_inf_nan=False)
    #: pulse duration T [s]; default: the pulse spans a fifth of the bar
    pulse_duration: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    far_end: Literal["free", "fixed"] = "free"
    #: station positions, fractions of the length from the struck end
    stations: list[float] = Field(default_factory=lambda: [0.25, 0.5, 0.75],
                                  min_length=1, max_length=20)
    #: run time [s]; default 2 L / c_0 + T
    duration: float | None = Field(default=None, gt=0, allow_inf_nan=False)

    @field_validator("pulse_stress")
    @classmethod
    def _nonzero(cls, value):
        if value == 0:
            raise ValueError("must be nonzero")
        return value

    @field_validator("stations")
    @classmethod
    def _fractions(cls, value):
        if not all(0 < fraction < 1 for fraction in value):
            raise ValueError("must be fractions of the length in (0, 1)")
        return value


class CantileverTable(Strict):
    """``[test]`` of ``type = "cantilever"``: a clamped beam sagging under gravity
    (:func:`mesolab.fem.cantilever.cantilever`)."""

    type: Literal["cantilever"]
    gravity: list[float] = Field(default_factory=lambda: [0.0, 0.0, -9.81])
    #: run time in periods of the first bending mode
    periods: float = Field(default=2.0, gt=0, le=1000)

    _vector = field_validator("gravity")(_three_numbers)


#: the ``[test]`` table of each test type
SETUP_TABLES = {"uniaxial_extension": SetupTable, "wave": WaveTable,
                "cantilever": CantileverTable}
TestTable = Annotated[SetupTable | WaveTable | CantileverTable, Field(discriminator="type")]


class RunTable(Strict):
    """``[run]``: time step, damping, records and checkpoints."""

    time_step: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    #: fraction of the (already conservative) critical time step when time_step is not given
    safety: float = Field(default=0.8, gt=0, le=1)
    #: Cundall's beta; default: 0.3 for uniaxial_extension, 0 for wave and cantilever
    local_damping: float | None = Field(default=None, ge=0, lt=1)
    #: alpha [1/s]; default: 0, for the cantilever 2 omega_1 (first mode critical)
    mass_damping: float | None = Field(default=None, ge=0, allow_inf_nan=False)
    record_every: int | None = Field(default=None, ge=1)
    #: VTU snapshots, evenly spaced from step 0 to the last
    snapshots: int = Field(default=3, ge=0, le=1000)
    #: wall seconds between checkpoints (``--resume``); Ctrl-C/SIGTERM always writes one
    checkpoint_seconds: float = Field(default=60.0, gt=0)


class Scenario(Strict):
    """A whole FEM scenario file."""

    mesh: MeshTable
    material: MaterialTable
    test: TestTable = Field(default_factory=SetupTable)
    run: RunTable = Field(default_factory=RunTable)


def load(data: dict) -> Scenario:
    """Validate a parsed scenario table by table; one-line :class:`InputError` if bad."""
    check_tables(data, TABLES, required=("mesh", "material"))
    mesh = validate(MeshTable, data["mesh"], prefix="mesh")
    mesh.check_source()
    tables = {"mesh": mesh,
              "material": validate(MaterialTable, data["material"], prefix="material"),
              "test": _test_table(data.get("test")),
              "run": validate(RunTable, data.get("run"), prefix="run")}
    return Scenario(**tables)


def _test_table(data):
    """The ``[test]`` table, validated against the schema of its ``type``."""
    if isinstance(data, dict) and "type" in data:
        kind = data["type"]
        if kind not in SETUP_TABLES:
            raise InputError(f"test.type must be one of {', '.join(map(repr, SETUP_TABLES))} "
                             f"(got {kind!r})")
        return validate(SETUP_TABLES[kind], data, prefix="test")
    return validate(SetupTable, data, prefix="test")
