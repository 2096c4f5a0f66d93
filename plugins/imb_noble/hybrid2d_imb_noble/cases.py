"""Scenes of the coupled validation cases and of the thesis's coupled examples, in SI units, built from
lattice-unit choices (cells per diameter, tau, lattice velocity) so that each case states its resolution. Used by
tests/imb_noble, examples/ and benchmarks/. Import-light (hybrid2d_core scene classes only)."""

from __future__ import annotations

import math

from hybrid2d_core import (BoundarySpec, BoxSide, Coupling, Disc, Domain, Fluid, Material, OutputSpec, Particles,
                           Run, Scene, SteadyState)

#: A soft material for discs that never touch anything: its critical DEM step is far above the fluid step, so
#: the scheduler runs one DEM substep per fluid step (contacts are not what these cases test).
SOFT = Material("default", normal_stiffness=1e-3, shear_stiffness=5e-4)


def lattice_units(dx: float, viscosity: float, tau: float) -> float:
    """The fluid time step [s] of spacing dx [m], kinematic viscosity [m^2/s] and relaxation time tau."""
    return (tau - 0.5) * dx * dx / (3.0 * viscosity)


#: The fluid of the fixed-disc drag cases: TRT at its default magic parameter, with which the coupler's solid term
#: for fixed discs gives a drag that does not move with tau (docs/imb_noble.md).
COUPLED_FLUID = "lbm_trt"


def periodic_box(cells=(32, 24), *, disc_cells=8.6, centre=(0.35, 0.53), fluid_velocity=(-1e-2, 5e-3),
                 disc_velocity=(3e-2, -1e-2), spin=2e-3, density_ratio=1.3, tau=0.6, steps=10_000, outputs=()):
    """A fully periodic box (lattice units scaled to dx = 1 mm, water) with one free disc and no external force.
    Velocities are in lattice units (cells per step), the centre a fraction of the box."""
    dx, nu, rho = 1e-3, 1e-6, 1000.0
    dt = lattice_units(dx, nu, tau)
    c = dx / dt
    size = (cells[0] * dx, cells[1] * dx)
    disc = Disc(position=(centre[0] * size[0], centre[1] * size[1]), radius=0.5 * disc_cells * dx,
                density=density_ratio * rho, velocity=(disc_velocity[0] * c, disc_velocity[1] * c), spin=spin / dt)
    return Scene(domain=Domain(size=size, periodic=(True, True)), run=Run(steps=steps, check_every=1000),
                 fluid=Fluid(density=rho, viscosity=nu, dx=dx, tau=tau,
                             initial_velocity=(fluid_velocity[0] * c, fluid_velocity[1] * c)),
                 particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0)),
                 coupling=Coupling(), outputs=tuple(outputs))


def dragged_disc(*, local_damping=0.0, diameter_cells=12, cells=(200, 60), velocity=0.05, tau=0.8,
                 density_ratio=2.0, steps=4000, every=50):
    """The thesis's section 4.6: a free disc at rest in a periodic stream of uniform velocity (lattice units),
    no gravity. Momentum is shared between fluid and disc: both end at the common velocity."""
    dx, nu, rho = 1e-3, 1e-6, 1000.0
    dt = lattice_units(dx, nu, tau)
    size = (cells[0] * dx, cells[1] * dx)
    disc = Disc(position=(0.25 * size[0], 0.5 * size[1]), radius=0.5 * diameter_cells * dx,
                density=density_ratio * rho)
    return Scene(domain=Domain(size=size, periodic=(True, True)), run=Run(steps=steps),
                 fluid=Fluid(density=rho, viscosity=nu, dx=dx, tau=tau, initial_velocity=(velocity * dx / dt, 0.0)),
                 particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0),
                                     local_damping=local_damping),
                 coupling=Coupling(),
                 outputs=(OutputSpec("particles", every=every), OutputSpec("hydrodynamic_load", every=every)))


