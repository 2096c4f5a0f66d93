"""The lbm_bgk component: registration, scene errors, conservation, divergence guard, coupling contract."""


import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid2d_core import DivergenceError, SceneError, Simulation
from hybrid2d_core.protocols import FluidSolver, SupportsPartialSaturation
from hybrid2d_core.registry import default_registry
from hybrid2d_lbm_bgk import kernels
from hybrid2d_lbm_bgk.lattice import OPPOSITE, VELOCITIES, equilibrium

from .conftest import lattice_scene, oracle_collide, oracle_solid_term

WALLS = ("bounce_back", {"sides": ["west", "east", "south", "north"]})


def test_registered_components():
    registry = default_registry()
    record = registry.get("fluid", "lbm_bgk")
    assert "partially_saturated_cells" in record.capabilities
    for name in ("bounce_back", "moving_wall", "zou_he_velocity", "zou_he_pressure", "outflow", "obstacle"):
        assert name in registry.names("boundary")
    for name in ("fields", "line_probe", "mass_flux", "obstacle_forces"):
        assert name in registry.names("observer")


def test_fluid_implements_the_protocols():
    sim = Simulation(lattice_scene(6, 5, 0.8, periodic=(True, True)))
    assert isinstance(sim.fluid, FluidSolver)
    assert isinstance(sim.fluid, SupportsPartialSaturation)
    fields = sim.fluid.fields()
    for key in ("density", "pressure", "velocity_x", "velocity_y", "solid"):
        assert fields[key].shape == (5, 6)


@pytest.mark.parametrize("scene_kwargs, field, fragment", [
    (dict(periodic=(True, False), boundaries=[("bounce_back", {"sides": ["south"]})]), "fluid.boundaries",
     "north"),
    (dict(periodic=(True, True), boundaries=[("bounce_back", {"sides": ["south"]})]), "bounce_back", "periodic"),
    (dict(periodic=(True, False), boundaries=[("bounce_back", {"sides": ["south", "north"]}),
                                              ("moving_wall", {"side": "north", "velocity": [0.01, 0]})]),
     "moving_wall", "already"),
    (dict(periodic=(True, False), boundaries=[("bounce_back", {"sides": ["south"]}),
                                              ("moving_wall", {"side": "north", "velocity": [0.5, 0]})]),
     "velocity", "Mach"),
    (dict(periodic=(True, False), boundaries=[("bounce_back", {"sides": ["south"]}),
                                              ("moving_wall", {"side": "north", "velocity": [0, 0.01]})]),
     "velocity", "normal component"),
    (dict(boundaries=[("zou_he_velocity", {"side": "west", "velocity": [0.01, 0]}),
                      ("zou_he_pressure", {"side": "south", "density": 1.0}),
                      ("bounce_back", {"sides": ["east", "north"]})]), "fluid.boundaries", "corner"),
    (dict(boundaries=[("zou_he_velocity", {"side": "west", "profile": "parabolic"}),
                      ("zou_he_pressure", {"side": "east", "density": 1.0}),
                      ("bounce_back", {"sides": ["south", "north"]})]), "max_velocity", "finite"),
    (dict(boundaries=[WALLS, ("obstacle", {"name": "c", "shape": "disc", "centre": [50, 50], "radius": 0.1})]),
     "shape", "covers no cell"),
    (dict(boundaries=[WALLS, ("obstacle", {"name": "c", "shape": "disc", "centre": [3, 3], "radii": 1})]),
     "fluid.boundaries[1]", "radii"),
])
def test_bad_scenes_raise_scene_errors_naming_the_problem(scene_kwargs, field, fragment):
    with pytest.raises(SceneError) as info:
        Simulation(lattice_scene(8, 6, 0.8, **scene_kwargs))
    assert field in info.value.field and fragment in str(info.value)


def test_unknown_precision_is_refused():
    with pytest.raises(SceneError, match="precision"):
        Simulation(lattice_scene(4, 4, 0.8, periodic=(True, True), options={"precision": "float16"}))


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), tau=st.floats(0.51, 2.0), ax=st.floats(-1e-3, 1e-3),
       ay=st.floats(-1e-3, 1e-3), forced=st.booleans())
