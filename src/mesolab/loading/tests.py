"""Boundary groups of the three-point bending and Nooru-Mohamed tests (Sect. 5.1, 5.7).

Three-point bending (Fig. 3.13): each support is the one bottom-face node nearest its
line (the left a pin: both directions held; the right a roller: only the vertical
held), so the beam turns freely over its supports as on the thesis's rollers; a group
of nodes held over +-1.5 g acted as a clamp (elastic slope 26 % above Timoshenko's at
D = 10 g, tests/lattice/test_bending_elastic.py). The load is the top-face nodes within
1.5 g of mid-span, moved down by one increment per step (displacement control, smooth:
only the vertical imposed), like a narrow loading platen; under ``loading.control =
"cmod"`` the runner sets that increment so that the crack-mouth opening follows a
constant rate (:class:`mesolab.loading.control.OpeningControl`). The CMOD gauge is the
bottom-face nodes within ``CMOD_REACH`` g outside each edge of the notch mouth: CMOD is
the mean horizontal displacement of the right group minus that of the left one.

Nooru-Mohamed (Fig. 5.9, after [111]): the bottom face is held vertically (horizontal
free); the top face moves vertically as one platen (horizontal free): during the shear
phase its displacement is set by force control at F_T = 0 ("tensile force F_T is kept
zero", Sect. 5.1; the runner's second ForceControl), and once the shear force has been
reached it is pulled up by one increment per step (displacement control); the
shear force is applied to the left face above the notch (pushed in +x, displacement
increment set by the force controller, mesolab.loading.control) and reacted by the
right face below the notch (held in x) alone, so that it crosses the ligament between
the notches. A fully held bottom took part of the shear reaction at its left corner,
where the free left face meets the held bottom: at 100 mm, p = 0.001, 0.6 of the
first-failure shear, 67 of the 70 broken beams lay within 10 mm of the bottom, and the
shear-only capacity was set by that corner (64.6 kN at p = 0.6; 113 kN with the bottom
free horizontally). Nodes on two faces belong to the top or bottom group.
"""

from __future__ import annotations

import numpy as np

from mesolab.errors import InputError
from mesolab.lattice.model import ALONG_AXIS, FULL_VECTOR, Boundary
from mesolab.loading.geometry import bending_dimensions, nooru_mohamed_dimensions

#: half-width of the Nooru-Mohamed groups and (legacy) bending groups, in cells g
GROUP_HALF_WIDTH = 1.5
#: half-width of each bending support, in cells g (0: the one node nearest the line)
SUPPORT_HALF_WIDTH = 0.0
#: half-width of the bending load group, in cells g
LOAD_HALF_WIDTH = 1.5
#: reach of each CMOD gauge group beyond its notch edge along the bottom face, in cells
#: g: a clip gauge spans the notch mouth a little beyond its edges; 1.5 g takes one or
#: two bottom-face nodes a side on the box mesh (whose face nodes are about g apart)
CMOD_REACH = 1.5


def _nearest_group(position, nodes, x, half):
    """Nodes of ``nodes`` within ``half`` of x; at least the one nearest x."""
    distance = np.abs(position[nodes, 0] - x)
    chosen = nodes[distance <= half]
    if len(chosen) == 0 and len(nodes):
        chosen = nodes[[int(np.argmin(distance))]]
    return chosen


def _face(position, axis, value, tolerance):
    return np.flatnonzero(np.abs(position[:, axis] - value) <= tolerance)


def _section_area(size, dimension, width, thickness):
    """Cross-section area of width ``width``: 2D x thickness, 3D x the third side."""
    return width * (thickness if dimension == 2 else float(size[2]))


