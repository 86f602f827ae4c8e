"""Building a lattice specimen from its description (Sect. 4.5).

:class:`SpecimenConfig` is the ``[specimen]`` table of a scenario file;
:func:`build_specimen` turns it into node positions and beams.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from mesolab.config import Strict
from mesolab.errors import InputError
from mesolab.memory import too_large
from mesolab.specimen.beams import delaunay_beams, proximity_beams
from mesolab.specimen.grid import random_points
from mesolab.specimen.shapes import drop_orphan_nodes, remove_beams_in_boxes

#: Delaunay edges longer than this many cells are dropped (slivers on flat faces).
DELAUNAY_MAX_LENGTH = 3.0

#: Bytes a running lattice takes per node at the least (float32 state): 2D 3.0 beams
#: a node at 131 bytes a beam, 3D 10.8 beams at 831 bytes (docs/lattice.md, measured
#: 2026-12-14). A specimen whose nodes need more than the machine's memory even at
#: these figures is refused before anything is built; a low bound, so that no run
#: that could fit is refused.
LEAST_BYTES_PER_NODE = {2: 3.0 * 131.0, 3: 10.8 * 831.0}


class Notch(Strict):
    """A rectangular notch cut from a face of the specimen.

    The anchor (x, y[, z]) lies on a face; the notch goes ``depth`` m into the specimen
    perpendicular to that face and is ``width`` m wide, centred on the anchor, along
    ``width_axis`` (default: 2D the other in-plane axis; 3D z for notches on x or y
    faces and x for notches on z faces). In 3D it runs through the whole specimen along
    the remaining axis unless ``length`` (m, centred on the anchor, inside the
    specimen) is given. ``z`` and ``length`` are 3D keys: given in 2D they raise
    :class:`~mesolab.errors.InputError` when the specimen is built.
    """

    x: float = 0.0
    y: float = 0.0
    z: float | None = None
    width: float = Field(gt=0)
    depth: float = Field(gt=0)
    length: float | None = Field(None, gt=0)
    width_axis: Literal["x", "y", "z"] | None = None


class Flaw(Strict):
    """An interior imperfection: an axis-aligned box inside the specimen whose crossing
    beams are removed, by the notch's rule (Sect. 4.9.3's "small imperfection in the
    middle"). ``centre`` and ``size`` (m) have one entry per dimension; the box must lie
    inside the specimen (a cut from a face is a :class:`Notch`)."""

    centre: list[float] = Field(min_length=2, max_length=3)
    size: list[float] = Field(min_length=2, max_length=3)


class Rotation(Strict):
    """Rotation of the generated specimen and its loading frame (objectivity checks)."""

    axis: list[float] = Field(default_factory=lambda: [0.0, 0.0, 1.0], min_length=3,
                              max_length=3)
    angle: float = 0.0  # degrees


DEFAULT_SIDE = 0.1  # m: the default specimen is a 10 cm square (2D) or cube (3D)


class SpecimenConfig(Strict):
    """The ``[specimen]`` table: geometry and mesh of the lattice (Table 4.5)."""

    dimension: Literal[2, 3] = 2
    # m; left out: DEFAULT_SIDE on each of `dimension` sides (filled in by _consistent)
    size: list[float] | None = Field(None, min_length=2, max_length=3)
    cell: float = Field(0.001, gt=0)
    irregularity: float = Field(0.6, ge=0, le=2)
    mesh: Literal["delaunay", "grid"] = "delaunay"
    r_max: float = Field(1.9, gt=1.0, le=4.0)
    min_angle: float = Field(20.0, ge=0, lt=90)
    notches: list[Notch] = Field(default_factory=list)
    flaws: list[Flaw] = Field(default_factory=list)
    seed: int = Field(1, ge=0)
    rotation: Rotation | None = None
    precision: Literal["float64", "float32"] = "float64"

    @model_validator(mode="after")
    def _consistent(self) -> SpecimenConfig:
        if self.size is None:
            # the default box follows the dimension: a fixed [0.1, 0.1] made every 3D
            # scenario without a size fail on a size the user never gave. Set past
            # validation so that the size stays out of model_fields_set: bending and
            # Nooru-Mohamed derive it and check only one the user gave.
            object.__setattr__(self, "size", [DEFAULT_SIDE] * self.dimension)
        if len(self.size) != self.dimension:
            raise ValueError(f"size must have {self.dimension} entries for dimension "
                             f"{self.dimension} (got {self.size})")
        if any(v <= 0 for v in self.size):
            raise ValueError(f"size must be > 0 m in every direction (got {self.size})")
        if min(self.size) < 2 * self.cell:
            raise ValueError(f"cell must be at most half the smallest side, "
                             f"{min(self.size)} m (got {self.cell})")
        nodes = math.prod(side / self.cell for side in self.size)
        reason = too_large(nodes, LEAST_BYTES_PER_NODE[self.dimension], "nodes")
        if reason:
            raise ValueError(f"cell gives {reason} (got {self.cell})")
        return self


@dataclass
class Specimen:
    """Nodes and beams of a lattice specimen in its own frame (box ``[0, size]``)."""

    position: np.ndarray  # (N, dim), m
    beams: np.ndarray  # (B, 2) int32
    size: tuple
    cell: float
    phase: np.ndarray | None = None
    aggregates: object | None = None  # mesolab.specimen.aggregates.Aggregates

    @property
    def dimension(self) -> int:
        return self.position.shape[1]


def notch_box(notch: Notch, index: int, size) -> tuple[np.ndarray, np.ndarray]:
    """The notch as an axis-aligned box (lower, upper corners), m."""
    dimension = len(size)
    size = np.asarray(size, float)
    anchor = np.array([notch.x, notch.y] + ([notch.z if notch.z is not None else 0.0]
                                            if dimension == 3 else []))
    key = f"specimen.notches[{index}]"
    if dimension == 2:
        # a 2D notch runs through the (virtual) thickness: these keys would do nothing
        extra = [name for name in ("z", "length") if getattr(notch, name) is not None]
        if extra:
            raise InputError(f"{key}: {' and '.join(extra)} apply to 3D specimens only "
                             f"(got {', '.join(f'{n} = {getattr(notch, n)}' for n in extra)} "
                             f"for a 2D specimen)")
    scale = 1e-9 * float(size.max())
    on_face = [(k, side) for k in range(dimension) for side in (0, 1)
               if abs(anchor[k] - side * size[k]) <= scale]
    if not on_face or np.any(anchor < -scale) or np.any(anchor > size + scale):
        raise InputError(f"{key} anchor {anchor.tolist()} must lie on a face of the "
                         f"specimen of size {size.tolist()} m")
    normal, side = on_face[0]
    lower = np.zeros(dimension)
    upper = size.copy()
    if side == 0:
        lower[normal], upper[normal] = -scale, notch.depth
    else:
        lower[normal], upper[normal] = size[normal] - notch.depth, size[normal] + scale
    if notch.depth >= size[normal]:
        raise InputError(f"{key}.depth must be < the specimen side {size[normal]} m "
                         f"(got {notch.depth})")
    names = "xyz"
    if notch.width_axis is not None:
        across = names.index(notch.width_axis)
    elif dimension == 2:
        across = 1 - normal
    else:
        across = 0 if normal == 2 else 2
    if across == normal or across >= dimension:
        raise InputError(f"{key}.width_axis must differ from the face normal "
                         f"{names[normal]} (got {notch.width_axis!r})")
    lower[across] = anchor[across] - notch.width / 2
    upper[across] = anchor[across] + notch.width / 2
    if lower[across] < -scale or upper[across] > size[across] + scale:
        raise InputError(f"{key} of width {notch.width} m at {anchor[across]} m sticks out "
                         f"of the specimen along {names[across]}")
    if dimension == 3 and notch.length is not None:
        third = 3 - normal - across
        lower[third] = anchor[third] - notch.length / 2
        upper[third] = anchor[third] + notch.length / 2
        if lower[third] < -scale or upper[third] > size[third] + scale:
            # clipped silently, the notch would be shorter than asked
            raise InputError(f"{key} of length {notch.length} m at {anchor[third]} m "
                             f"sticks out of the specimen along {names[third]} "
                             f"(side {size[third]} m)")
    return lower, upper


def flaw_box(flaw: Flaw, index: int, size) -> tuple[np.ndarray, np.ndarray]:
    """The flaw as an axis-aligned box (lower, upper corners), m; refused with a one-line
    :class:`~mesolab.errors.InputError` unless it has the specimen's dimension, positive
    sides and lies inside the specimen."""
    size = np.asarray(size, float)
    dimension = len(size)
    key = f"specimen.flaws[{index}]"
    for name in ("centre", "size"):
        value = getattr(flaw, name)
        if len(value) != dimension:
            raise InputError(f"{key}.{name} must have {dimension} entries for a "
                             f"{dimension}D specimen (got {value})")
    sides = np.asarray(flaw.size, float)
    if np.any(sides <= 0):
        raise InputError(f"{key}.size must be > 0 m along every axis (got {flaw.size})")
    centre = np.asarray(flaw.centre, float)
    lower, upper = centre - sides / 2, centre + sides / 2
    scale = 1e-9 * float(size.max())
    if np.any(lower < -scale) or np.any(upper > size + scale):
        raise InputError(f"{key} (centre {flaw.centre}, size {flaw.size} m) must lie inside "
                         f"the specimen of size {size.tolist()} m; a cut from a face is a "
                         "notch (specimen.notches)")
    return lower, upper


def build_specimen(config: SpecimenConfig) -> Specimen:
    """Random lattice of the configured box with its notches and flaws cut (Sect. 4.5.1)."""
    rng = np.random.default_rng(config.seed)
    g = config.cell
    points = random_points(config.size, g, config.irregularity, rng)
    if config.mesh == "delaunay":
        beams = delaunay_beams(points, DELAUNAY_MAX_LENGTH * g)
    else:
        beams = proximity_beams(points, config.r_max * g, config.min_angle)
    boxes = [notch_box(n, i, config.size) for i, n in enumerate(config.notches)]
    boxes += [flaw_box(f, i, config.size) for i, f in enumerate(config.flaws)]
    if boxes:
        beams = remove_beams_in_boxes(points, beams, boxes)
    points, beams, _ = drop_orphan_nodes(points, beams)
    return Specimen(position=points, beams=beams, size=tuple(config.size), cell=g)
