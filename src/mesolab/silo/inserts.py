"""Silo inserts (thesis Sect. A.3, Figs. A.21-A.23) drawn into a :class:`SiloGrid`.

Each insert is a dict with a ``type`` key and lengths in metres, angles in degrees from
the horizontal. For the wedge and the internal hopper the horizontal distance is ``|x|``
in 2D and ``max(|x|, |y|)`` in 3D (the 3D silo is square, so a wedge becomes a pyramid
and an internal hopper a pyramidal funnel); the tubes are round in 3D (pipes):

``wedge``
    A symmetric roof (apex up) whose base of ``width`` lies at ``height``; sides at
    ``angle``. Sect. A.3: near the bin-hopper transition it turns funnel flow into mass
    flow (Fig. A.21).
``internal_hopper``
    Cone-in-cone (Fig. A.22): thin walls (``thickness``) from an opening of ``outlet``
    (default: the silo outlet) at ``height`` rising at ``angle`` to a top ``width``.
``tubes``
    Two inclined discharging tubes (Fig. A.23a): straight from the centre of the outlet
    up and outwards at ``angle``, ``length`` long (centre line), inner ``diameter``,
    walls ``thickness``; the upper ends are open. In 2D they are strips; in 3D round
    tubes (cylinders) whose centre lines lie in the vertical plane at ``azimuth``
    degrees from the x axis (default 0: the x-z plane; 90: the y-z plane), one on each
    side of the axis. Material can leave only through the tubes: the outlet floor
    outside them is closed (3D; in 2D the walls already cover it), the material beside
    and between the tubes below their mouths is stored but never reached by a void.
``perforated_tube``
    A vertical emptying tube on the axis (Fig. A.23b): inner ``diameter``, walls
    ``thickness`` from the bottom to ``top`` (default: the fill height), with openings of
    ``hole_size`` (height) every ``hole_spacing``, the first one spacing above the
    bottom. In 3D the tube is round and ``openings`` chooses the openings: ``"rings"``
    (default; full horizontal slots, so every vertical section through the axis is the
    2D tube) or ``"holes"`` (``holes_per_level`` windows per level, default 4, the
    first facing +x, so the x-z section still shows the 2D openings; a window takes the
    wall cells whose centres lie within ``hole_size / 2`` of its centre line, edges
    included). The 3D wall is at least 2 cells thick, and the outlet floor outside the
    tube is closed (a round tube of the outlet's width leaves the square outlet's
    corners outside it).

Walls must be watertight for the migration rules: rule B moves a void one cell up and
up to two across, and :mod:`mesolab.silo.voids` lets a move pass only if one of its two
L-shaped paths is free of solid cells. Along either path (void, path cells, source)
consecutive cells are at most 1 cell apart in 2D and sqrt(2) cells in 3D (a diagonal
step), and the distance to a tube axis changes by at most as much, so a wall band of
radial thickness t >= sqrt(2) cells (1 in 2D) always holds a cell of each path. Hence
the 2-cell minimum of the tube walls in 3D; the 2D perforated tube keeps its 1-cell
minimum.
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.errors import InputError

#: the keys each insert type reads (besides ``type``); any other key would be ignored
INSERT_KEYS = {
    "wedge": ("height", "width", "angle"),
    "internal_hopper": ("height", "angle", "outlet", "width", "thickness"),
    "tubes": ("angle", "length", "diameter", "thickness", "azimuth"),
    "perforated_tube": ("diameter", "thickness", "top", "hole_size", "hole_spacing",
                        "openings", "holes_per_level"),
}


def _check_keys(spec: dict, dimension: int) -> None:
    """Refuse keys that this insert type (or a 2D silo) would silently ignore."""
    kind = spec.get("type")
    if kind not in INSERT_KEYS:
        raise InputError("silo.inserts.type must be one of 'wedge', 'internal_hopper', "
                         f"'tubes', 'perforated_tube' (got {kind!r})")
    for key in spec:
        if key != "type" and key not in INSERT_KEYS[kind]:
            raise InputError(f"silo.inserts.{key} does not apply to a {kind} (it reads "
                             f"{', '.join(INSERT_KEYS[kind])})")
    if dimension == 2:
        # in 2D the perforated tube is two walls with slots: there are no windows to count
        for key in ("openings", "holes_per_level"):
            if key in spec:
                raise InputError(f"silo.inserts.{key} is for 3D silos only (got "
                                 f"{spec[key]!r} in 2D)")
    elif "holes_per_level" in spec and spec.get("openings", "rings") != "holes":
        raise InputError("silo.inserts.holes_per_level needs openings = 'holes' (got "
                         f"openings = {spec.get('openings', 'rings')!r})")


def _positive(spec: dict, key: str, default=None) -> float:
    value = spec.get(key, default)
    if value is None or not (isinstance(value, (int, float)) and value > 0):
        raise InputError(f"silo.inserts.{key} must be > 0 for a {spec['type']} (got {value!r})")
    return float(value)


def _angle(spec: dict, key: str = "angle") -> float:
    value = spec.get(key)
    if value is None or not 0 < value < 90:
        raise InputError(f"silo.inserts.{key} must be in (0, 90) degrees for a "
                         f"{spec['type']} (got {value!r})")
    return math.radians(value)


def apply_inserts(silo, inserts: list[dict]) -> None:
    """Draw ``inserts`` into ``silo.interior`` in place (solid where the insert is).

    Parameters
    ----------
    silo : SiloGrid
        The silo; only ``interior`` changes (the caller then derives the outlet and
        fill from it).
    inserts : list of dict
        Insert specifications (module docstring): lengths in m, angles in degrees.

    Raises
    ------
    InputError
        A missing or out-of-range parameter, an unknown ``type`` or ``openings``, a key
        that the insert type does not read, or a 3D-only key (``azimuth``, ``openings``,
        ``holes_per_level``) in 2D.
    """
    for spec in inserts:
        _check_keys(spec, silo.dimension)
    coords = silo.coordinates()
    height = coords[0]
    horizontal = np.max(np.abs(np.stack(coords[1:])), axis=0)
    original = silo.interior.copy()
    solid = np.zeros_like(original)
    opened = np.zeros_like(original)
    minimum_wall = 2.0 * silo.cell  # rule B jumps two cells: keep walls watertight
    for spec in inserts:
        kind = spec.get("type")
        if kind == "wedge":
            base = _positive(spec, "height")
            half = 0.5 * _positive(spec, "width")
            slope = math.tan(_angle(spec))
            solid |= (height >= base) & (horizontal <= half) & (
                height <= base + (half - horizontal) * slope)
        elif kind == "internal_hopper":
            base = _positive(spec, "height")
            slope = math.tan(_angle(spec))
            opening = 0.5 * _positive(spec, "outlet", silo.outlet_width)
            top = 0.5 * _positive(spec, "width")
            thickness = max(_positive(spec, "thickness", minimum_wall), minimum_wall)
            if top <= opening:
                raise InputError(f"silo.inserts.width must exceed the internal hopper outlet "
                                 f"({2 * opening} m) (got {2 * top!r})")
            wall = opening + (height - base) / slope
            solid |= (height >= base) & (wall <= top) & (horizontal >= wall) & (
                horizontal <= wall + thickness)
        elif kind == "tubes":
            angle = _angle(spec)
            length = _positive(spec, "length")
            radius = 0.5 * _positive(spec, "diameter", max(silo.outlet_width, 3 * silo.cell))
            thickness = max(_positive(spec, "thickness", minimum_wall), minimum_wall)
            if radius < 0.5 * silo.outlet_width:
                raise InputError("silo.inserts.diameter of the tubes must be at least the "
                                 f"outlet width ({silo.outlet_width} m) (got {2 * radius!r})")
            azimuth = math.radians(_azimuth(spec, silo.dimension))
            inside = np.zeros_like(original)
            for side in (-1.0, 1.0):
                if silo.dimension == 2:
                    end = np.array([side * length * math.cos(angle), length * math.sin(angle)])
                    distance, along = _segment_distance(coords[1], height, end)
                else:
                    # (height, y, x) components; azimuth 0 keeps y exactly 0, so the
                    # section y = 0 is the 2D tube bit for bit
                    end = (length * math.sin(angle),
                           side * length * math.cos(angle) * math.sin(azimuth),
                           side * length * math.cos(angle) * math.cos(azimuth))
                    distance, along = _segment_distance_3d(height, coords[1], coords[2], end)
                # the upper end stays open: no wall beyond the end of the centre line
                inside |= (distance < radius) & (along <= 1.0)
                solid |= (distance < radius + thickness) & (along <= 1.0)
            opened |= inside
            if silo.dimension == 3:
                solid |= _outlet_floor(silo, height, horizontal) & ~inside
        elif kind == "perforated_tube":
            radius = 0.5 * _positive(spec, "diameter", max(silo.outlet_width, 3 * silo.cell))
            thickness = max(_positive(spec, "thickness", silo.cell), silo.cell)
            top = _positive(spec, "top", silo.height)
            hole = _positive(spec, "hole_size", 2 * silo.cell)
            spacing = _positive(spec, "hole_spacing", 0.02)
            if radius < 0.5 * silo.outlet_width - 1e-12:
                raise InputError("silo.inserts.diameter of the perforated tube must be at least "
                                 f"the outlet width ({silo.outlet_width} m) (got {2 * radius!r})")
            # a tolerance (as in geometry.py): when the radius falls on a row of cell
            # centres, round-off put those centres outside the band and a one-cell 2D
            # wall vanished (2 mm cells, 12 mm tube: no wall, mass flow)
            tol = 1e-9 * silo.cell
            if silo.dimension == 2:
                wall = (horizontal >= radius - tol) & (
                    horizontal < radius + thickness - tol) & (height <= top)
            else:
                # a round pipe needs the 2-cell wall of the module docstring
                thickness = max(thickness, minimum_wall)
                radial = np.hypot(coords[2], coords[1])
                wall = (radial >= radius - tol) & (radial < radius + thickness - tol) & (
                    height <= top)
            # openings start one spacing above the bottom so the tube foot stays closed
            phase = np.mod(height, spacing)
            holes = (height > spacing) & (phase < hole)
            if silo.dimension == 3:
                holes &= _windows(spec, coords[2], coords[1], hole)
                solid |= _outlet_floor(silo, height, horizontal) & (radial >= radius)
            solid |= wall & ~holes
        else:
            raise InputError("silo.inserts.type must be one of 'wedge', 'internal_hopper', "
                             f"'tubes', 'perforated_tube' (got {kind!r})")
    silo.interior = original & (~solid | opened)


def _segment_distance(x: np.ndarray, y: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from points (x, y) to the segment from the origin to ``end``, and the
    unclipped position along it (0 at the origin, 1 at ``end``)."""
    length2 = float(end @ end)
    along = (x * end[0] + y * end[1]) / length2
    t = np.clip(along, 0.0, 1.0)
    return np.hypot(x - t * end[0], y - t * end[1]), along