def bending_setup(position: np.ndarray, size, increment: float, cell: float, loading):
    """Setup of a notched beam in three-point bending (deflection-controlled)."""
    from mesolab.loading.setups import Setup

    dims = bending_dimensions(loading)
    dimension = position.shape[1]
    size = np.asarray(size, float)
    tolerance = 1e-6 * cell
    support = SUPPORT_HALF_WIDTH * cell
    bottom = _face(position, 1, 0.0, tolerance)
    top = _face(position, 1, size[1], tolerance)
    left = _nearest_group(position, bottom, dims["overhang"], support)
    right = _nearest_group(position, bottom, dims["overhang"] + dims["span"], support)
    load = _nearest_group(position, top, size[0] / 2, LOAD_HALF_WIDTH * cell)
    # CMOD gauge: bottom-face nodes just outside the notch mouth, left and right
    mouth = (size[0] - dims["notch_width"]) / 2, (size[0] + dims["notch_width"]) / 2
    reach = CMOD_REACH * cell
    x = position[bottom, 0]
    mouth_left = bottom[(x <= mouth[0]) & (x >= mouth[0] - reach)]
    mouth_right = bottom[(x >= mouth[1]) & (x <= mouth[1] + reach)]
    for name, nodes in (("left support", left), ("right support", right), ("load", load),
                        ("CMOD gauge left of the notch", mouth_left),
                        ("CMOD gauge right of the notch", mouth_right)):
        if len(nodes) == 0:
            raise InputError(f"no nodes found for the {name} of the bending test; use a "
                             f"finer specimen.cell (got {cell})")
    up = np.eye(dimension)[1]
    boundary = Boundary.empty(len(position), dimension)
    boundary.add_group(left, FULL_VECTOR, vector=np.zeros(dimension))
    boundary.add_group(right, ALONG_AXIS, vector=np.zeros(dimension), axis=up)
    load_group = boundary.add_group(load, ALONG_AXIS, vector=-increment * up, axis=up)
    held = np.concatenate((left, right))
    section = np.zeros(dimension)
    section[0] = dims["overhang"] + dims["span"] / 4
    section[1] = size[1] / 2
    if dimension == 3:
        section[2] = size[2] / 2
    normal = np.eye(dimension)[0]
    return Setup(kind="three_point_bending", boundary=boundary, load_direction=-up,
                 face_normal=normal, gauge_length=float(size[1]), held=held, moving=load,
                 section_point=np.array([size[0] / 2, *section[1:]]),
                 increment=increment,
                 force_groups={"load": (load, -up)},
                 force_section=(section, normal,
                                _section_area(size, dimension, dims["depth"],
                                              dims["thickness"])),
                 groups={"load": load_group},
                 gauges={"cmod": (mouth_left, mouth_right, np.eye(dimension)[0])})


def nooru_mohamed_setup(position: np.ndarray, size, increment: float, cell: float,
                        loading):
    """Setup of the double-notched Nooru-Mohamed prism (shear, then tension)."""
    from mesolab.loading.setups import Setup

    dims = nooru_mohamed_dimensions(loading)
    dimension = position.shape[1]
    size = np.asarray(size, float)
    tolerance = 1e-6 * cell
    side = dims["side"]
    bottom = _face(position, 1, 0.0, tolerance)
    top = _face(position, 1, side, tolerance)
    ends = np.concatenate((bottom, top))
    left = np.setdiff1d(_face(position, 0, 0.0, tolerance), ends)
    right = np.setdiff1d(_face(position, 0, side, tolerance), ends)
    gap = dims["notch_width"] / 2
    shear = left[position[left, 1] > side / 2 + gap]
    reaction = right[position[right, 1] < side / 2 - gap]
    if min(len(bottom), len(top), len(shear), len(reaction)) == 0:
        raise InputError(f"no nodes on a loaded face of the Nooru-Mohamed specimen; use a "
                         f"finer specimen.cell (got {cell})")
    up = np.eye(dimension)[1]
    across = np.eye(dimension)[0]
    boundary = Boundary.empty(len(position), dimension)
    # bottom: vertical only, so the shear is reacted by the lower-right face (see above)
    boundary.add_group(bottom, ALONG_AXIS, vector=np.zeros(dimension), axis=up)
    # top: vertical only; its increment is set by the runner (F_T = 0, then pulled)
    tension_group = boundary.add_group(top, ALONG_AXIS, vector=np.zeros(dimension), axis=up)
    shear_group = boundary.add_group(shear, ALONG_AXIS, vector=np.zeros(dimension),
                                     axis=across)
    boundary.add_group(reaction, ALONG_AXIS, vector=np.zeros(dimension), axis=across)
    section = 0.5 * size.copy()
    section[1] = side / 4
    return Setup(kind="nooru_mohamed", boundary=boundary, load_direction=up,
                 face_normal=up, gauge_length=side, held=bottom, moving=top,
                 section_point=0.5 * size, increment=increment,
                 force_groups={"tension": (top, up), "shear": (shear, across)},
                 force_section=(section, up, _section_area(size, dimension, side,
                                                           dims["thickness"])),
                 groups={"tension": tension_group, "shear": shear_group})
