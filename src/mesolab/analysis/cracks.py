"""Path and curvature of the macro-cracks of a Nooru-Mohamed run (Sect. 5.1, Fig. 5.11),
and the main axis of a cloud of removed beams (Fig. 5.7's inclination in shear).

Read from a run's last VTK snapshot (or its ``broken.csv``): which beams are broken and
where they were.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.errors import InputError

#: broken beams whose centres are closer than this (in cells g) belong to one crack
CRACK_LINK = 1.2
#: a crack starts at a notch when one of its beams lies this close (in g) to the tip
TIP_REACH = 2.0
#: curvature is measured on a crack that reaches this far (in g) from its tip ...
CURVE_MIN_REACH = 6.0
#: ... with at least this many broken beams in each half
CURVE_MIN_BEAMS = 5


def main_axis_angle(points: np.ndarray) -> float:
    """Angle of the main axis of a 2D point cloud from the x axis, degrees in [0, 180).

    The eigenvector of the largest eigenvalue of the cloud's scatter matrix: the line
    that removed beams' centres follow when they form one crack. NaN for fewer than two
    points.
    """
    points = np.asarray(points, dtype=float)[:, :2]
    if len(points) < 2:
        return float("nan")
    centred = points - points.mean(axis=0)
    _, vectors = np.linalg.eigh(centred.T @ centred)
    main = vectors[:, -1]
    return float(np.degrees(np.arctan2(main[1], main[0])) % 180.0)


def last_snapshot(out: Path) -> Path:
    """The ``lattice_<step>.vtu`` of the highest step in a run folder.

    By step number, not by name: the runner pads the step to six digits, so from step
    1 000 000 on the names no longer sort in step order.

    Parameters
    ----------
    out : Path
        Run folder.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        When the folder holds no snapshot (not a lattice run's folder).
    """
    steps = {}
    for path in Path(out).glob("lattice_*.vtu"):
        digits = path.stem.removeprefix("lattice_")
        if digits.isdigit():
            steps[int(digits)] = path
    if not steps:
        raise InputError(f"no lattice_<step>.vtu snapshot in {str(out)!r}: crack paths are "
                         f"read from a lattice run's last snapshot")
    return steps[max(steps)]


def crack_spread(out: Path, side: float, notch_depth: float, cell: float) -> dict:
    """Path of the two macro-cracks from the notch tips of a Nooru-Mohamed run (Fig. 5.11).

    Read from the run's last snapshot (``lattice_*.vtu``: initial node positions and the
    broken flags). Broken beams whose centres lie within ``CRACK_LINK`` cells of each
    other form a cluster (single linkage: a truss-like lattice breaks beams that need
    not share a node); the macro-cracks are the clusters that reach within 2 ``cell`` of a notch tip, so
    scattered damage and cracks that do not start at a notch (Fig. 5.11 d) are left out
    and counted. A macro-crack beam left of mid-width belongs to the left notch's crack,
    the others to the right's. For each crack the offset o of a beam centre from the
    notch line is signed positive in the sense shear opens it (the upper-left face is
    pushed in +x, the lower-right one held: principal tension along (1, 1), so the left
    crack runs down and the right one up), against the distance s >= 0 from its tip; the
    crack's inclination is atan(sum s o / sum s^2) (least squares through the tip).

    Curvature (Fig. 5.11 c: "curvilinear", b: inclined but "not curvilinear"): each crack
    is split at half its reach L = max s; the inclination of each half is the slope of a
    straight-line fit of o on s over that half (free intercept: the local direction
    there), and ``turn`` = far - near. A straight crack has turn 0 at any inclination; a
    parabola o = c s^2 has slopes cL/2 (near) and 3cL/2 (far). ``bend`` is the same
    change read from one least-squares quadratic o = o0 + a s + b s^2 over the whole
    crack: atan(a + 1.5 b L) - atan(a + 0.5 b L) (its slopes at the centres of the two
    halves; o0 free, as a crack's first beams lie up to a cell off the notch line). A
    crack shorter than CURVE_MIN_REACH cells, or with fewer than CURVE_MIN_BEAMS
    beams in a half, has no curvature (NaN): a few beams at a tip give any angle.

    Parameters
    ----------
    out : Path
        Run folder.
    side, notch_depth, cell : float
        Specimen side, notch depth and mesh cell g, m.

    Returns
    -------
    dict
        ``angle_left``, ``angle_right`` (deg, positive in the shear sense; about 0 for a
        crack along the notch line), ``angle`` (one fit through both tips over both
        cracks' beams, so a long crack counts more than a few beams at a tip), ``offset``
        (RMS of o over both cracks / side), ``macro`` and ``broken`` (beam counts) and
        ``rms_all`` (RMS of (y - side/2)/side over every broken beam: the former
        measure, which mixes both cracks and scattered damage); per crack ``near_*``,
        ``far_*``, ``turn_*`` and ``bend_*`` (deg, the curvature measures above, NaN for
        a crack too short to tell), ``reach_*`` (L / side) and the
        means ``turn`` and ``bend`` over the cracks that have one.
    """
    import meshio
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = meshio.read(last_snapshot(out))
    initial = (mesh.points - mesh.point_data["displacement"])[:, :2]
    ends = mesh.cells[0].data
    broken = np.flatnonzero(mesh.cell_data["broken"][0] != 0)
    nan = float("nan")
    result = {"angle_left": nan, "angle_right": nan, "angle": nan, "offset": nan,
              "macro": 0, "broken": len(broken), "rms_all": nan, "turn": nan, "bend": nan}
    for name in ("left", "right"):
        result |= {f"{key}_{name}": nan for key in ("near", "far", "turn", "bend", "reach")}
    if len(broken) == 0:
        return result
    centre = 0.5 * (initial[ends[broken, 0]] + initial[ends[broken, 1]])
    result["rms_all"] = float(np.sqrt(np.mean(((centre[:, 1] - side / 2) / side) ** 2)))
    # cracks: broken beams whose centres lie within LINK cells of each other (single
    # linkage); a truss-like lattice (p -> 0) breaks beams that need not share nodes
    from scipy.spatial import cKDTree

    pairs = cKDTree(centre).query_pairs(CRACK_LINK * cell, output_type="ndarray")
    k = len(broken)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    _, label = connected_components(graph, directed=False)
    tips = np.array([[notch_depth, side / 2], [side - notch_depth, side / 2]])
    reach = np.linalg.norm(centre[:, None, :] - tips[None], axis=2) <= TIP_REACH * cell
    at_tip = [np.isin(label, np.unique(label[reach[:, j]])) for j in (0, 1)]
    macro = at_tip[0] | at_tip[1]
    result["macro"] = int(macro.sum())
    # a beam of a crack that reached one tip only belongs to that tip's crack; of a
    # crack joining both, to the nearer half
    left_part = at_tip[0] & (~at_tip[1] | (centre[:, 0] < side / 2))
    right_part = at_tip[1] & ~left_part

    def crack_turn(s, o):
        """Inclinations of the near and far halves of one crack and their change, deg;
        NaN for a crack too short to tell (see above)."""
        out = {"near": nan, "far": nan, "turn": nan, "bend": nan}
        reach = float(s.max())
        near, far = s <= 0.5 * reach, s > 0.5 * reach
        if (reach < CURVE_MIN_REACH * cell
                or min(near.sum(), far.sum()) < CURVE_MIN_BEAMS
                or np.ptp(s[near]) == 0 or np.ptp(s[far]) == 0):
            return out
        near_slope = np.polyfit(s[near], o[near], 1)[0]
        far_slope = np.polyfit(s[far], o[far], 1)[0]
        out["near"] = float(np.degrees(np.arctan(near_slope)))
        out["far"] = float(np.degrees(np.arctan(far_slope)))
        out["turn"] = out["far"] - out["near"]
        b, a, _ = np.polyfit(s, o, 2)
        out["bend"] = float(np.degrees(np.arctan(a + 1.5 * b * reach)
                                       - np.arctan(a + 0.5 * b * reach)))
        return out

    x, y = centre[:, 0], centre[:, 1]
    offsets, pooled = [], []
    for name, part, distance, sense in (
            ("left", left_part, x - notch_depth, -1.0),
            ("right", right_part, side - notch_depth - x, 1.0)):
        s = np.maximum(distance[part], 0.0)
        o = sense * (y[part] - side / 2)
        offsets.append(o)
        if len(s) < 2 or not np.sum(s * s) > 0:
            continue
        slope = float(np.sum(s * o) / np.sum(s * s))
        result[f"angle_{name}"] = float(np.degrees(np.arctan(slope)))
        pooled.append((np.sum(s * o), np.sum(s * s)))
        result |= {f"{k}_{name}": v for k, v in crack_turn(s, o).items()}
        result[f"reach_{name}"] = float(s.max() / side)
    if pooled:
        so, ss = np.sum(pooled, axis=0)
        result["angle"] = float(np.degrees(np.arctan(so / ss)))
    for key in ("turn", "bend"):
        values = [result[f"{key}_{n}"] for n in ("left", "right")
                  if np.isfinite(result[f"{key}_{n}"])]
        if values:
            result[key] = float(np.mean(values))
    every = np.concatenate(offsets)
    if len(every):
        result["offset"] = float(np.sqrt(np.mean(every**2)) / side)
    return result
