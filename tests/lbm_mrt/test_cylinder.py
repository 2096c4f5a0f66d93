"""The thesis's cylinder channel (CYLINDER.CPP: 500 x 100, d = 20 cells, parabolic Zou-He inlet, blockage 0.2, Re on
u_max) beyond BGK's reach: Re = 200, 500, 1000. At the thesis's u_max = 0.1 every operator trips the Mach guard
(0.3) in the start-up beside the cylinder, so u_max = 0.05 (tau = 0.515, 0.506, 0.503) and the flow starts from
rest. MRT with the Smagorinsky model completes them where BGK stops with the core's DivergenceError; the Strouhal
number at Re = 200 of a cylinder far from walls against published 2D computations. Long runs: ``-m full``.

MRT runs with s_q = 1.2: from Lambda = 3/16, s_q = 1 / (1/2 + Lambda / (tau - 1/2)) is 0.016 at tau = 0.503, the
heat-flux moments are then hardly damped and the run diverges near the inlet corners and in the shear layers
(measured); s_e, s_eps are Lallemand & Luo's."""

import numpy as np
import pytest

from hybrid2d_core import BoundarySpec, DivergenceError, Domain, Fluid, Run, Scene, Simulation
from hybrid2d_lbm_bgk.cases import thesis_channel
from tests.lbm_bgk.test_benchmarks_flow import strouhal

pytestmark = [pytest.mark.validation, pytest.mark.full, pytest.mark.filterwarnings("ignore:.*Mach")]

#: Steps of the thesis channel runs: 1.3 flow-through times at the mean inlet speed 2/3 u_max.
CHANNEL_STEPS = 20_000
U_MAX = 0.05
MRT_HIGH_RE = {"smagorinsky": 0.1, "s_q": 1.2}  # C_s = 0.1: Yu, Girimaji & Luo (2005) use 0.1-0.17


def thesis_cylinder_lift(reynolds, solver, steps=CHANNEL_STEPS, every=100, **options):
    """Run the thesis channel at u_max = 0.05 from rest, with a uniform transverse 1e-4 u_max seed that breaks the
    symmetry, for ``steps``; the lift [N/m] every ``every`` steps."""
    sim = Simulation(thesis_channel(reynolds, u_max=U_MAX).with_fluid_solver(solver, **options))
    sim.fluid.set_equilibrium(None, (0.0, 1e-4 * U_MAX))
    lift = []
    for _ in range(steps // every):
        sim.advance(every)
        lift.append(sim.fluid.obstacle_forces()["cylinder"][1])
    return np.array(lift)


@pytest.mark.parametrize("reynolds", [200, 500, 1000])
def test_mrt_smagorinsky_completes_the_thesis_cylinder_at_high_reynolds(reynolds):
    """MRT + Smagorinsky (C_s = 0.1) runs 1.3 flow-through times without the divergence guard (NaN, Mach > 0.3)
    firing, and the wake sheds: the lift over the last third swings by at least a tenth of the dynamic force
    rho u_max^2 d / 2 (0.025 N/m here)."""
    lift = thesis_cylinder_lift(reynolds, "lbm_mrt", **MRT_HIGH_RE)
    late = lift[-len(lift) // 3:]
    assert np.isfinite(lift).all()
    assert np.ptp(late) > 0.1 * 0.5 * U_MAX**2 * 20, np.ptp(late)


@pytest.mark.parametrize("reynolds", [200, 500, 1000])
def test_bgk_stops_with_the_divergence_error(reynolds):
    """BGK on the same scene (tau = 0.515, 0.506, 0.503): the core's guard stops it (NaN or Mach > 0.3) before the
    end (measured: within the first 200 steps, at the inlet corner or beside the cylinder)."""
    with pytest.raises(DivergenceError):
        thesis_cylinder_lift(reynolds, "lbm_bgk")


def unconfined_cylinder(reynolds, cells_per_diameter=20, speed=0.05, width=12, length=32):
    """A cylinder of d = 20 cells in a uniform stream U (lattice 0.05, Ma = 0.087): Zou-He velocity inlet 8 d
    upstream, Zou-He pressure outlet, periodic across (rows of cylinders ``width`` d apart, blockage 1/12). SI
    values are lattice values (dx = 1 m, dt = 1 s)."""
    d = cells_per_diameter
    nu = speed * d / reynolds
    fluid = Fluid(density=1.0, viscosity=nu, dx=1.0, tau=3 * nu + 0.5, reference_velocity=speed,
                  reference_length=d,
                  boundaries=[BoundarySpec("zou_he_velocity", {"side": "west", "velocity": [speed, 0.0]}),
                              BoundarySpec("zou_he_pressure", {"side": "east", "density": 1.0}),
                              BoundarySpec("obstacle", {"name": "cylinder", "shape": "disc",
                                                        "centre": [8.0 * d, width * d / 2 + 0.5],
                                                        "radius": d / 2})])
    return Scene(name=f"cylinder Re {reynolds}", domain=Domain(size=(length * d, width * d), periodic=(False, True)),
                 run=Run(steps=1), fluid=fluid)


def test_strouhal_at_re_200_against_published_2d_computations():
    """St = f d / U at Re = 200, MRT + Smagorinsky, d = 20. Published 2D values for an unconfined cylinder:
    0.192 (Liu, Zheng & Sung 1998), 0.20 (Braza, Chassaing & Ha Minh 1986), 0.196-0.197 (Linnick & Fasel 2005;
    Henderson 1995 fit). Rows of cylinders 12 d apart (blockage 1/12) raise St by about 2 % over the unconfined value,
    the d = 20 staircase disc and the subgrid model shift it by a few %: band 0.185-0.21."""
    sim = Simulation(unconfined_cylinder(200).with_fluid_solver("lbm_mrt", **MRT_HIGH_RE))
    # Impulsive start: the uniform stream everywhere (at rest in the disc), with a transverse seed of 1 % for the
    # shedding. Started from rest instead, the inlet's impulse rang the acoustic modes of this long channel between
    # its Zou-He ends and the lift had no clean peak (FFT: 0.036-0.25; zero crossings gave St = 0.304, measured).
    sim.fluid.set_equilibrium(None, (0.05, 1e-2 * 0.05))
    sim.advance(30_000)  # two passes through the domain at U; shedding settled
    every, lift = 20, []
    for _ in range(20_000 // every):  # ten periods at St = 0.2
        sim.advance(every)
        lift.append(sim.fluid.obstacle_forces()["cylinder"][1])
    st, periods = strouhal(lift, every, 20, 0.05)
    assert periods >= 8
    assert 0.185 <= st <= 0.21, st
