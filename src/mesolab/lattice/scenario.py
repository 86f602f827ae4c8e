"""The lattice scenario file: ``[specimen]``, ``[material]``, ``[loading]``, ``[output]``.

Each table maps one-to-one onto a pydantic model; see ``examples/*.toml``. SI units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field

from mesolab.config import Strict, read_toml, validate
from mesolab.errors import InputError
from mesolab.lattice.material import Material
from mesolab.specimen.build import SpecimenConfig

#: S_critical of Eq. 4.26: steps needed to take a beam from rest to eps_min.
S_CRITICAL = 500


class LoadingConfig(Strict):
    """The ``[loading]`` table: test, edges, increment and stop rules (Ch. 5)."""

    test: Literal["tension", "compression", "shear", "torsion"] = "tension"
    edges: Literal["smooth", "rough"] = "smooth"
    axis: Literal["x", "y", "z"] | None = None  # default: y in 2D, z in 3D
    step: float | Literal["auto"] = "auto"  # m per step (rad per step for torsion)
    max_strain: float = Field(0.001, gt=0)
    stop_at_fraction_of_peak: float = Field(0.2, gt=0, lt=1)
    max_steps: int = Field(200_000, ge=1)
    fracture: bool = True

    def resolved_axis(self, dimension: int) -> str:
        return self.axis or ("y" if dimension == 2 else "z")


class OutputConfig(Strict):
    """The ``[output]`` table: how often to record."""

    every: int = Field(50, ge=1)  # steps between curve rows
    vtk_every: int = Field(5000, ge=0)  # steps between VTK snapshots (0: first and last)
    checkpoint_seconds: float = Field(30.0, gt=0)  # wall time between checkpoints


class Scenario(Strict):
    """A whole lattice scenario."""

    specimen: SpecimenConfig = Field(default_factory=SpecimenConfig)
    material: Material = Field(default_factory=Material)
    loading: LoadingConfig = Field(default_factory=LoadingConfig)
    output: OutputConfig = Field(default_factory=OutputConfig)


TABLES = {"specimen": SpecimenConfig, "material": Material, "loading": LoadingConfig,
          "output": OutputConfig}


def parse_scenario(data: dict) -> Scenario:
    """Validate a parsed scenario table by table, with one-line errors."""
    unknown = sorted(set(data) - set(TABLES))
    if unknown:
        raise InputError(f"{unknown[0]} is not a known table (expected one of "
                         f"{', '.join(TABLES)})")
    tables = {name: validate(model, data.get(name, {}), prefix=name)
              for name, model in TABLES.items()}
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
    if not step > 0:
        raise InputError(f"loading.step must be > 0 or 'auto' (got {step})")
    return float(step)