# ---------------------------------------------------------------------------------- Schaefer & Turek 2D-1
#: Schaefer & Turek (1996), test case 2D-1: channel 2.2 m x 0.41 m, cylinder D = 0.1 m centred at (0.2, 0.2),
#: parabolic inflow with U_max = 0.3 m/s (mean 0.2 m/s), nu = 1e-3 m^2/s, rho = 1 kg/m^3: Re = 20.
#: Their reference interval for Cd = 2 F_x / (rho U_mean^2 D) is [5.57, 5.59], for Cl [0.0104, 0.0110].
TUREK_CD = (5.57, 5.59)
TUREK_CL = (0.0104, 0.0110)


def turek_channel(diameter_cells: int, *, coupled: bool, max_velocity_lattice: float = 0.05,
                  flow_throughs: float = 2.0, every: int = 100, solver: str = "lbm_bgk",
                  steady: SteadyState | None = None) -> Scene:
    """The 2D-1 channel with the cylinder as an imb_noble fixed disc (``coupled``) or as the lbm_bgk bounce-back
    obstacle, in the fluid ``solver``. The lattice velocity of U_max is held, so tau grows with the resolution
    (acoustic scaling). The Zou-He inlet and outlet act at the first and last cell centres, which are the
    benchmark's inflow (x = 0) and outflow (x = 2.2 m) sections, as in lbm_bgk's ``cases.schafer_turek``: the
    lattice is one cell longer than 2.2 m and the scene's x is the benchmark's plus half a cell. ``flow_throughs``
    times 2.2 m / U_mean is the run's length (its limit, with a ``steady`` criterion)."""
    height, diameter = 0.41, 0.1
    u_max, nu, rho = 0.3, 1e-3, 1.0
    dx = diameter / diameter_cells
    length, centre = 2.2 + dx, (0.2 + 0.5 * dx, 0.2)
    dt = max_velocity_lattice * dx / u_max
    steps = int(round(flow_throughs * 2.2 / (2 * u_max / 3) / dt))
    boundaries = [BoundarySpec("bounce_back", {"sides": ["south", "north"]}),
                  BoundarySpec("zou_he_velocity", {"side": "west", "profile": "parabolic", "max_velocity": u_max}),
                  BoundarySpec("zou_he_pressure", {"side": "east", "density": rho})]
    outputs = []
    if not coupled:
        boundaries.append(BoundarySpec("obstacle", {"name": "cylinder", "shape": "disc", "centre": list(centre),
                                                    "radius": diameter / 2}))
    fluid = Fluid(density=rho, viscosity=nu, dx=dx, dt=dt, reference_velocity=2 * u_max / 3, solver=solver,
                  reference_length=diameter, boundaries=tuple(boundaries))
    scene = Scene(name=f"turek-2D-1-d{diameter_cells}-{'imb' if coupled else 'bounce-back'}",
                  domain=Domain(size=(length, height)), run=Run(steps=steps, check_every=500, steady=steady),
                  fluid=fluid,
                  outputs=tuple(outputs))
    if coupled:
        disc = Disc(position=centre, radius=diameter / 2, density=1000.0, fixed=True)
        scene = scene.evolve(particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0)),
                             coupling=Coupling())
    return scene


# ------------------------------------------------------------------------------------------------- settling
def faxen_coefficient(a_over_h: float) -> float:
    """lambda = F / (mu U) of a cylinder of radius a moving along the midline between two plane walls 2 h apart
    in Stokes flow (Faxen 1946; Happel & Brenner 1965, section 7-4): 4 pi / (ln(h/a) - 0.9157 + 1.7244 k^2
    - 1.7302 k^4 + 2.4056 k^6 - 4.5913 k^8), k = a / h."""
    k = a_over_h
    return 4 * math.pi / (math.log(1 / k) - 0.9157 + 1.7244 * k**2 - 1.7302 * k**4 + 2.4056 * k**6
                          - 4.5913 * k**8)


#: The settling case: a disc of d = 1 mm, density ratio 1.5, in water between walls 4 d apart (a / h = 1/4),
#: in a closed box 20 d high, released at rest 17 d above the bottom. Gravity is set so that Faxen's Stokes drag
#: gives a terminal Reynolds number of 1. The flow across the gaps between disc and walls develops over
#: gap^2 / nu = 2.25 s, 25 Stokes relaxation times, so a run needs about 80 of them; the disc then falls 7 d.
SETTLING = dict(diameter=1e-3, density_ratio=1.5, width_diameters=4, height_diameters=20, release_diameters=17,
                reynolds=1.0, viscosity=1e-6, density=1000.0, tau=1.0)


