"""``mesolab bench --all``'s DEM, FEM and coupling figures run on the current engine APIs (small
sizes; the figures themselves are measurements, never asserted)."""

from __future__ import annotations

import re

from mesolab.lattice import bench


def test_dem_and_fem_figures_are_printed(capsys):
    bench._dem_figure(steps=3, count=200)
    bench._fem_figure(steps=3, cells=2)
    out = capsys.readouterr().out
    assert re.search(r"DEM: [\d.,]+ M contact updates/s, [\d.,]+ M sphere updates/s \(200 spheres", out)
    assert re.search(r"FEM: [\d.,]+ M tetrahedron updates/s \(192 linear tetrahedra", out)


def test_coupling_figure_is_printed(capsys):
    bench._coupling_figure(steps=3, spheres=100)
    out = capsys.readouterr().out
    assert re.search(r"DEM on FEM: [\d.]+ ms per step, [\d.,]+ M sphere-surface pair "
                     r"updates/s \(100 spheres, 4800 tetrahedra", out)
