"""The lattice scenario file: ``[specimen]``, ``[material]``, ``[loading]``, ``[output]``.

Each table maps one-to-one onto a pydantic model; see ``examples/*.toml``. SI units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import Field

from mesolab.config import Strict, check_tables, read_toml, validate
from mesolab.errors import InputError
from mesolab.lattice.material import PHASE_NAMES, Material
from mesolab.specimen.aggregates import AggregatesConfig
from mesolab.specimen.build import SpecimenConfig

#: S_critical of Eq. 4.26: steps needed to take a beam from rest to eps_min.
S_CRITICAL = 500


_BENDING, _NM = ("three_point_bending",), ("nooru_mohamed",)
_FACES = ("tension", "compression", "shear")
#: the tests that read each [loading] key other than test, step, max_steps, fracture and
#: stop_at_fraction_of_peak, which all read (control and max_cmod: check_control)
KEY_TESTS = {
    "edges": _FACES,  # smooth or rough loaded faces
    "axis": _FACES + ("torsion",),
    "max_strain": _FACES + ("torsion",) + _NM,  # bending stops on max_deflection
    "depth": _BENDING + _NM, "thickness": _BENDING + _NM,
    "notch_depth": _BENDING + _NM, "notch_width": _BENDING + _NM,
    "span": _BENDING, "overhang": _BENDING, "max_deflection": _BENDING,
    "path": _NM, "shear_force": _NM, "shear_rate": _NM,
}


class LoadingConfig(Strict):
    """The ``[loading]`` table: test, edges, increment and stop rules (Ch. 5)."""

    test: Literal["tension", "compression", "shear", "torsion", "three_point_bending",
                  "nooru_mohamed"] = "tension"
    edges: Literal["smooth", "rough"] = "smooth"
    axis: Literal["x", "y", "z"] | None = None  # default: y in 2D, z in 3D
    # m per step (rad per step for torsion); the test sets the sign, so > 0
    step: Annotated[float, Field(gt=0)] | Literal["auto"] = "auto"
    max_strain: float = Field(0.001, gt=0)
    stop_at_fraction_of_peak: float = Field(0.2, gt=0, lt=1)
    max_steps: int = Field(200_000, ge=1)
    fracture: bool = True
    # three-point bending (Sect. 5.7, Fig. 3.13) and Nooru-Mohamed (Sect. 5.1, Fig. 5.9):
    # the specimen box and its notches follow from these keys (see mesolab.loading.geometry)
    depth: float | None = Field(None, gt=0)  # D, m (bending: beam depth; NM: side, 0.2)
    span: float | None = Field(None, gt=0)  # m, default 3 D
    overhang: float | None = Field(None, ge=0)  # m beyond each support, default D/4
    thickness: float | None = Field(None, gt=0)  # m: out-of-plane (2D force) or 3D depth
    notch_depth: float | None = Field(None, gt=0)  # m (bending: D/10; NM: 25 mm)
    notch_width: float | None = Field(None, gt=0)  # m (bending: 3 mm; NM: 5 mm)
    max_deflection: float | None = Field(None, gt=0)  # m, bending stop (default D/200)
    # bending: what the machine holds to a constant rate, the load point's deflection or
    # the crack-mouth opening (CMOD; the load point may move back in a snap-back, see
    # mesolab.loading.control.OpeningControl); max_cmod stops either (default under
    # "cmod": mesolab.lattice.force_tests.BENDING_MAX_CMOD_RATIO D)
    control: Literal["deflection", "cmod"] = "deflection"
    max_cmod: float | None = Field(None, gt=0)  # m
    path: Literal["4a", "4b", "4c"] | None = None  # Nooru-Mohamed load path
    shear_force: float | None = Field(None, gt=0)  # N, overrides the path's value
    shear_rate: float = Field(1.0, gt=0)  # NM shear ramp: displacement per step / step

    def resolved_axis(self, dimension: int) -> str:
        return self.axis or ("y" if dimension == 2 else "z")


class NonlocalConfig(Strict):
    """The ``[nonlocal]`` table: fracture decided by the non-local strain (Sect. 4.6).

    ``length`` is l_c of Eq. 4.21 (m); beams whose centres lie within
    ``radius_factor * length`` are averaged (3 l_c in the thesis).
    """

    length: float = Field(gt=0)
    radius_factor: float = Field(3.0, gt=0, le=6)


class OutputConfig(Strict):
    """The ``[output]`` table: how often to record."""

    every: int = Field(50, ge=1)  # steps between curve rows
    vtk_every: int = Field(5000, ge=0)  # steps between VTK snapshots (0: first and last)
    checkpoint_seconds: float = Field(30.0, gt=0)  # wall time between checkpoints
    # -- surface strain maps in the DIC format (mesolab.analysis.surface_strain, Fig. 5.31)
    strain_map_every: int = Field(0, ge=0)  # steps between strain_map_NNNNNNNN.* (0: off)
    strain_map_spacing: float | None = Field(None, gt=0)  # grid spacing, m (default 2 g)
    strain_map_subset: float | None = Field(None, gt=0)  # subset side, m (default 3 spacings)
    strain_map_face: Literal["x-", "x+", "y-", "y+", "z-", "z+"] | None = None  # 3D face
    strain_map_png: bool = False  # also the DIC module's PNG maps
    # -- end surface strain maps


class PhasesConfig(Strict):
    """The ``[phases]`` table of a multi-phase (concrete) specimen (Sect. 2.2, 5.2-5.8).

    ``preset`` names a material set of Chapter 5 (``mesolab.specimen.presets``:
    "three-phase" is Table 5.6, "three-phase-5.5", "two-phase", "one-phase", ...);
    ``[phases.matrix]``, ``[phases.aggregate]`` and ``[phases.bond]`` take the keys of
    ``[material]`` and override the preset's values key by key.
    """

    preset: str | None = None
    matrix: Material
    aggregate: Material
    bond: Material

    def materials(self) -> list[Material]:
        """Materials by phase id: matrix, aggregate, bond."""
        return [self.matrix, self.aggregate, self.bond]


class Scenario(Strict):
    """A whole lattice scenario."""

    specimen: SpecimenConfig = Field(default_factory=SpecimenConfig)
    material: Material = Field(default_factory=Material)
    loading: LoadingConfig = Field(default_factory=LoadingConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)
    phases: PhasesConfig | None = None
    aggregates: AggregatesConfig | None = None
    nonlocal_: NonlocalConfig | None = Field(None, alias="nonlocal")

    model_config = {**Strict.model_config, "populate_by_name": True}

    def materials(self) -> list[Material]:
        """The phase materials, in phase-id order (one entry for one-phase specimens)."""
        return self.phases.materials() if self.phases else [self.material]


TABLES = {"specimen": SpecimenConfig, "material": Material, "loading": LoadingConfig,
          "output": OutputConfig}


def _parse_phases(table: dict, aggregates_table: dict | None):
    """Merge ``[phases]`` over its preset; returns (PhasesConfig, AggregatesConfig)."""
    from mesolab.specimen.presets import PRESET_NAMES, get_preset

    if not isinstance(table, dict):
        raise InputError(f"phases must be a table (got {table!r})")
    unknown = sorted(set(table) - {"preset", *PHASE_NAMES})
    if unknown:
        raise InputError(f"phases.{unknown[0]} is not a known key (expected preset, "
                         f"{', '.join(PHASE_NAMES)})")
    name = table.get("preset")
    base: dict[str, dict] = {}
    preset_aggregates = None
    if name is not None:
        if not isinstance(name, str) or name.strip().lower() not in PRESET_NAMES:
            raise InputError(f"phases.preset must be one of {', '.join(PRESET_NAMES)} "
                             f"(got {name!r})")
        preset = get_preset(name)
        base = {k: v.model_dump() for k, v in preset.phases.items()}
        preset_aggregates = preset.aggregates
    merged = {}
    for phase in PHASE_NAMES:
        override = table.get(phase, {})
        if not isinstance(override, dict):
            raise InputError(f"phases.{phase} must be a table (got {override!r})")
        values = dict(base.get(phase, base.get("matrix", {})))
        if phase not in base and phase not in table and name is None:
            raise InputError(f"phases.{phase} is missing (give it or a phases.preset)")
        values.update(override)
        merged[phase] = validate(Material, values, prefix=f"phases.{phase}")
    phases = PhasesConfig(preset=name, **merged)
    values = preset_aggregates.model_dump() if preset_aggregates is not None else {}
    if aggregates_table is not None:
        if not isinstance(aggregates_table, dict):
            raise InputError(f"aggregates must be a table (got {aggregates_table!r})")
        values.update(aggregates_table)
    elif preset_aggregates is None:
        raise InputError("aggregates table is missing: a specimen with [phases] needs "
                         "[aggregates] (grading, fraction, d_min, d_max, seed)")
    return phases, validate(AggregatesConfig, values, prefix="aggregates")


def check_control(loading: LoadingConfig) -> None:
    """Refuse ``loading.control = "cmod"`` and ``loading.max_cmod`` outside bending.

    The crack-mouth opening is measured across the bending beam's notch mouth only
    (:func:`mesolab.loading.tests.bending_setup`).
    """
    if loading.test == "three_point_bending":
        return
    if loading.control != "deflection":
        raise InputError(f"loading.control = {loading.control!r} needs test = "
                         f"'three_point_bending' (got test {loading.test!r}); other tests "
                         "take 'deflection' (displacement control)")
    if loading.max_cmod is not None:
        raise InputError(f"loading.max_cmod applies only to three_point_bending (got test "
                         f"{loading.test!r})")


def check_applicable(loading: LoadingConfig) -> None:
    """Refuse a ``[loading]`` key given to a test that does not use it.

    Each test reads only some of the table's keys (:data:`KEY_TESTS`); a key meant for
    another test, ``span`` in a Nooru-Mohamed run or ``edges`` in torsion, which holds
    its bottom face and turns its top face whole, would otherwise be ignored silently.
    Keys left at their defaults are not judged.
    """
    for key, tests in KEY_TESTS.items():
        if key in loading.model_fields_set and loading.test not in tests:
            names = ", ".join(tests[:-1]) + " or " * (len(tests) > 1) + tests[-1]
            raise InputError(f"loading.{key} applies only to {names} (got test "
                             f"{loading.test!r})")


def parse_scenario(data: dict) -> Scenario:
    """Validate a parsed scenario table by table, with one-line errors."""
    check_tables(data, sorted(set(TABLES) | {"phases", "aggregates", "nonlocal"}))
    tables = {name: validate(model, data.get(name, {}), prefix=name)
              for name, model in TABLES.items()}
    if "phases" in data:
        if "material" in data:
            raise InputError("give either [material] (one phase) or [phases] (aggregate, "
                             "matrix, bond), not both")
        tables["phases"], tables["aggregates"] = _parse_phases(data["phases"],
                                                               data.get("aggregates"))
    elif "aggregates" in data:
        raise InputError("aggregates need [phases] (e.g. phases.preset = 'three-phase')")
    if "nonlocal" in data:
        tables["nonlocal_"] = validate(NonlocalConfig, data["nonlocal"], prefix="nonlocal")
    check_control(tables["loading"])
    check_applicable(tables["loading"])
    from mesolab.loading.geometry import derive_specimen

    tables["specimen"] = derive_specimen(tables["specimen"], tables["loading"])
    return Scenario(**tables)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return parse_scenario(read_toml(path))


def step_size(scenario: Scenario, eps_min: float) -> float:
    """Displacement per step: given, or from S_critical = g eps_min / t > 500 (Eq. 4.26)."""
    step = scenario.loading.step
    if step == "auto":
        t = scenario.specimen.cell * eps_min / S_CRITICAL
        if scenario.loading.test == "torsion":  # rotation per step: t over the bar radius
            t /= 0.5 * min(scenario.specimen.size[:2])
        return t
    return float(step)  # > 0: LoadingConfig checks it
