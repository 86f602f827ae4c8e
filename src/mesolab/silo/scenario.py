"""Silo scenario files: the ``[silo]``, ``[automaton]`` and ``[run]`` tables (SI units).

Each table maps onto the keyword arguments of :func:`mesolab.silo.build_silo`,
:class:`mesolab.silo.VoidAutomaton` / :class:`mesolab.silo.LatticeGas` and the run loop.
The whole scenario is validated (and the geometry built) before anything is written.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from mesolab.config import Strict, check_tables, validate
from mesolab.errors import InputError
from mesolab.silo.geometry import PRESETS

Fraction = Field(default=None, ge=0.0, le=1.0)


class InsertTable(Strict):
    """One ``[[silo.inserts]]`` entry (see :mod:`mesolab.silo.inserts`)."""

    type: Literal["wedge", "internal_hopper", "tubes", "perforated_tube"]
    height: float | None = Field(default=None, gt=0)
    width: float | None = Field(default=None, gt=0)
    angle: float | None = Field(default=None, gt=0, lt=90)
    outlet: float | None = Field(default=None, gt=0)
    thickness: float | None = Field(default=None, gt=0)
    length: float | None = Field(default=None, gt=0)
    diameter: float | None = Field(default=None, gt=0)
    top: float | None = Field(default=None, gt=0)
    hole_size: float | None = Field(default=None, gt=0)
    hole_spacing: float | None = Field(default=None, gt=0)
    azimuth: float | None = None  # tubes, 3D: plane of the tubes, degrees from the x axis
    openings: Literal["rings", "holes"] | None = None  # perforated_tube, 3D
    holes_per_level: int | None = Field(default=None, ge=1)  # perforated_tube, "holes"


class SiloTable(Strict):
    """``[silo]``: geometry (Sect. A.3); ``setup`` picks the lattice-gas test cases."""

    dimension: Literal[2, 3] = 2
    grid: Literal["square", "hexagonal", "cubic"] | None = None
    cell: float = Field(default=0.001, gt=0)
    width: float | None = Field(default=None, gt=0)
    height: float | None = Field(default=None, gt=0)
    hopper_angle: float | None = Field(default=None, ge=0, lt=90)
    outlet: float | None = Field(default=None, gt=0)
    preset: Literal["mass_flow", "funnel_flow"] | None = None
    headroom: float | None = Field(default=None, ge=0)
    layers: int = Field(default=8, ge=1, le=1000)
    rough_wall_width: float = Field(default=0.0, ge=0)
    rough_wall_mobility: float = Field(default=1.0, ge=0, le=1)
    setup: Literal["silo", "sandpile", "channel"] = "silo"
    inserts: list[InsertTable] = Field(default_factory=list)

    @model_validator(mode="after")
    def _complete(self):
        if self.grid is None:
            self.grid = "square" if self.dimension == 2 else "cubic"
        if self.preset is not None:
            for key, value in PRESETS[self.preset].items():
                if getattr(self, key) is None:
                    setattr(self, key, value)
        if self.hopper_angle is None:
            self.hopper_angle = 0.0
        needed = ("width", "height") if self.setup != "silo" else ("width", "height", "outlet")
        for key in needed:
            if getattr(self, key) is None:
                raise ValueError(f"{key} is required (or give a preset)")
        return self

    def geometry(self) -> dict:
        """Keyword arguments of :func:`build_silo`."""
        return {"dimension": self.dimension, "grid": self.grid, "cell": self.cell,
                "width": self.width, "height": self.height, "hopper_angle": self.hopper_angle,
                "outlet": self.outlet, "headroom": self.headroom,
                "inserts": [i.model_dump(exclude_none=True) for i in self.inserts],
                "rough_wall_width": self.rough_wall_width,
                "rough_wall_mobility": self.rough_wall_mobility}


VOID_KEYS = ("rule", "probabilities", "disturbed", "outflow_interval", "dilatancy")
GAS_KEYS = ("p", "q", "b", "k", "g", "h", "wall_model", "settle_steps", "fill_density",
            "feed_rate")

#: lattice-gas keys that only some set-ups read (:func:`mesolab.silo.gas_runner.prepare_gas`):
#: the channel starts periodic and unsettled, the sandpile starts empty and is fed
GAS_SETUP_KEYS = {"settle_steps": ("silo", "sandpile"), "fill_density": ("silo", "channel"),
                  "feed_rate": ("sandpile",)}

#: ``[silo]`` keys the lattice gas does not read, with the reason: it has no tracer
#: layers, and its wall roughness is the automaton's ``b`` (Sect. A.4), not the void
#: automaton's mobility ramp (Fig. A.16)
GAS_IGNORED_SILO_KEYS = {"layers": "it draws density, not tracer layers",
                         "rough_wall_width": "its wall roughness is automaton.b",
                         "rough_wall_mobility": "its wall roughness is automaton.b"}

#: ``[silo]`` keys of the silo geometry that the sandpile and channel set-ups (a flat
#: box of ``width`` x ``height`` with no outlet) do not read; ``preset`` is not one of
#: them: it gives the box its width and height
BOX_IGNORED_SILO_KEYS = ("outlet", "hopper_angle", "headroom")


class AutomatonTable(Strict):
    """``[automaton]``: the void automaton (Sect. A.2) or the lattice gas (Sect. A.4)."""

    model: Literal["voids", "lattice_gas"] = "voids"
    seed: int = Field(default=1, ge=0, lt=2**63)
    # void automaton
    rule: Literal["A", "B", "C", "D", "H"] | None = None
    probabilities: list[float] | list[list[float]] | None = None
    disturbed: bool | None = None
    outflow_interval: int | None = Field(default=None, ge=1)
    dilatancy: int | None = Field(default=None, ge=0)
    # lattice gas (defaults of Fig. A.27)
    p: float | None = Fraction
    q: float | None = Fraction
    b: float | None = Fraction
    k: float | None = Fraction
    g: float | None = Fraction
    h: float | None = Fraction
    wall_model: Literal["stop", "random"] | None = None
    settle_steps: int | None = Field(default=None, ge=0)
    fill_density: float | None = Field(default=None, gt=0, le=1)
    feed_rate: float | None = Field(default=None, gt=0)

    @model_validator(mode="after")
    def _keys_of_model(self):
        other = GAS_KEYS if self.model == "voids" else VOID_KEYS
        for key in other:
            if getattr(self, key) is not None:
                raise ValueError(f"{key} does not apply to model {self.model!r}")
        return self

    def void_arguments(self) -> dict:
        """Keyword arguments of :class:`VoidAutomaton` (besides the silo)."""
        return {"rule": self.rule, "probabilities": self.probabilities, "seed": self.seed,
                "disturbed": bool(self.disturbed), "outflow_interval": self.outflow_interval or 1,
                "dilatancy": self.dilatancy or 0}

    def gas_arguments(self) -> dict:
        """Keyword arguments of :class:`LatticeGas` (besides the geometry)."""
        chosen = {key: getattr(self, key) for key in ("p", "q", "b", "k", "g", "h", "wall_model")}
        return {"seed": self.seed, **{k: v for k, v in chosen.items() if v is not None}}


class RunTable(Strict):
    """``[run]``: how long, and what is recorded."""

    steps: int | None = Field(default=None, ge=1)
    until_empty: bool = False
    max_steps: int = Field(default=2_000_000, ge=1)
    snapshots: list[int] = Field(default_factory=list)
    frames: int = Field(default=40, ge=0, le=1000)
    record_every: int | None = Field(default=None, ge=1)
    measure_at: float = Field(default=1.0 / 3.0, gt=0, lt=1)
    #: wall seconds between checkpoints (``--resume``); Ctrl-C/SIGTERM always writes one
    checkpoint_seconds: float = Field(default=60.0, gt=0)

    @model_validator(mode="after")
    def _length(self):
        if self.steps is None and not self.until_empty:
            raise ValueError("give steps or until_empty = true")
        if self.steps is not None and self.until_empty:
            raise ValueError("give either steps or until_empty = true, not both")
        if any(s < 0 for s in self.snapshots):
            raise ValueError(f"snapshots must be steps >= 0 (got {self.snapshots})")
        return self


class Scenario(Strict):
    """A whole silo scenario file."""

    silo: SiloTable
    automaton: AutomatonTable
    run: RunTable


def load(data: dict) -> Scenario:
    """Validate a parsed scenario table by table; one-line :class:`InputError` if bad."""
    tables = ("silo", "automaton", "run")
    check_tables(data, tables, required=tables)
    silo = validate(SiloTable, data["silo"], prefix="silo")
    automaton = validate(AutomatonTable, data["automaton"], prefix="automaton")
    run = validate(RunTable, data["run"], prefix="run")
    if automaton.model == "voids" and silo.setup != "silo":
        raise InputError(f"silo.setup {silo.setup!r} needs automaton.model = 'lattice_gas' "
                         "(got 'voids')")
    _check_keys_are_read(data, silo, automaton, run)
    if automaton.model == "lattice_gas":
        if silo.dimension != 2:
            raise InputError(f"silo.dimension must be 2 for the lattice gas (got {silo.dimension})")
        if silo.grid != "hexagonal":
            raise InputError(f"silo.grid must be 'hexagonal' for the lattice gas (got {silo.grid!r})")
        if silo.inserts:
            raise InputError("silo.inserts are available with model = 'voids' only")
    return Scenario(silo=silo, automaton=automaton, run=run)


def _check_keys_are_read(data: dict, silo: SiloTable, automaton: AutomatonTable,
                         run: RunTable) -> None:
    """Refuse keys that the chosen model, set-up or run length would silently ignore.

    The checks use the keys written in the file (``data``), not the validated tables,
    because presets and defaults fill values the user never gave.
    """
    given_silo = set(data["silo"] or {})
    given_automaton = set(data["automaton"] or {})
    given_run = set(data["run"] or {})
    if automaton.model == "lattice_gas":
        for key, reason in GAS_IGNORED_SILO_KEYS.items():
            if key in given_silo:
                raise InputError(f"silo.{key} does not apply to model 'lattice_gas' "
                                 f"({reason})")
        for key, setups in GAS_SETUP_KEYS.items():
            if key in given_automaton and silo.setup not in setups:
                raise InputError(f"automaton.{key} does not apply to silo.setup "
                                 f"{silo.setup!r} (only {' or '.join(map(repr, setups))})")
        if "measure_at" in given_run:
            raise InputError("run.measure_at does not apply to model 'lattice_gas' (the "
                             "flow type is measured by the void automaton only)")
    if silo.setup != "silo":
        for key in BOX_IGNORED_SILO_KEYS:
            if key in given_silo:
                raise InputError(f"silo.{key} does not apply to silo.setup {silo.setup!r} "
                                 "(a flat box of width x height without outlet)")
        if run.until_empty:
            # nothing leaves a closed box or a periodic channel: it would run max_steps
            raise InputError(f"run.until_empty does not apply to silo.setup {silo.setup!r} "
                             "(nothing leaves it; give run.steps)")
    if "max_steps" in given_run and not run.until_empty:
        raise InputError(f"run.max_steps applies only with until_empty = true (got steps = "
                         f"{run.steps} and max_steps = {run.max_steps})")
    last = run.steps if run.steps is not None else run.max_steps
    late = [step for step in run.snapshots if step > last]
    if late:
        raise InputError(f"run.snapshots must be steps <= {last}, the last step of the run "
                         f"(got {late[0]})")