def test_collision_conserves_mass_and_gives_momentum_f(seed, tau, ax, ay, forced):
    """BGK conserves mass; with Guo forcing the momentum changes by exactly F = rho a (Guo et al. 2002)."""
    rng = np.random.default_rng(seed)
    f = equilibrium(1 + 0.2 * rng.random(), *(0.1 * (rng.random(2) - 0.5))) * (1 + 0.1 * (rng.random(9) - 0.5))
    g, rho, ux, uy = kernels.collide_bgk(*f, kernels.BGKRates(1.0 / tau), (ax, ay, 0.0, 0.0) if forced else None)
    g = np.array(g)
    assert g.sum() == pytest.approx(f.sum(), rel=1e-14, abs=0)
    force = rho * np.array([ax, ay]) if forced else np.zeros(2)
    np.testing.assert_allclose(VELOCITIES.T @ g, VELOCITIES.T @ f + force, rtol=0, atol=2e-15)
    np.testing.assert_allclose(g, oracle_collide(f, tau, force if forced else None), rtol=0, atol=1e-15)


def test_closed_box_keeps_its_mass_over_10000_steps():
    """Halfway bounce-back conserves mass link by link: only round-off may change it (float64: < 1e-12)."""
    n = 24
    sim = Simulation(lattice_scene(n, n, 0.6, boundaries=[WALLS], steps=10_000))
    x, y = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    u = 0.05 * np.stack([np.sin(2 * np.pi * x) * np.cos(np.pi * y), -np.cos(np.pi * x) * np.sin(2 * np.pi * y)])
    sim.fluid.set_equilibrium(1.0 + 0.01 * x, u)
    before = sim.fluid.total_mass()
    sim.advance(10_000)
    assert abs(sim.fluid.total_mass() / before - 1) < 1e-12


def test_unstable_scene_ends_with_divergence_error(tmp_path):
    """tau close to 1/2 with a strong shear layer blows up; the guard stops it before NaN reaches the output."""
    scene = lattice_scene(32, 32, 0.5005, periodic=(True, True), steps=20_000, check_every=50,
                          outputs=[("fields", 100, {})])
    sim = Simulation(scene)
    y = (np.arange(32) + 0.5) / 32
    ux = np.where(np.abs(y - 0.5) < 0.25, 0.15, -0.15)[:, None] * np.ones((1, 32))
    uy = 0.01 * np.sin(2 * np.pi * (np.arange(32) + 0.5) / 32)[None, :] * np.ones((32, 1))
    sim.fluid.set_equilibrium(1.0, np.stack([ux, uy]))
    with pytest.raises(DivergenceError) as info:
        sim.run(output=tmp_path / "out.nc")
    assert "cell (x=" in info.value.where
    import xarray as xr

    recorded = xr.open_dataset(tmp_path / "out.nc", group="fields")
    assert np.isfinite(recorded.velocity_x.values).all()