def settling_terminal_velocity(case=SETTLING) -> float:
    """Faxen's terminal velocity [m/s] of the settling case: (rho_s - rho_f) g pi a^2 = lambda mu U."""
    return case["reynolds"] * case["viscosity"] / case["diameter"]


def settling_gravity(case=SETTLING) -> float:
    a = case["diameter"] / 2
    mu = case["viscosity"] * case["density"]
    lam = faxen_coefficient(a / (case["width_diameters"] * case["diameter"] / 2))
    return settling_terminal_velocity(case) * lam * mu / ((case["density_ratio"] - 1) * case["density"]
                                                          * math.pi * a * a)


def settling_scene(diameter_cells: int, *, relaxation_times: float = 80.0, case=SETTLING, every: int = 20) -> Scene:
    """The settling case at ``diameter_cells`` cells per diameter (tau fixed: diffusive scaling), run for
    ``relaxation_times`` times the Stokes relaxation time (m + m_added) / (lambda mu). The fluid carries no
    gravity: the coupler adds the Archimedes force (buoyancy = "auto")."""
    d = case["diameter"]
    dx = d / diameter_cells
    nu, rho = case["viscosity"], case["density"]
    dt = lattice_units(dx, nu, case["tau"])
    width, height = case["width_diameters"] * d, case["height_diameters"] * d
    a = d / 2
    lam = faxen_coefficient(a / (width / 2))
    mass = case["density_ratio"] * rho * math.pi * a * a
    relaxation = (mass + rho * math.pi * a * a) / (lam * rho * nu)
    steps = int(math.ceil(relaxation_times * relaxation / dt))
    disc = Disc(position=(width / 2, case["release_diameters"] * d), radius=a, density=case["density_ratio"] * rho)
    walls = tuple(BoxSide(side) for side in ("west", "east", "south", "north"))
    return Scene(name=f"settling-d{diameter_cells}", domain=Domain(size=(width, height)),
                 run=Run(steps=steps, check_every=500),
                 fluid=Fluid(density=rho, viscosity=nu, dx=dx, dt=dt,
                             boundaries=(BoundarySpec("bounce_back", {"sides": ["west", "east", "south", "north"]}),)),
                 particles=Particles(discs=(disc,), materials=(SOFT,), box=walls, gravity=(0.0, -settling_gravity(case))),
                 coupling=Coupling(),
                 outputs=(OutputSpec("particles", every=every), OutputSpec("hydrodynamic_load", every=every)))


def settled_velocity(scene: Scene, case=SETTLING, window: float = 0.4) -> float:
    """Run a :func:`settling_scene` ``scene`` (of the case ``case``) and return its terminal velocity over
    Faxen's: the fall over the last ``window`` of the run divided by the time, so that the ripple of the disc
    crossing cells averages out."""
    from hybrid2d_core.scheduler import Simulation

    sim = Simulation(scene)
    steps = scene.run.steps
    first = int(round((1 - window) * steps))
    sim.advance(first)
    start, then = sim.particles.state()["position"][0, 1], sim.time
    sim.advance(steps - first)
    fall = start - sim.particles.state()["position"][0, 1]
    return fall / (sim.time - then) / settling_terminal_velocity(case)


# ------------------------------------------------------------------------------- the thesis's periodic drag
def white_cylinder_cd(reynolds: float) -> float:
    """White's (1991, Eq. 3-225) fit for an isolated cylinder, Cd = 1 + 10 Re^(-2/3) (1 < Re < 2e5)."""
    return 1.0 + 10.0 * reynolds ** (-2.0 / 3.0)


def white_sphere_cd(reynolds: float) -> float:
    """White's (1991) sphere correlation, the thesis's Eq. 3.4: 24/Re + 6/(1 + sqrt(Re)) + 0.4."""
    return 24.0 / reynolds + 6.0 / (1.0 + math.sqrt(reynolds)) + 0.4


