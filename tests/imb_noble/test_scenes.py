"""The coupler in whole scenes, built by the scheduler with the lbm_bgk fluid and the dem_linear discs."""

import math
import warnings

import attrs
import numpy as np
import pytest
from hybrid2d_core import Fluid, SceneError
from hybrid2d_core.hookspecs import hookimpl
from hybrid2d_core.registry import ComponentRecord, Registry
from hybrid2d_core.scheduler import Simulation
from hybrid2d_core.testing import FakeFluid, FakeParticles, check_component

from hybrid2d_imb_noble.cases import SETTLING, dragged_disc, periodic_box, settled_velocity, settling_scene
from hybrid2d_imb_noble.coupler import resolve_solid_term, warn_if_tau_dependent
from hybrid2d_imb_noble.params import CouplerParams


def lattice_momentum(sim):
    """Fluid momentum from the populations and disc momentum at the last half step (leapfrog), SI [kg/s]."""
    rho, ux, uy = sim.fluid.lattice_moments()
    units = sim.fluid.units
    fluid = np.array([(rho * ux).sum(), (rho * uy).sum()]) * units.scale("mass_per_depth") * units.scale("velocity")
    state = sim.particles.state()
    mass = state["mass"][:, None]
    half_step = state["velocity"] - state["force"] / mass * sim.dt_particles / 2
    return fluid, (mass * half_step).sum(axis=0)


# ------------------------------------------------------------------------------------------- building
class PlainSolvers:
    """A plugin whose fluid and particle solvers declare no capabilities."""

    DISTRIBUTION = "plain"
    __name__ = "plain"

    @hookimpl
    def hybrid2d_components(self):
        return [ComponentRecord("fluid", "plain_fluid", lambda ctx, p: FakeFluid([], 1.0, None)),
                ComponentRecord("particles", "plain_particles", lambda ctx, p: FakeParticles([], 1.0))]


@pytest.mark.parametrize("section", ["fluid", "particles"])
def test_a_solver_without_the_capability_is_refused_by_name(section):
    scene = periodic_box(steps=1)
    if section == "fluid":
        scene = scene.evolve(fluid=attrs.evolve(scene.fluid, solver="plain_fluid"))
    else:
        scene = scene.evolve(particles=attrs.evolve(scene.particles, solver="plain_particles"))
    with pytest.raises(SceneError) as error:
        Simulation(scene, Registry([PlainSolvers()]))
    assert error.value.value == f"plain_{section}"
    capability = "partially_saturated_cells" if section == "fluid" else "hydrodynamic_load"
    assert capability in error.value.rule


def test_unknown_option_and_bad_value_are_scene_errors():
    scene = periodic_box(steps=1)
    with pytest.raises(SceneError, match="solid_fraction"):
        Simulation(scene.evolve(coupling=attrs.evolve(scene.coupling, options={"solid_fraction": "monte"})))
    with pytest.raises(SceneError):
        Simulation(scene.evolve(coupling=attrs.evolve(scene.coupling, options={"weigthing": "noble"})))


def test_a_disc_wider_than_a_periodic_domain_is_refused():
    # dem_linear refuses such a domain itself; with solvers that do not, the coupler does (its map would wrap a
    # disc's box onto itself).
    from hybrid2d_core.testing import FakePlugin

    scene = periodic_box(cells=(32, 12), disc_cells=11.0, centre=(0.5, 0.5), steps=1)
    scene = scene.evolve(fluid=attrs.evolve(scene.fluid, solver="fake_fluid"),
                         particles=attrs.evolve(scene.particles, solver="fake_particles"))
    with pytest.raises(SceneError, match="periodic axis"):
        Simulation(scene, Registry([FakePlugin()]))


@pytest.mark.parametrize("solver, options, advice", [
    ("lbm_bgk", {}, "fluid.solver = 'lbm_trt'"),
    ("lbm_mrt", {}, "s_e = s_eps = 1/tau = 1.25"),
    ("lbm_mrt", {"s_e": 1.25, "s_eps": 1.25, "s_q": 1.1}, "s_e = s_eps = 1/tau"),
    ("lbm_trt", None, "odd_bounce"),
])
def test_a_scene_of_fixed_discs_on_a_tau_dependent_fluid_or_solid_term_warns_and_says_what_to_choose(
        solver, options, advice):
    # The combinations whose square-array drag moved with tau (docs/imb_noble.md): BGK (11 % with the odd
    # bounce-back), MRT whose energy rates do not follow tau (0.9 %), any solid term but the default for fixed
    # discs (here Noble & Torczynski's operator on TRT).
    fluid = Fluid(density=1000.0, viscosity=1e-6, dx=1e-3, tau=0.8, solver=solver, options=options or {})
    params = CouplerParams(solid_operator="noble" if options is None else "odd_bounce")
    with pytest.warns(UserWarning, match="moves with tau") as record:
        warn_if_tau_dependent(fluid, resolve_solid_term(params, all_fixed=True))
    assert advice in str(record[0].message)