@pytest.mark.parametrize("operator, with_field", [("noble", False), ("superposition", False), ("noble", True)])
def test_partial_saturation_contract_next_to_a_wall_and_inside(operator, with_field):
    """On the coupled cells the step stores f* = g - B (g - f) + B Omega^S of what streaming brought (bounce-back
    next to a wall), records the momentum the solid receives, and fields() reports the rho and u of the fluid's
    collision there (recovered from f*, B, the force and the exchange); the other cells are what the fluid alone
    makes of the same state. The force: the uniform acceleration, plus a per-cell force field."""
    tau = 0.7
    scene = lattice_scene(10, 8, tau, periodic=(True, False), body_acceleration=(1e-4, 0.0),
                          boundaries=[("bounce_back", {"sides": ["south", "north"]})])
    coupled, alone = Simulation(scene).fluid, Simulation(scene).fluid
    rng = np.random.default_rng(8)
    start = 0.02 * rng.random((2, 8, 10))
    coupled.set_equilibrium(1.0, start)
    alone.set_equilibrium(1.0, start)
    field = rng.normal(scale=1e-4, size=(2, 8, 10)) if with_field else np.zeros((2, 8, 10))
    if with_field:
        for fluid in (coupled, alone):
            fluid.set_force_field(fluid.units.to_si(field, "force_density"))
    cells = np.array([3, 10 * 4 + 5, 10 * 7 + 9])  # south wall row, interior, north wall row
    weight, velocity = np.array([0.4, 1.0, 0.7]), 0.01 * rng.random((2, 3))
    coupled.set_coupled_cells(cells, weight, velocity, operator)
    before = coupled.f.reshape(9, -1).copy()
    coupled.step()
    alone.step()
    y, x = np.divmod(cells, 10)
    pre = np.stack([before[i, ((y - VELOCITIES[i, 1]) % 8) * 10 + (x - VELOCITIES[i, 0]) % 10] for i in range(9)])
    for k, through_the_wall in ((0, (2, 5, 6)), (2, (4, 7, 8))):  # halfway bounce-back: f_i = f*_opp(i)
        for i in through_the_wall:
            pre[i, k] = before[OPPOSITE[i], cells[k]]
    rho = pre.sum(axis=0)
    force = np.stack([rho * 1e-4, np.zeros(3)]) + field.reshape(2, -1)[:, cells]
    want, exchange, rho, u = oracle_solid_term(pre, oracle_collide(pre, tau, force), weight, velocity, operator,
                                               tau, force)
    np.testing.assert_allclose(coupled.f.reshape(9, -1)[:, cells], want, atol=1e-15)
    np.testing.assert_allclose(coupled.coupled_exchange(), exchange, atol=1e-16)
    others = np.setdiff1d(np.arange(80), cells)
    np.testing.assert_array_equal(coupled.f.reshape(9, -1)[:, others], alone.f.reshape(9, -1)[:, others])
    fields = coupled.fields()
    np.testing.assert_allclose(fields["density"].ravel()[cells], rho, rtol=1e-15)
    np.testing.assert_allclose(fields["velocity_x"].ravel()[cells], u[0], atol=1e-16)
    np.testing.assert_allclose(fields["velocity_y"].ravel()[cells], u[1], atol=1e-16)


@pytest.mark.parametrize("bad", [-1, 80])
def test_coupled_cells_outside_the_lattice_are_refused_by_name(bad):
    """A coupled cell outside the 10 x 8 lattice: one ValueError naming the cell and the range."""
    fluid = Simulation(lattice_scene(10, 8, 0.7, periodic=(True, True))).fluid
    with pytest.raises(ValueError, match=rf"coupled cell {bad} lies outside the lattice.*\[0, 80\)"):
        fluid.set_coupled_cells(np.array([11, bad]), np.ones(2), np.zeros((2, 2)), "noble")


def test_fields_are_si_and_consistent_with_units():
    """A uniform flow at 0.2 mm/s in SI units (dx = 1 mm, water, tau 0.8: dt = 0.1 s, lattice speed 0.02)
    comes back in m/s and kg/m^3."""
    from hybrid2d_core import Domain, Fluid, Run, Scene

    scene = Scene(domain=Domain(size=(0.016, 0.008), periodic=(True, True)), run=Run(steps=10),
                  fluid=Fluid(density=1000.0, viscosity=1e-6, dx=1e-3, tau=0.8, initial_velocity=(2e-4, 0.0)))
    sim = Simulation(scene)
    sim.advance(10)
    fields = sim.fluid.fields()
    np.testing.assert_allclose(fields["velocity_x"], 2e-4, rtol=1e-12)
    np.testing.assert_allclose(fields["density"], 1000.0, rtol=1e-12)
    np.testing.assert_allclose(fields["pressure"], 0.0, atol=1e-9)
    assert sim.fluid.dt == pytest.approx((0.8 - 0.5) / 3 * 1e-3**2 / 1e-6)


def test_float32_runs_and_agrees_with_float64():
    def run(precision):
        scene = lattice_scene(16, 16, 0.8, periodic=(True, True), options={"precision": precision})
        sim = Simulation(scene)
        x = (np.arange(16) + 0.5) / 16
        sim.fluid.set_equilibrium(1.0, np.stack([0.05 * np.sin(2 * np.pi * x)[None, :] * np.ones((16, 1)),
                                                 np.zeros((16, 16))]))
        sim.advance(50)
        return sim.fluid.fields()["velocity_x"], sim.fluid.f.dtype

    u64, d64 = run("float64")
    u32, d32 = run("float32")
    assert d64 == np.float64 and d32 == np.float32
    np.testing.assert_allclose(u32, u64, atol=1e-6)  # float32 round-off on populations of order 0.1