def periodic_array(reynolds: float, *, coupled: bool, diameter_cells: int = 12, cells=(500, 100),
                   velocity: float = 0.05, flow_lengths: float = 0.8, drag_coefficient: float | None = None,
                   steady: SteadyState | None = None) -> Scene:
    """EROSION.CPP's set-up made explicit: a disc of d = 12 cells (the thesis's radius 100/20 + 1 = 6) in a
    500 x 100 lattice periodic in x and y, i.e. a rectangular array of cylinders 500 cells apart along the flow
    and 100 across. The thesis starts a uniform stream and lets it decay; here a body force drives it, chosen so
    that a drag coefficient ``drag_coefficient`` (default: an isolated cylinder's, White's fit) would balance it
    at the target Reynolds number, and the fluid starts at that velocity. The disc is an imb_noble fixed disc
    (``coupled``) or the lbm_bgk bounce-back obstacle. Lattice velocity ``velocity``; the run lasts
    ``flow_lengths`` times the box length (the limit, with a ``steady`` criterion)."""
    dx, rho = 1e-3, 1000.0
    d_si = diameter_cells * dx
    dt = 1e-2  # with u_lat = velocity: U = velocity dx / dt
    u_si = velocity * dx / dt
    nu = u_si * d_si / reynolds
    size = (cells[0] * dx, cells[1] * dx)
    area = size[0] * size[1] - math.pi * (d_si / 2) ** 2
    cd = white_cylinder_cd(reynolds) if drag_coefficient is None else drag_coefficient
    drag_guess = 0.5 * cd * rho * u_si**2 * d_si
    centre = (0.5 * size[1], 0.5 * size[1])
    boundaries = () if coupled else (BoundarySpec("obstacle", {"name": "cylinder", "shape": "disc",
                                                               "centre": list(centre), "radius": d_si / 2}),)
    steps = int(math.ceil(flow_lengths * cells[0] / velocity))
    fluid = Fluid(density=rho, viscosity=nu, dx=dx, dt=dt, initial_velocity=(u_si, 0.0),
                  body_acceleration=(drag_guess / (rho * area), 0.0), reference_velocity=u_si,
                  reference_length=d_si, boundaries=boundaries)
    scene = Scene(name=f"periodic-array-Re{reynolds:g}-{'imb' if coupled else 'bounce-back'}",
                  domain=Domain(size=size, periodic=(True, True)),
                  run=Run(steps=steps, check_every=500, steady=steady),
                  fluid=fluid)
    if coupled:
        disc = Disc(position=centre, radius=d_si / 2, density=2 * rho, fixed=True)
        scene = scene.evolve(particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0)),
                             coupling=Coupling())
    return scene


def drag_and_velocity(sim) -> tuple[float, float]:
    """The disc's drag [N/m] and the mean fluid velocity over the fluid cells [m/s] of a periodic_array run."""
    if sim.coupler is not None:
        drag = float(sim.coupler.force[0, 0])
    else:
        drag = sim.fluid.obstacle_forces()["cylinder"][0]
    fields = sim.fluid.fields()
    fluid = fields["solid"] == 0
    return drag, float(fields["velocity_x"][fluid].mean())


def thesis_drag_coefficient(sim, drag: float, velocity: float) -> float:
    """The thesis's Eq. 3.3, Cd = 8 F / (rho U^2 pi d^2) (a sphere's projected area), applied as the thesis does
    to a force per unit length in lattice units (d in cells, rho = 1): not dimensionless; the cylinder's Cd
    times 4 / (pi d)."""
    units, fluid = sim.fluid.units, sim.scene.fluid
    lattice_d = fluid.reference_length / fluid.dx
    return (8 * units.to_lattice(drag, "force_per_depth")
            / (units.to_lattice(velocity, "velocity") ** 2 * math.pi * lattice_d**2))


