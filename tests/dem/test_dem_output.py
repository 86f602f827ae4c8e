"""The contact network output (Figs. B.3 b and B.4 b): signs, magnitudes and the file."""

from __future__ import annotations

import meshio
import numpy as np
from dem_helpers import DENSITY, STIFFNESS, simulation

from mesolab.dem import ContactLaw, SphereState, rebuild_contacts
from mesolab.dem.output import contact_network, plot_force_network, write_contacts


def test_a_compressed_contact_pushes_and_a_stretched_bond_pulls(tmp_path):
    """Spheres 0-1 overlap (no bond): normal force +K_n overlap. Spheres 2-3 are
    bonded at rest and then pulled apart by s: -K_n s. A far pair carries nothing and
    is left out."""
    radius, overlap, stretch = 0.001, 2e-5, 3e-5
    position = np.array([[0.0, 0, 0], [2 * radius - overlap, 0, 0],
                         [0.0, 0.01, 0], [2 * radius, 0.01, 0], [0.0, 0.02, 0]])
    state = SphereState.from_spheres(position, radius, DENSITY)
    state.position[3, 0] += stretch
    rebuild_contacts(state, margin=1e-4)             # lists the stretched pair too
    # carry the 2-3 bond over (rest distance 2 r, as bonded before the pull)
    index = int(np.flatnonzero((state.pair[:, 0] == 2) & (state.pair[:, 1] == 3))[0])
    state.bonded[index] = True
    state.rest_distance[index] = 2 * radius
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, tensile_strength=1.0)  # the bond holds
    run = simulation(state, law=law, margin=1e-4)
    run.engines[0].apply(state, run)                  # reset, then the contact law only
    law.apply(state, run)
    network = contact_network(state)
    pairs = {tuple(p): k for k, p in enumerate(network["pair"])}
    assert set(pairs) == {(0, 1), (2, 3)}
    np.testing.assert_allclose(network["normal_force"][pairs[0, 1]], STIFFNESS * overlap,
                               rtol=1e-9)
    np.testing.assert_allclose(network["normal_force"][pairs[2, 3]], -STIFFNESS * stretch,
                               rtol=1e-9)
    np.testing.assert_allclose(network["tangential_force"], 0.0, atol=1e-15)
    assert list(network["bonded"][[pairs[0, 1], pairs[2, 3]]]) == [False, True]
    write_contacts(tmp_path / "contacts.vtu", state)
    mesh = meshio.read(tmp_path / "contacts.vtu")
    lines = mesh.cells_dict["line"]
    assert sorted(map(tuple, lines)) == [(0, 1), (2, 3)]
    np.testing.assert_allclose(sorted(mesh.cell_data["normal_force"][0]),
                               sorted(network["normal_force"]))
    plot_force_network(tmp_path / "forces.png", state, "two pairs")
    assert (tmp_path / "forces.png").stat().st_size > 0
