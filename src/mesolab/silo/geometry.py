"""Silo geometry on a grid of cells: bin, hopper, outlet, inserts, rough-wall zone.

Thesis Appendix A, Sect. A.3 (Fig. A.3 laboratory silos, Figs. A.21-A.23 inserts,
Fig. A.16 rough walls). A silo is a boolean mask of *interior* cells on a padded grid:

* 2D arrays are indexed ``[row, column]``, 3D arrays ``[z, y, x]``; axis 0 points up and
  row 0 of the interior is the silo bottom. Two solid cells pad every side so that the
  automata never look outside the array.
* Square cells have side ``cell``; hexagonal cells (2D) have centre spacing ``cell`` in a
  row and rows ``cell * sqrt(3) / 2`` apart, odd rows shifted by half a cell to the right;
  cubic cells (3D) have edge ``cell``.
* Coordinates are metres, x measured from the silo axis, height from the silo bottom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from mesolab.errors import InputError

PAD = 2  # solid cells around the grid; even, so hexagonal row parity survives padding

#: Sect. A.3: the two perspex laboratory silos (0.07 m deep; 2D sections used here).
#: The thesis gives no outlet width; 10 mm (20 grain diameters of the 0.5 mm sand) is
#: our choice and can be overridden.
PRESETS = {
    "mass_flow": {"width": 0.09, "height": 0.28, "hopper_angle": 70.0, "outlet": 0.01},
    "funnel_flow": {"width": 0.15, "height": 0.17, "hopper_angle": 30.0, "outlet": 0.01},
}


@dataclass
class SiloGrid:
    """A silo discretised into cells.

    Attributes
    ----------
    interior : ndarray of bool, shape (rows, columns) or (nz, ny, nx)
        Cells that may hold material (padded grid, axis 0 up).
    fill : ndarray of bool
        Cells filled at the start (interior below the fill height).
    outlet : ndarray of int64
        Flat indices of the outlet cells (bottom interior row above the opening).
    mobility : ndarray of float64
        Probability that a particle in the cell accepts a move (1 except in a rough-wall
        zone, Fig. A.16).
    cell : float
        Cell size, m.
    grid : str
        ``"square"``, ``"hexagonal"`` or ``"cubic"``.
    origin : tuple of float
        Coordinates (m) of the centre of array element 0 along each axis, in array axis
        order (height first).
    """

    interior: np.ndarray
    fill: np.ndarray
    outlet: np.ndarray
    mobility: np.ndarray
    cell: float
    grid: str
    origin: tuple
    width: float
    height: float
    hopper_angle: float
    outlet_width: float
    spacing: tuple = field(default=())

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return self.interior.ndim

    def coordinates(self) -> tuple[np.ndarray, ...]:
        """Cell-centre coordinates (m), one array per axis (height first), grid shaped."""
        return _centres(self.interior.shape, self.cell, self.grid, self.origin)

    def region_masks(self) -> dict[str, np.ndarray]:
        """Regions used to classify the flow (Sect. A.3): core, wall, hopper wall.

        ``core`` is the interior within a sixth of the bin width of the axis, ``wall``
        the interior within a sixth of the bin width of a bin or hopper wall, and
        ``hopper_wall`` the part of ``wall`` in the hopper. Only initially filled cells
        count.
        """
        coords = self.coordinates()
        height = coords[0]
        horizontal = np.max(np.abs(np.stack(coords[1:])), axis=0)
        limit = self.width / 6.0
        distance = wall_distance(self)
        core = self.fill & (horizontal < limit)
        wall = self.fill & (distance < limit) & (horizontal >= limit)
        hopper_top = hopper_height(self.width, self.outlet_width, self.hopper_angle)
        return {"core": core, "wall": wall, "hopper_wall": wall & (height < hopper_top)}


def hopper_height(width: float, outlet: float, angle: float) -> float:
    """Height (m) of the hopper: bin half-width minus outlet half-width times tan(angle)."""
    if angle <= 0:
        return 0.0
    return 0.5 * (width - outlet) * math.tan(math.radians(angle))


def _spacing(cell: float, grid: str) -> float:
    return cell * math.sqrt(3.0) / 2.0 if grid == "hexagonal" else cell


def _centres(shape, cell, grid, origin):
    if len(shape) == 2:
        rows, columns = np.indices(shape, dtype=np.float64)
        y = origin[0] + rows * _spacing(cell, grid)
        shift = 0.5 * (rows.astype(np.int64) % 2) if grid == "hexagonal" else 0.0
        x = origin[1] + (columns + shift) * cell
        return y, x
    z, y, x = np.indices(shape, dtype=np.float64)
    return origin[0] + z * cell, origin[1] + y * cell, origin[2] + x * cell


def build_silo(*, dimension: int = 2, grid: str | None = None, cell: float = 0.001,
               width: float, height: float, hopper_angle: float = 0.0, outlet: float,
               headroom: float | None = None, inserts: list | None = None,
               rough_wall_width: float = 0.0, rough_wall_mobility: float = 1.0) -> SiloGrid:
    """Build a 2D or 3D silo: a bin of ``width`` over a hopper converging to ``outlet``.

    Parameters
    ----------
    dimension : {2, 3}
        3D silos have a square cross-section ``width`` x ``width`` and a square outlet.
    grid : {"square", "hexagonal", "cubic"}, optional
        Cell type; hexagonal is 2D only, cubic 3D only; default square (2D), cubic (3D).
    cell : float
        Cell size, m (Sect. A.3 uses 1 mm and 0.5 mm).
    width, height : float
        Bin width and fill height (from the silo bottom), m.
    hopper_angle : float
        Hopper wall inclination from the horizontal, degrees; 0 is a flat bottom.
    outlet : float
        Outlet width, m; at least one cell.
    headroom : float, optional
        Empty space above the fill, m (room for dilatancy); default 10 % of ``height``.
    inserts : list of dict, optional
        Insert specifications, see :func:`apply_inserts`.
    rough_wall_width, rough_wall_mobility : float
        Rough-wall zone (Fig. A.16): within ``rough_wall_width`` (m) of a wall the
        probability of accepting a move falls off as a cosine from 1 to
        ``rough_wall_mobility`` at the wall.
    """
    if dimension not in (2, 3):
        raise InputError(f"silo.dimension must be 2 or 3 (got {dimension!r})")
    allowed = ("square", "hexagonal") if dimension == 2 else ("cubic",)
    grid = grid or allowed[0]
    if grid not in allowed:
        raise InputError(f"silo.grid must be one of {allowed} for dimension {dimension} "
                         f"(got {grid!r})")
    for name, value in (("cell", cell), ("width", width), ("height", height),
                        ("outlet", outlet)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(f"silo.{name} must be > 0 m (got {value!r})")
    if not 0 <= hopper_angle < 90:
        raise InputError(f"silo.hopper_angle must be in [0, 90) degrees (got {hopper_angle!r})")
    if outlet < cell:
        raise InputError(f"silo.outlet must be at least one cell ({cell} m) (got {outlet!r})")
    if outlet > width:
        raise InputError(f"silo.outlet must not exceed silo.width ({width} m) (got {outlet!r})")
    headroom = 0.1 * height if headroom is None else headroom
    if headroom < 0:
        raise InputError(f"silo.headroom must be >= 0 m (got {headroom!r})")
    spacing = _spacing(cell, grid)
    columns = int(round(width / cell))
    rows = int(math.ceil((height + headroom) / spacing)) + 1
    if columns < 3 or rows < 3:
        raise InputError(f"silo.cell must be small enough for 3 cells across (got {cell!r})")
    if rows * columns ** (dimension - 1) > 5e8:
        raise InputError(f"silo.cell gives too many cells ({rows * columns ** (dimension - 1):.3g})")
    # array element 0 sits PAD cells below and beside the first interior cell, whose
    # centre is at height spacing/2 and half a column inside the left wall
    side = (0.5 - PAD - columns / 2.0) * cell
    if dimension == 2:
        shape = (rows + 2 * PAD, columns + 2 * PAD)
        origin = ((0.5 - PAD) * spacing, side)
    else:
        shape = (rows + 2 * PAD, columns + 2 * PAD, columns + 2 * PAD)
        origin = ((0.5 - PAD) * cell, side, side)
    coords = _centres(shape, cell, grid, origin)
    y = coords[0]
    horizontal = np.max(np.abs(np.stack(coords[1:])), axis=0)
    if hopper_angle > 0:
        half = np.minimum(width / 2.0, outlet / 2.0 + y / math.tan(math.radians(hopper_angle)))
    else:
        half = np.full(shape, width / 2.0)
    tolerance = 1e-9 * cell
    interior = (horizontal < half - tolerance) & (y > 0) & (y < rows * spacing)
    interior[:PAD] = False
    interior[-PAD:] = False
    if dimension == 2:
        interior[:, :PAD] = False
        interior[:, -PAD:] = False
    else:
        interior[:, :PAD] = False
        interior[:, -PAD:] = False
        interior[:, :, :PAD] = False
        interior[:, :, -PAD:] = False
    bottom = np.zeros(shape, bool)
    bottom[PAD] = True
    outlet_mask = bottom & interior & (horizontal < outlet / 2.0 - tolerance + 0.5 * cell)
    # at least the central cell(s): keep the outlet symmetric and non-empty
    if not outlet_mask.any():
        raise InputError(f"silo.outlet is narrower than one cell (got {outlet!r})")
    silo = SiloGrid(interior=interior, fill=np.zeros(shape, bool), outlet=np.empty(0, np.int64),
                    mobility=np.ones(shape), cell=float(cell), grid=grid, origin=origin,
                    width=float(width), height=float(height), hopper_angle=float(hopper_angle),
                    outlet_width=float(outlet), spacing=(spacing,) + (cell,) * (dimension - 1))
    if inserts:
        from mesolab.silo.inserts import apply_inserts

        apply_inserts(silo, inserts)
    silo.outlet = np.flatnonzero(outlet_mask & silo.interior).astype(np.int64)
    if silo.outlet.size == 0:
        raise InputError("silo.inserts cover the whole outlet")
    silo.fill = silo.interior & (y < height)
    if rough_wall_width < 0 or not 0 <= rough_wall_mobility <= 1:
        raise InputError("silo.rough_wall_width must be >= 0 m and silo.rough_wall_mobility in "
                         f"[0, 1] (got {rough_wall_width!r}, {rough_wall_mobility!r})")
    if rough_wall_width > 0 and rough_wall_mobility < 1:
        distance = wall_distance(silo)
        ramp = 0.5 * (1.0 - np.cos(np.pi * np.clip(distance / rough_wall_width, 0.0, 1.0)))
        silo.mobility = np.where(silo.interior,
                                 rough_wall_mobility + (1.0 - rough_wall_mobility) * ramp, 1.0)
    return silo


def wall_distance(silo: SiloGrid) -> np.ndarray:
    """Distance (m) of each cell centre to the nearest solid cell centre, open at the top.

    Half a cell is subtracted so that a cell touching a wall has distance cell/2.
    """
    open_top = silo.interior.copy()
    # the ceiling padding is not a wall: extend the interior upwards before measuring
    top = np.flatnonzero(open_top.reshape(open_top.shape[0], -1).any(axis=1)).max()
    open_top[top + 1:] = open_top[top]
    distance = ndimage.distance_transform_edt(open_top, sampling=silo.spacing)
    return np.maximum(distance - 0.5 * silo.cell, 0.0) * silo.interior
