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
#: Sect. 4.9.4's bound in compression is 500 nu. nu is at most 1/3 (the rod lattice,
#: Hrennikoff's truss, the largest the lattice gives), so below this the rule is broken
#: whatever the p, and only there does a compression run get the warning
S_CRITICAL_COMPRESSION = S_CRITICAL / 3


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
        if (preset_aggregates is not None and "grading" in aggregates_table
                and aggregates_table["grading"] != preset_aggregates.grading):
            # a preset's diameter range belongs to its own curve: kept with another
            # curve, it cut that one silently (two-phase with gravel: 2-16 mm to 2-8 mm)
            for key in ("d_min", "d_max"):
                values.pop(key, None)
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


#: [material] (and [phases.*]) keys that only 3D reads: 2D beams have no twist term
MATERIAL_3D_KEYS = ("k_t",)
#: [material] keys that only a run whose beams may break reads (loading.fracture)
FRACTURE_KEYS = ("eps_max", "tau_max", "chi_max")
#: [specimen] keys that only one mesh reads (mesolab.specimen.build.build_specimen)
MESH_KEYS = {"r_max": "grid", "min_angle": "grid"}
#: [output] keys that only surface strain maps read (output.strain_map_every > 0)
STRAIN_MAP_KEYS = ("strain_map_spacing", "strain_map_subset", "strain_map_face",
                   "strain_map_png")


def _given_material_keys(data: dict, tables: dict) -> list[tuple[str, set]]:
    """(prefix, keys the file gives) of every phase material: ``[material]``, or the
    ``[phases.*]`` overrides (a preset's own values are not the user's to judge)."""
    if "phases" in data:
        return [(f"phases.{name}", set(data["phases"].get(name, {})))
                for name in PHASE_NAMES]
    return [("material", set(tables["material"].model_fields_set))]


def check_keys(data: dict, tables: dict) -> None:
    """Refuse keys of ``[specimen]``, ``[material]``, ``[phases.*]``, ``[aggregates]``,
    ``[nonlocal]`` and ``[output]`` that the scenario would accept and never read, and
    values of one table that another makes meaningless; one line naming the key.

    Judged on the keys the file gives (``model_fields_set``), before the bending and
    Nooru-Mohamed specimens are derived (:func:`mesolab.loading.geometry.derive_specimen`
    sets every key of the table it rebuilds).
    """
    specimen, loading, output = tables["specimen"], tables["loading"], tables["output"]
    given = specimen.model_fields_set
    for key, mesh in MESH_KEYS.items():
        if key in given and specimen.mesh != mesh:
            raise InputError(f"specimen.{key} applies only to specimen.mesh = {mesh!r} "
                             f"(got mesh {specimen.mesh!r})")
    if "seed" in given and specimen.irregularity == 0:
        raise InputError(f"specimen.seed has no effect with specimen.irregularity = 0, a "
                         f"regular grid (got seed {specimen.seed}); give irregularity > 0 "
                         "or leave seed out")
    rotation = specimen.rotation
    if rotation is not None:
        axis = [float(v) for v in rotation.axis]
        if specimen.dimension == 2 and "axis" in rotation.model_fields_set \
                and not (axis[0] == axis[1] == 0.0 and axis[2] > 0.0):
            # 2D turns in-plane about +z: another axis would be ignored (and -z turned
            # the wrong way)
            raise InputError(f"specimen.rotation.axis must be [0, 0, 1] (or left out) for a "
                             f"2D specimen, which turns in its plane (got {axis})")
        if specimen.dimension == 3 and rotation.angle != 0.0 and not any(axis):
            raise InputError(f"specimen.rotation.axis must be a non-zero vector (got {axis})")
    for prefix, keys in _given_material_keys(data, tables):
        if specimen.dimension == 2:
            for key in MATERIAL_3D_KEYS:
                if key in keys:
                    raise InputError(f"{prefix}.{key} applies only to 3D specimens (got "
                                     f"specimen.dimension = 2)")
        if not loading.fracture:
            for key in FRACTURE_KEYS:
                if key in keys:
                    raise InputError(f"{prefix}.{key} is a fracture limit: it applies only "
                                     "with loading.fracture = true (got false)")
    if "nonlocal" in data and not loading.fracture:
        raise InputError("[nonlocal] decides which beams break: it applies only with "
                         "loading.fracture = true (got false)")
    if not output.strain_map_every:
        for key in STRAIN_MAP_KEYS:
            if key in output.model_fields_set:
                raise InputError(f"output.{key} applies only with output.strain_map_every "
                                 f"> 0 (got {output.strain_map_every})")
    if "strain_map_face" in output.model_fields_set and specimen.dimension == 2:
        raise InputError(f"output.strain_map_face applies only to 3D specimens (a 2D "
                         f"specimen's map is its plane; got {output.strain_map_face!r})")
    _check_notch_keys(specimen, loading)
    aggregates = data.get("aggregates")
    if isinstance(aggregates, dict) and "d_max" in aggregates:
        _check_d_max(tables["aggregates"])


