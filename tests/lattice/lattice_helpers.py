

from mesolab.lattice.material import Material
from mesolab.lattice.model import Lattice
from mesolab.lattice.state import build_state
from mesolab.loading.setups import build_setup
from mesolab.specimen.build import SpecimenConfig, build_specimen

#: A one-phase square of 10 x 10 cells that fails in about a second a run: S_critical =
#: 0.002 m * 0.0002 / step. ``test``, ``step`` (a TOML value) and ``max_strain`` are set by
#: :func:`tiny_scenario`.
TINY_SCENARIO = """
[specimen]
dimension = 2
size = [0.02, 0.02]
cell = 0.002
seed = 1

[material]
eps_min = 0.0002
p = 0.6

[loading]
test = "{test}"
step = {step}
max_strain = {max_strain}
stop_at_fraction_of_peak = 0.3

[output]
every = 20
vtk_every = 0
"""


def tiny_scenario(test: str = "tension", step="'auto'", max_strain: float = 0.001) -> str:
    """:data:`TINY_SCENARIO`'s text for one test, step and strain limit."""
    return TINY_SCENARIO.format(test=test, step=step, max_strain=max_strain)


def make_lattice(dimension=2, size=None, cell=1.0, test="tension", edges="smooth",
                 increment=None, material=None, fracture=True, seed=3, irregularity=0.6,
                 mesh="delaunay", axis=None):
    size = size or ([6.0, 6.0] if dimension == 2 else [4.0, 4.0, 4.0])
    specimen = build_specimen(SpecimenConfig(dimension=dimension, size=size, cell=cell,
                                             seed=seed, irregularity=irregularity,
                                             mesh=mesh))
    material = material or Material(eps_min=2e-3, p=0.6, p_compression=0.2, k_t=0.6)
    if increment is None:
        increment = 2e-4 * cell
    axis = axis or ("y" if dimension == 2 else "z")
    setup = build_setup(test, specimen.position, size, axis, edges, increment, cell)
    state = build_state(specimen.position, specimen.beams)
    return Lattice(state, [material], setup.boundary, fracture=fracture), setup