def test_observers_write_si_records_to_netcdf(tmp_path):
    """All four observers through Simulation.run into a netCDF file: dims, units, and values that agree with
    the fluid (mass flux = sum rho u dx; drag of a symmetric obstacle in a symmetric flow has no lift)."""
    import xarray as xr

    scene = lattice_scene(40, 12, 0.8, periodic=(True, False), body_acceleration=(1e-5, 0.0), steps=200,
                          reference_velocity=0.01, reference_length=4.0,
                          boundaries=[("bounce_back", {"sides": ["south", "north"]}),
                                      ("obstacle", {"name": "disc", "shape": "disc", "centre": [20, 6],
                                                    "radius": 2})],
                          outputs=[("fields", 100, {}), ("line_probe", 50, {"x": 30.0}),
                                   ("mass_flux", 50, {"x": [5.0, 35.0]}), ("obstacle_forces", 10, {})])
    sim = Simulation(scene)
    results = sim.run(output=tmp_path / "run.nc")
    fields = xr.open_dataset(tmp_path / "run.nc", group="fields")
    assert fields.velocity_x.dims == ("time", "y", "x") and fields.velocity_x.units == "m s-1"
    assert fields.sizes["time"] == 3 and int(fields.solid.isel(time=-1).sum()) == int(sim.fluid.solid.sum())
    probe = results["line_probe"]
    np.testing.assert_allclose(probe.velocity_x.isel(time=-1), sim.fluid.fields()["velocity_x"][:, 30])
    flux = results["mass_flux"].mass_flux.isel(time=-1).values
    f = sim.fluid.fields()
    np.testing.assert_allclose(flux, (f["density"] * f["velocity_x"]).sum(axis=0)[[5, 35]], rtol=1e-12)
    forces = results["obstacle_forces"]
    assert forces.drag.units == "N m-1"
    drag = float(forces.drag.isel(time=-1, obstacle=0))
    assert drag > 0 and abs(float(forces.lift.isel(time=-1, obstacle=0))) < 1e-6 * drag
    np.testing.assert_allclose(forces.drag_coefficient.isel(time=-1, obstacle=0), 2 * drag / (0.01**2 * 4.0))


def test_initial_fields_from_a_fields_output(tmp_path):
    """A run started from the last record of another run's "fields" output begins with exactly those fields
    (equilibrium at the recorded density and velocity reproduces both to round-off, 1e-12)."""
    import xarray as xr

    walls = ("bounce_back", {"sides": ["south", "north"]})
    first = lattice_scene(24, 12, 0.8, periodic=(True, False), boundaries=[walls], steps=300,
                          body_acceleration=(2e-5, 0.0), outputs=[("fields", 150, {})])
    Simulation(first).run(output=tmp_path / "first.nc")
    recorded = xr.open_dataset(tmp_path / "first.nc", group="fields").isel(time=-1)
    second = lattice_scene(24, 12, 0.8, periodic=(True, False), boundaries=[walls],
                           options={"initial_fields": str(tmp_path / "first.nc")})
    fields = Simulation(second).fluid.fields()
    for name in ("density", "velocity_x", "velocity_y"):
        np.testing.assert_allclose(fields[name], recorded[name].values, rtol=0, atol=1e-12)
    assert recorded.velocity_x.values.max() > 1e-3  # a developed flow, not the rest state


@pytest.mark.parametrize("problem, message", [("missing", "readable netCDF"), ("shape", "shape"),
                                              ("variable", "has no")])
def test_initial_fields_refused_with_the_key_named(tmp_path, problem, message):
    import xarray as xr

    path = tmp_path / "start.nc"
    ny, nx = (12, 24) if problem != "shape" else (10, 24)
    data = xr.Dataset({"density": (("y", "x"), np.ones((ny, nx))), "velocity_x": (("y", "x"), np.zeros((ny, nx)))})
    if problem != "variable":
        data["velocity_y"] = (("y", "x"), np.zeros((ny, nx)))
    if problem != "missing":
        data.to_netcdf(path, group="fields")
    scene = lattice_scene(24, 12, 0.8, periodic=(True, True), options={"initial_fields": str(path)})
    with pytest.raises(SceneError, match=message) as info:
        Simulation(scene)
    assert info.value.field == "fluid.options.initial_fields"