def periodic_array_drag(scene, samples: int = 10):
    """Run a :func:`periodic_array` scene and return ((Re, Cd, drag [N/m], U [m/s]), simulation), the four
    averaged over the second half of the run (the start's pressure waves carry +-2 % on the load), with U the mean
    fluid velocity, Re = U d / nu and Cd = 2 F / (rho U^2 d) per unit length."""
    from hybrid2d_core.scheduler import Simulation

    sim = Simulation(scene)
    d, nu, rho = scene.fluid.reference_length, scene.fluid.viscosity, scene.fluid.density
    rows = []
    for _ in range(samples):
        sim.advance(sim.total_steps // samples)
        drag, velocity = drag_and_velocity(sim)
        rows.append((velocity * d / nu, 2 * drag / (rho * velocity**2 * d), drag, velocity))
    kept = rows[samples // 2:]
    return tuple(sum(column) / len(kept) for column in zip(*kept)), sim


#: The steady state of the periodic array: the mean velocity changes by at most 5e-4 (relative) over 5,000 steps.
#: The mean flow relaxes as M dU/dt = F_body - F(U) (M the fluid's mass per unit depth) with the time constant
#: M / (dF/dU), about 10,000 steps at Re = 1 and longer at higher Re (F ~ Cd U^2): a change of 1e-4 per 1,000 steps
#: leaves drag and body force balanced within about 1-2 %, which steady_periodic_array_drag reports. The window
#: spans several shedding periods at Re = 100 (about 1,200 steps): over a window of 1,000 steps the wake's
#: oscillation of U let a run 5 % off its balance pass for steady.
ARRAY_STEADY = SteadyState("mean_velocity", tolerance=5e-4, window=5000)


def steady_periodic_array_drag(reynolds: float, *, coupled: bool, probe_lengths: float = 0.4,
                               limit_lengths: float = 30.0, steady: SteadyState = ARRAY_STEADY,
                               average_steps: int = 5000, sample_every: int = 100):
    """The periodic array of :func:`periodic_array` run to steady state; returns (dict, simulation).

    The mean flow is the slow mode: started off its balance, it takes several of its time constants
    (ARRAY_STEADY) to settle. So a probe run of ``probe_lengths`` box lengths (:func:`periodic_array_drag`)
    first measures the array's Cd near the target Re (scaled to the target with White's fit), and the run proper
    sets its body force from that Cd, so that it starts close to its balance; it stops at ``steady`` or after
    ``limit_lengths`` box lengths. The dict holds Re = U d / nu, Cd = 2 F / (rho U^2 d), F [N/m] and U [m/s]
    (the mean fluid velocity over the fluid cells), averaged over the last ``average_steps`` steps (sampled every
    ``sample_every``: at Re > 47 the disc sheds vortices), ``balance`` = F / F_body (1 at steady state), the
    ``thesis_cd`` (its Eq. 3.3 applied to the force in lattice units, d in cells) and ``steady_state`` with
    ``steady_state_step``, the criterion's outcome."""
    from hybrid2d_core.scheduler import Simulation

    (re_probe, cd_probe, _, _), _ = periodic_array_drag(periodic_array(reynolds, coupled=coupled,
                                                                       flow_lengths=probe_lengths))
    cd_guess = cd_probe * white_cylinder_cd(reynolds) / white_cylinder_cd(re_probe)
    scene = periodic_array(reynolds, coupled=coupled, flow_lengths=limit_lengths, drag_coefficient=cd_guess,
                           steady=steady)
    sim = Simulation(scene)
    samples: list[tuple[float, float]] = []
    while sim.step_count < sim.total_steps and sim.advance(sample_every) == sample_every:
        samples = (samples + [drag_and_velocity(sim)])[-(average_steps // sample_every):]
    fluid = scene.fluid
    drag, velocity = (sum(column) / len(samples) for column in zip(*samples))
    fluid_area = scene.domain.size[0] * scene.domain.size[1] - math.pi * (fluid.reference_length / 2) ** 2
    outcome = sim.steady_state
    return {"re": velocity * fluid.reference_length / fluid.viscosity,
            "cd": 2 * drag / (fluid.density * velocity**2 * fluid.reference_length), "drag": drag,
            "velocity": velocity, "balance": drag / (fluid.density * fluid.body_acceleration[0] * fluid_area),
            "thesis_cd": thesis_drag_coefficient(sim, drag, velocity), "steady_state": outcome["steady_state"],
            "steady_state_step": outcome["steady_state_step"]}, sim


# --------------------------------------------------------------------------- square arrays in Stokes flow
#: Sangani & Acrivos (1982), Table 1 (square arrays): solid fraction c and the dimensionless drag
#: K = F / (mu U), F = G L^2 the force per cylinder and unit length that balances a mean pressure gradient G over
#: a cell of side L, U the superficial velocity (the flux per unit width: the mean of u over the whole cell, zero
#: in the cylinders).
SANGANI_ACRIVOS_SQUARE = {0.05: 15.56, 0.1: 24.83, 0.2: 51.53, 0.3: 102.90, 0.4: 217.89, 0.5: 532.55,
                          0.6: 1763.0, 0.7: 13520.0, 0.75: 126300.0}


def square_array(fraction: float, radius_cells: float, *, tau: float = 0.8, reynolds: float = 0.05,
                 fluid: str = COUPLED_FLUID, fluid_options=None, coupling_options=None, steps: int = 10_000,
                 steady: SteadyState | None = None) -> Scene:
    """A square array of cylinders of solid fraction c = ``fraction``: one fixed disc in a periodic square cell
    of L = round(``radius_cells`` sqrt(pi / c)) cells, its radius r = L sqrt(c / pi) (about ``radius_cells``) so
    that c is exact. Water, dx = 0.1 mm; the fluid, at rest at the start, is driven along +x by a body force g on
    the fluid. Since a body force on the fluid and a mean pressure gradient G = rho g drive the same flow,
    g is chosen so that Sangani & Acrivos's drag K (where tabulated; else the array's K must be given another
    way) gives a Reynolds number 2 r U / nu of ``reynolds`` (Stokes flow). ``steady``: the run's stop criterion
    (the run then lasts at most ``steps``)."""
    dx, nu, rho = 1e-4, 1e-6, 1000.0
    period = int(round(radius_cells * math.sqrt(math.pi / fraction)))
    length = period * dx
    radius = length * math.sqrt(fraction / math.pi)
    superficial = reynolds * nu / (2 * radius)
    gradient = SANGANI_ACRIVOS_SQUARE[fraction] * rho * nu * superficial / length**2  # G = K mu U / L^2
    disc = Disc(position=(length / 2, length / 2), radius=radius, fixed=True)
    return Scene(name=f"square-array-c{fraction:g}-L{period}-tau{tau:g}",
                 domain=Domain(size=(length, length), periodic=(True, True)),
                 run=Run(steps=steps, check_every=1000, steady=steady),
                 fluid=Fluid(density=rho, viscosity=nu, dx=dx, dt=lattice_units(dx, nu, tau), solver=fluid,
                             options=dict(fluid_options or {}), body_acceleration=(gradient / rho, 0.0),
                             reference_velocity=superficial, reference_length=2 * radius),
                 particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0)),
                 coupling=Coupling(options=dict(coupling_options or {})))


def array_drag(sim) -> dict[str, float]:
    """The Stokes drag of a :func:`square_array` run in Sangani & Acrivos's terms: K = F / (mu U) with F = G L^2,
    G = rho g the mean pressure gradient equivalent to the body force g on the fluid, and U the superficial
    velocity, the flux per unit width over L, taken as the mean of u_x over the column of cells at x = 0 (fluid
    only; at steady state every column carries the same flux). Also the force on the disc [N/m] (Simulation's
    hydrodynamic load), which balances the body force on the fluid, G L^2 (1 - c)."""
    scene = sim.scene
    length = scene.domain.size[0]
    rho, nu = scene.fluid.density, scene.fluid.viscosity
    gradient = rho * scene.fluid.body_acceleration[0]
    superficial = float(sim.fluid.fields()["velocity_x"][:, 0].mean())
    return {"K": gradient * length**2 / (rho * nu * superficial), "superficial_velocity": superficial,
            "force": float(sim.hydrodynamic_load()["force"][0, 0]), "pressure_gradient": gradient}