def _segment_distance_3d(z: np.ndarray, y: np.ndarray, x: np.ndarray,
                         end: tuple) -> tuple[np.ndarray, np.ndarray]:
    """Distance (m) from points (z, y, x) to the segment from the origin to ``end``
    (components in the same order), and the unclipped position along it.

    The operations follow :func:`_segment_distance` with (x, z) as its (x, y), and the
    y terms are added last, so where y and ``end[1]`` are 0 the result is the 2D one
    to the bit.
    """
    ez, ey, ex = end
    length2 = float(np.array([ex, ez]) @ np.array([ex, ez])) + ey * ey
    along = (x * ex + z * ez + y * ey) / length2
    t = np.clip(along, 0.0, 1.0)
    return np.hypot(np.hypot(x - t * ex, z - t * ez), y - t * ey), along


def _azimuth(spec: dict, dimension: int) -> float:
    value = spec.get("azimuth", 0.0)
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"silo.inserts.azimuth must be a number of degrees (got {value!r})")
    if dimension == 2 and value != 0:
        raise InputError(f"silo.inserts.azimuth is for 3D silos only (got {value!r} in 2D)")
    return float(value)


def _outlet_floor(silo, height: np.ndarray, horizontal: np.ndarray) -> np.ndarray:
    """The bottom interior layer over the (square) outlet, with a cell to spare (3D).

    A round tube of the outlet's width leaves the outlet's corners outside it; closing
    them keeps the material outside the tube from leaving past it.
    """
    return (height < silo.cell) & (horizontal < 0.5 * silo.outlet_width + silo.cell)


def _windows(spec: dict, x: np.ndarray, y: np.ndarray, size: float) -> np.ndarray:
    """Where the openings of a 3D perforated tube may be, seen from above (bool)."""
    openings = spec.get("openings", "rings")
    if openings == "rings":
        return np.ones(x.shape, bool)
    if openings != "holes":
        raise InputError("silo.inserts.openings must be 'rings' or 'holes' (got "
                         f"{openings!r})")
    count = spec.get("holes_per_level", 4)
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"silo.inserts.holes_per_level must be an integer >= 1 (got {count!r})")
    windows = np.zeros(x.shape, bool)
    # cell centres often lie exactly on a window's edge (a 2-cell window on a grid with
    # a cell on the axis): take them in, whatever the rounding of cos and sin
    tolerance = 1e-6 * size
    for k in range(int(count)):
        direction = 2.0 * math.pi * k / count
        cos, sin = math.cos(direction), math.sin(direction)
        # a window of ``size`` across, on the side of the tube that faces ``direction``
        windows |= (x * cos + y * sin > tolerance) & (
            np.abs(y * cos - x * sin) <= 0.5 * size + tolerance)
    return windows
