"""Silo inserts (thesis Sect. A.3, Figs. A.21-A.23) drawn into a :class:`SiloGrid`.

Each insert is a dict with a ``type`` key and lengths in metres, angles in degrees from
the horizontal; horizontal distance is ``|x|`` in 2D and ``max(|x|, |y|)`` in 3D (the
3D silo is square, so a wedge becomes a pyramid and an internal hopper a pyramidal
funnel):

``wedge``
    A symmetric roof (apex up) whose base of ``width`` lies at ``height``; sides at
    ``angle``. Sect. A.3: near the bin-hopper transition it turns funnel flow into mass
    flow (Fig. A.21).
``internal_hopper``
    Cone-in-cone (Fig. A.22): thin walls (``thickness``) from an opening of ``outlet``
    (default: the silo outlet) at ``height`` rising at ``angle`` to a top ``width``.
``tubes``
    Two inclined discharging tubes (Fig. A.23a, 2D only): from the outlet up and outwards
    at ``angle``, ``length`` long, inner ``diameter``, walls ``thickness``. Material can
    leave only through the tubes.
``perforated_tube``
    A vertical emptying tube on the axis (Fig. A.23b): inner ``diameter``, walls
    ``thickness`` from the bottom to ``top`` (default: the fill height), with openings of
    ``hole_size`` every ``hole_spacing``.
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.errors import InputError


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
    """Draw ``inserts`` into ``silo.interior`` in place (solid where the insert is)."""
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
            if silo.dimension != 2:
                raise InputError("silo.inserts: 'tubes' are available in 2D only (got dimension 3)")
            angle = _angle(spec)
            length = _positive(spec, "length")
            radius = 0.5 * _positive(spec, "diameter", max(silo.outlet_width, 3 * silo.cell))
            thickness = max(_positive(spec, "thickness", minimum_wall), minimum_wall)
            if radius < 0.5 * silo.outlet_width:
                raise InputError("silo.inserts.diameter of the tubes must be at least the "
                                 f"outlet width ({silo.outlet_width} m) (got {2 * radius!r})")
            x = coords[1]
            for side in (-1.0, 1.0):
                end = np.array([side * length * math.cos(angle), length * math.sin(angle)])
                distance, along = _segment_distance(x, height, end)
                # the upper end stays open: no wall beyond the end of the centre line
                opened |= (distance < radius) & (along <= 1.0)
                solid |= (distance < radius + thickness) & (along <= 1.0)
        elif kind == "perforated_tube":
            radius = 0.5 * _positive(spec, "diameter", max(silo.outlet_width, 3 * silo.cell))
            thickness = max(_positive(spec, "thickness", silo.cell), silo.cell)
            top = _positive(spec, "top", silo.height)
            hole = _positive(spec, "hole_size", 2 * silo.cell)
            spacing = _positive(spec, "hole_spacing", 0.02)
            if radius < 0.5 * silo.outlet_width - 1e-12:
                raise InputError("silo.inserts.diameter of the perforated tube must be at least "
                                 f"the outlet width ({silo.outlet_width} m) (got {2 * radius!r})")
            wall = (horizontal >= radius) & (horizontal < radius + thickness) & (height <= top)
            # openings start one spacing above the bottom so the tube foot stays closed
            phase = np.mod(height, spacing)
            holes = (height > spacing) & (phase < hole)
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