@pytest.mark.parametrize("solver, options", [("lbm_trt", {}), ("lbm_trt", {"magic": 0.25}),
                                             ("lbm_mrt", {"s_e": 1.25, "s_eps": 1.25})])
def test_a_tau_independent_fluid_with_the_default_solid_term_does_not_warn(solver, options):
    fluid = Fluid(density=1000.0, viscosity=1e-6, dx=1e-3, tau=0.8, solver=solver, options=options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn_if_tau_dependent(fluid, resolve_solid_term(CouplerParams(), all_fixed=True))
    assert [str(w.message) for w in caught] == []


def test_local_damping_in_a_coupled_scene_warns():
    with pytest.warns(UserWarning, match="local_damping"):
        Simulation(dragged_disc(local_damping=0.1, steps=1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Simulation(dragged_disc(local_damping=0.0, steps=1))


def test_observers_conform_and_write_netcdf(tmp_path):
    from hybrid2d_core import OutputSpec

    outputs = (OutputSpec("solid_fraction", every=5), OutputSpec("hydrodynamic_load", every=5),
               OutputSpec("drag_coefficient", every=5, options={"velocity": 0.01}))
    sim = Simulation(periodic_box(steps=10, outputs=outputs))
    check_component("coupler", sim.coupler)
    for observer in sim.observers.values():
        check_component("observer", observer)
    result = sim.run(output=tmp_path / "coupled.nc", progress=False)
    assert result["hydrodynamic_load"]["force_x"].dims == ("time", "particle")
    assert result["hydrodynamic_load"]["force_x"].attrs["units"] == "N m-1"
    assert result["solid_fraction"]["solid_fraction"].dims == ("time", "y", "x")
    area = result["solid_fraction"]["solid_fraction"].isel(time=-1).sum().item() * sim.fluid.units.dx**2
    assert area == pytest.approx(math.pi * sim.scene.particles.discs[0].radius ** 2, rel=1e-12)
    assert np.isfinite(result["drag_coefficient"]["drag_coefficient"]).all()


# ---------------------------------------------------------------------------------------- validation
@pytest.mark.validation
def with_solid_operator(scene, operator):
    """``scene`` with the coupler's ``solid_operator`` option set (None: the default)."""
    if operator is None:
        return scene
    return scene.evolve(coupling=attrs.evolve(scene.coupling, options={"solid_operator": operator}))


@pytest.mark.parametrize("operator", [None, "odd_bounce_reset"])
def test_momentum_of_fluid_and_disc_is_conserved_over_10000_steps(operator):
    # Fully periodic, no external force; a free disc moving against the fluid, spinning. What the solid term
    # takes from the fluid the disc receives, so fluid + disc momentum is constant to round-off (relative to the
    # sum of the magnitudes). One correction: the leapfrog starts with half a kick (v(dt/2) = v(0) + a(0) dt/2),
    # so the disc receives only half of the first step's load; that half is added back.
    sim = Simulation(with_solid_operator(periodic_box(steps=10_000), operator))
    fluid0, disc0 = lattice_momentum(sim)
    sim.advance(1)
    first_half_kick = sim.coupler.force.sum(axis=0) * sim.dt / 2
    sim.advance(9_999)
    fluid1, disc1 = lattice_momentum(sim)
    scale = np.abs(fluid0).sum() + np.abs(disc0).sum()
    drift = fluid1 + disc1 + first_half_kick - fluid0 - disc0
    assert np.abs(drift).max() / scale < 1e-10
    assert np.abs(disc1 - disc0).max() > 0.5 * np.abs(disc0).max()  # the disc did exchange momentum


def drag_history(local_damping, density_ratio=2.0, steps=3000, operator=None):
    sim = Simulation(with_solid_operator(dragged_disc(local_damping=local_damping, density_ratio=density_ratio,
                                                      steps=steps), operator))
    units = sim.fluid.units
    c = units.dx / units.dt
    velocity, load = [], []
    for _ in range(steps):
        sim.advance(1)
        velocity.append(sim.particles.state()["velocity"][0, 0] / c)
        load.append(sim.coupler.force[0, 0])
    rho, ux, uy = sim.fluid.lattice_moments()
    mass = sim.particles.state()["mass"][0]
    return sim, np.array(velocity), np.array(load), (rho * ux).sum() / rho.sum(), mass


@pytest.mark.validation
@pytest.mark.filterwarnings("ignore:.*local_damping")
def test_dragged_disc_reaches_the_fluid_velocity_and_damping_explains_the_lag():
    # Section 4.6: a free disc at rest in a periodic stream (U = 0.05, d = 12 cells, density ratio 2).
    # Momentum is shared, so disc and fluid end at one velocity: with alpha = 0 the disc reaches the mean fluid
    # velocity within 1 %. The load oscillates (pressure waves of the impulsive start run round the periodic box:
    # the thesis's "shock waves"), and local damping takes alpha |F| from every force, the hydrodynamic one
    # included: m dv/dt = F (1 - alpha sign(F v)). That law closes the disc's momentum balance over steps
    # 100-2000 for alpha = 0 and for the thesis's alpha = 0.1 to 1 % (the leapfrog pairs each velocity change
    # with the load half a step off), and the damped disc is further behind the stream at the same time.
    steps = 3000
    histories = {alpha: drag_history(alpha, steps=steps) for alpha in (0.0, 0.1)}
    sim, velocity, _, fluid_mean, _ = histories[0.0]
    assert abs(velocity[-1] / fluid_mean - 1) < 0.01
    units = sim.fluid.units
    c = units.dx / units.dt
    first, last = 100, 2000
    for alpha, (_, v, f, _, mass) in histories.items():
        effective = f * (1 - alpha * np.sign(f * v))
        impulse = effective[first + 1:last + 1].sum() * units.dt
        assert mass * (v[last] - v[first]) * c / impulse == pytest.approx(1.0, abs=0.01)
    lag = {alpha: 1 - h[1][1000] / h[3] for alpha, h in histories.items()}
    assert lag[0.1] > lag[0.0] + 0.005


@pytest.mark.validation
def test_light_disc_stays_stable():
    # Density ratio 1.05 with the noble operator: the explicit coupling's feedback from the fluid inside the disc
    # has a root of modulus close to M_inside / m ~ 0.95 (docs/imb_noble.md). The disc must stay finite, never
    # overtake the stream and end at the common velocity. (The odd bounce-back for moving discs overshoots at the
    # impulsive start: the test below.)
    _, velocity, load, fluid_mean, _ = drag_history(0.0, density_ratio=1.05, steps=2000)
    assert np.all(np.isfinite(velocity)) and np.all(np.isfinite(load))
    assert velocity.max() < 0.05 * 1.01
    assert abs(velocity[-1] / fluid_mean - 1) < 0.01


@pytest.mark.validation
def test_a_disc_lighter_than_the_fluid_stays_stable_with_the_odd_bounce_reset():
    # Density ratio 0.8, where the noble operator diverges within 100 steps: with the odd bounce-back's mean
    # solid velocity over two fluid steps the feedback of the fluid inside the disc has roots of modulus
    # sqrt(g / 2), g ~ 2 M_inside / m (docs/imb_noble.md). The impulsive start overshoots (the disc at rest takes
    # the momentum of the moving fluid inside it and of its rim at once: 1.41 U at the first step); the disc must
    # stay finite and end at the common velocity of disc and fluid within 1 %.
    _, velocity, load, fluid_mean, _ = drag_history(0.0, density_ratio=0.8, steps=2000, operator="odd_bounce_reset")
    assert np.all(np.isfinite(velocity)) and np.all(np.isfinite(load))
    assert abs(velocity[-1] / fluid_mean - 1) < 0.01


@pytest.mark.validation
def test_a_settling_disc_falls_at_one_speed_whatever_tau_with_the_odd_bounce_reset():
    # Issue 16's target for the drag (it must not move by more than 1 % over tau = 0.55-1.0), on a moving disc:
    # the settling case (d = 10 cells, density ratio 1.5, lbm_trt) at three tau in diffusive scaling, the
    # terminal velocity the mean over 12-20 Stokes relaxation times (cases.settled_velocity). Measured 1.0085 / 1.0091 / 1.0112 x Faxen's (0.27 %); the noble operator
    # gives 1.0164 / 1.0249 / 1.0429 (2.6 %) and fails this bound; at d = 20 cells 0.9963 / 0.9960 / 0.9957
    # against noble's 0.9992 / 1.0051 (tau 0.55 / 1.0).
    terminal = []
    for tau in (0.55, 0.7, 1.0):
        case = dict(SETTLING, tau=tau)
        scene = with_solid_operator(settling_scene(10, case=case, relaxation_times=20.0).evolve(outputs=()),
                                    "odd_bounce_reset").with_fluid_solver("lbm_trt")
        terminal.append(settled_velocity(scene, case))
    assert np.ptp(terminal) / np.mean(terminal) < 0.01, terminal


@pytest.mark.parametrize("operator", [None, "odd_bounce_reset"])
def test_restart_from_a_checkpoint_is_bit_exact(tmp_path, operator):
    # The coupler's state (the positions and angles of the last two maps for the solid velocity, last load) goes
    # into the checkpoint through the core's attrs walk; a restarted run must match the uninterrupted one bit for
    # bit.
    straight = Simulation(with_solid_operator(periodic_box(steps=60), operator))
    straight.advance(60)
    first = Simulation(with_solid_operator(periodic_box(steps=60), operator))
    first.advance(30)
    path = first.checkpoint(tmp_path / "coupled.ckpt.nc")
    again = Simulation.restart(path)
    again.advance(30)
    np.testing.assert_array_equal(again.particles.state()["position"], straight.particles.state()["position"])
    np.testing.assert_array_equal(again.coupler.force, straight.coupler.force)
    np.testing.assert_array_equal(again.fluid.f, straight.fluid.f)


def test_fixed_and_free_discs_in_one_scene():
    # A fixed disc upstream of a free one in the dragged-disc stream: the fixed disc stays put and feels drag
    # along the stream, the free one is carried downstream.
    from hybrid2d_core import Disc

    scene = dragged_disc(steps=200)
    free = scene.particles.discs[0]
    fixed = Disc(position=(free.position[0] + 0.1, free.position[1]), radius=free.radius, density=2000.0, fixed=True)
    scene = scene.evolve(particles=attrs.evolve(scene.particles, discs=(free, fixed)))
    sim = Simulation(scene)
    start = sim.particles.state()["position"].copy()
    sim.advance(200)
    state = sim.particles.state()
    np.testing.assert_array_equal(state["position"][1], start[1])
    assert sim.coupler.force[1, 0] > 0
    assert state["position"][0, 0] > start[0, 0] and state["velocity"][0, 0] > 0


def test_hydrodynamic_radius_options_are_checked_and_buoyancy_keeps_the_contact_radius():
    # r_h = ratio r - reduction must stay > 0 for every disc, and the ratio lie in (0, 1]; the explicit Archimedes
    # force is that of the grain, -rho_f pi r^2 g with the contact radius (docs/imb_noble.md).
    scene = periodic_box(steps=1)
    radius = scene.particles.discs[0].radius

    def build(**options):
        particles = attrs.evolve(scene.particles, gravity=(0.0, -9.81))
        return Simulation(scene.evolve(particles=particles,
                                       coupling=attrs.evolve(scene.coupling, options={"buoyancy": "explicit",
                                                                                      **options})))

    with pytest.raises(SceneError, match="hydrodynamic_reduction") as error:
        build(hydrodynamic_reduction=radius)
    assert "disc 0" in error.value.rule
    for ratio in (0.0, 1.2):
        with pytest.raises(SceneError, match="hydrodynamic_ratio"):
            build(hydrodynamic_ratio=ratio)
    with pytest.raises(SceneError, match="hydrodynamic_reduction"):
        build(hydrodynamic_reduction=-1e-4)
    sim = build(hydrodynamic_ratio=0.7)
    weight = scene.fluid.density * math.pi * radius**2 * 9.81
    assert sim.coupler.buoyancy[0, 1] == pytest.approx(weight, rel=1e-12)
    assert sim.coupler.solid_fraction().sum() * scene.fluid.dx**2 == pytest.approx(math.pi * (0.7 * radius)**2,
                                                                                   rel=1e-12)