def _check_notch_keys(specimen: SpecimenConfig, loading: LoadingConfig) -> None:
    """The notch keys of ``[loading]`` against the bending or Nooru-Mohamed specimen."""
    from mesolab.loading.geometry import bending_dimensions, nooru_mohamed_dimensions

    if loading.test not in ("three_point_bending", "nooru_mohamed"):
        return
    if "notches" in specimen.model_fields_set and "notch_depth" in loading.model_fields_set:
        # explicit notches replace the derived one, the only reader of notch_depth
        raise InputError(f"loading.notch_depth has no effect when specimen.notches is "
                         f"given (they replace the {loading.test} notch; got notch_depth "
                         f"{loading.notch_depth})")
    if loading.test == "three_point_bending":
        if loading.depth is None:
            return  # derive_specimen names the missing depth
        dims = bending_dimensions(loading)
        if dims["notch_depth"] >= dims["depth"]:
            raise InputError(f"loading.notch_depth must be < the beam depth "
                             f"loading.depth = {dims['depth']} m (got {dims['notch_depth']})")
        if dims["notch_width"] >= dims["length"]:
            raise InputError(f"loading.notch_width must be < the beam length span + 2 "
                             f"overhang = {dims['length']:.6g} m (got {dims['notch_width']})")
    else:
        dims = nooru_mohamed_dimensions(loading)
        if dims["notch_width"] >= dims["side"]:
            raise InputError(f"loading.notch_width must be < the side {dims['side']} m "
                             f"(got {dims['notch_width']})")


def _check_d_max(aggregates: AggregatesConfig) -> None:
    """A ``d_max`` above a sieve curve's top size would be cut to it silently
    (:func:`mesolab.specimen.grading.aggregate_diameters`)."""
    from mesolab.specimen.grading import make_grading

    if aggregates.d_max is None or aggregates.grading in ("fuller", "walraven"):
        return
    top = make_grading(aggregates.grading).d_max
    if aggregates.d_max > top:
        raise InputError(f"aggregates.d_max must be <= the top size {top} m of grading "
                         f"{aggregates.grading!r} (got {aggregates.d_max})")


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
    check_keys(data, tables)
    from mesolab.loading.geometry import derive_specimen

    tables["specimen"] = derive_specimen(tables["specimen"], tables["loading"])
    from mesolab.specimen.build import flaw_box, notch_box

    for index, notch in enumerate(tables["specimen"].notches):
        # off every face, deeper than the specimen, sticking out of it, or a 3D key in
        # 2D: refused with the scenario, before the output folder is touched
        notch_box(notch, index, tables["specimen"].size)
    for index, flaw in enumerate(tables["specimen"].flaws):
        flaw_box(flaw, index, tables["specimen"].size)
    return Scenario(**tables)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file."""
    return parse_scenario(read_toml(path))


def step_size(scenario: Scenario, eps_min: float) -> float:
    """Displacement per step: given, or from S_critical = g eps_min / t > 500 (Eq. 4.26)."""
    step = scenario.loading.step
    if step == "auto":
        # torsion: a rotation per step, t over the bar's half side
        return scenario.specimen.cell * eps_min / S_CRITICAL / _step_arm(scenario)
    return float(step)  # > 0: LoadingConfig checks it


def _step_arm(scenario: Scenario) -> float:
    """Boundary displacement per unit of ``step``: 1, and in torsion (a rotation) the
    half side at which the faces' mid-edges turn."""
    if scenario.loading.test == "torsion":
        return 0.5 * min(scenario.specimen.size[:2])
    return 1.0


def critical_steps(scenario: Scenario, eps_min: float, step: float) -> float:
    """S_critical = g eps_min / t of Eq. 4.26 for a run's increment.

    Parameters
    ----------
    scenario : Scenario
        Gives the cell g (m) and the test.
    eps_min : float
        The weakest phase's critical tensile strain (-), as :func:`step_size` takes it.
    step : float
        The increment per step: m, or rad for torsion, whose faces' mid-edges move
        ``step`` times half the smaller side a step.

    Returns
    -------
    float
        The steps the loaded boundary takes to stretch one cell by eps_min; 500 for the
        auto increment.
    """
    return scenario.specimen.cell * eps_min / (step * _step_arm(scenario))


def increment_warning(scenario: Scenario) -> str | None:
    """A one-line warning when ``loading.step`` breaks Eq. 4.26's S_critical > 500.

    The thesis found results independent of the increment only above 500 in tension
    and 500 nu in compression (Sect. 4.9.4); below it results may depend on the
    increment (in mesolab chiefly the stress calibration, whose elastic fit then falls
    inside the loading's transient: docs/verification.md, Sect. 5.4, "The thesis's own
    increment"). The step is allowed, for studies of exactly that, but not silently.
    None when the rule holds (always for ``step = "auto"``).
    """
    if scenario.loading.step == "auto":
        return None
    eps_min = min(material.eps_min for material in scenario.materials())
    steps = critical_steps(scenario, eps_min, float(scenario.loading.step))
    compression = scenario.loading.test == "compression"
    bound = S_CRITICAL_COMPRESSION if compression else S_CRITICAL
    if steps >= bound * (1.0 - 1e-9):  # a step given as exactly the bound's is not below it
        return None
    auto = float(scenario.loading.step) * steps / S_CRITICAL  # S_critical goes as 1/t
    rule = "500 nu (compression, nu <= 1/3: 167)" if compression else "500"
    return (f"loading.step = {scenario.loading.step:g} gives S_critical = g eps_min / t = "
            f"{steps:.3g} (cell {scenario.specimen.cell:g} m, weakest eps_min "
            f"{eps_min:g}), below Eq. 4.26's bound {rule}: the results may depend on the "
            f"increment ('auto' gives {auto:.3g})")
