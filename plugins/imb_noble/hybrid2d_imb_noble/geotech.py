"""Geotechnical scenes on settled beds (hybrid2d_core.beds): the permeability of a bed of fixed discs from Darcy's
law, and its Kozeny-Carman estimate; upward seepage through a bed of free discs against Terzaghi's critical
gradient; the collapse of a column of grains under water. SI units; the lattice is chosen in cells per median
diameter. Used by examples/permeability.py, examples/fluidisation.py, examples/submerged_collapse.py and
tests/imb_noble/test_geotech.py. Import-light (scene classes and numpy only)."""

from __future__ import annotations

import math

import numpy as np
from hybrid2d_core import (BoundarySpec, Coupling, Domain, Fluid, Material, OutputSpec, Particles, Run, Scene,
                           SteadyState, Wall)
from hybrid2d_core.beds import Bed, bed_from_discs, porosity_between
from hybrid2d_core.collapse import collapse_scene, deposit_edge
from hybrid2d_core.errors import SceneError

from .cases import COUPLED_FLUID, SANGANI_ACRIVOS_SQUARE, SOFT, lattice_units

#: Water.
WATER = dict(density=1000.0, viscosity=1e-6)
#: Carman's (1937) Kozeny constant for packed beds; with the specific surface of discs, 4 / d per solid area, the
#: 2D Kozeny-Carman relation reads k = n^3 d^2 / (16 K (1 - n)^2) = n^3 d^2 / (80 (1 - n)^2).
KOZENY_CONSTANT = 5.0


def sauter_diameter(diameters) -> float:
    """The 2D Sauter diameter sum d^2 / sum d: the diameter of equal discs with the same specific surface (perimeter
    per solid area 4 / d)."""
    diameters = np.asarray(diameters, float)
    return float((diameters**2).sum() / diameters.sum())


def kozeny_carman(porosity: float, diameter: float, constant: float = KOZENY_CONSTANT) -> float:
    """k = n^3 d^2 / (16 K (1 - n)^2) [m^2]: Kozeny-Carman for discs (specific surface 4 / d, Carman's K = 5)."""
    return porosity**3 * diameter**2 / (16.0 * constant * (1.0 - porosity) ** 2)


def lattice_spacing(bed: Bed, cells_per_d50: float, scene: str) -> float:
    """The spacing [m] of a lattice periodic across ``bed``: its width over the whole number of cells nearest to
    ``cells_per_d50`` per median diameter. The ``scene`` (its name for the message) needs a bed built periodic."""
    if not bed.periodic:
        raise SceneError("bed.periodic", bed.periodic, f"must be True: the {scene} scene is periodic in x "
                                                       "(build_bed(periodic=True))")
    return bed.width / max(1, round(bed.width * cells_per_d50 / bed.median_diameter()))


def permeability_scene(bed: Bed, ratio: float, *, cells_per_d50: float = 10.0, tau: float = 1.0,
                       reynolds: float = 0.02, clear_layer: float = 0.3, steps: int = 200_000,
                       steady_tolerance: float = 1e-6) -> Scene:
    """Water driven downward through ``bed`` (built periodic in x) of fixed discs seen by the fluid at the
    hydrodynamic ``ratio``, in a domain periodic in x and y: the bed from y = 0 to its surface, then a clear layer
    of ``clear_layer`` x the surface height, through which the flow returns. The lattice spacing is the bed's width
    over the whole number of cells nearest to ``cells_per_d50`` per median diameter. The driving is a body force g
    on the fluid, chosen from the Kozeny-Carman estimate so that the pore Reynolds number q d50 / nu is about
    ``reynolds`` (Darcy's regime); the run stops when the mean velocity changes by less than ``steady_tolerance``
    over 500 steps (or after ``steps``). Outputs: "fields" and "solid_fraction" of the final (steady) state."""
    dx = lattice_spacing(bed, cells_per_d50, "permeability")
    d50 = bed.median_diameter()
    height = math.ceil(bed.surface * (1.0 + clear_layer) / dx) * dx
    nu = WATER["viscosity"]
    seen = fluid_view(bed, ratio)
    estimate = kozeny_carman(seen["porosity"], seen["diameter"])
    superficial = reynolds * nu / d50
    gravity = superficial * nu / estimate  # q = k g / nu
    discs = bed.discs(fixed=True, material=SOFT.name)
    return Scene(name=f"permeability-ratio{ratio:g}",
                 domain=Domain(size=(bed.width, height), periodic=(True, True)),
                 run=Run(steps=steps, check_every=1000, steady=SteadyState("mean_velocity", steady_tolerance, 500)),
                 fluid=Fluid(**WATER, dx=dx, dt=lattice_units(dx, nu, tau), solver=COUPLED_FLUID,
                             body_acceleration=(0.0, -gravity), reference_velocity=superficial,
                             reference_length=d50),
                 particles=Particles(discs=discs, materials=(SOFT,), gravity=(0.0, 0.0)),
                 coupling=Coupling(options={"hydrodynamic_ratio": ratio}),
                 outputs=(OutputSpec("fields", every=steps), OutputSpec("solid_fraction", every=steps)))


def fluid_view(bed: Bed, ratio: float) -> dict[str, float]:
    """What the fluid sees of ``bed`` at the hydrodynamic ``ratio``: the porosity of its bulk window with the
    discs' radii times ratio, and their Sauter diameter times ratio."""
    return {"porosity": porosity_between(bed.position, ratio * bed.radius, bed.width, *bed.window),
            "diameter": ratio * sauter_diameter(bed.diameters)}


def darcy_permeability(scene: Scene, bed: Bed, fields, solid, slab: float | None = None) -> dict[str, float]:
    """Darcy's k = mu q / (rho g - dp/dy) from a steady run of :func:`permeability_scene` (``fields`` the last
    record of the "fields" group, ``solid`` the solid fraction (ny, nx)). q is the superficial velocity, the mean
    of u_y over the rows without solid (the clear layer carries the whole flux as a uniform flow; in covered cells
    the velocity is not the flux's). dp/dy is the slope of a least-squares line through the pressure of the bed's
    bulk window averaged over a sliding slab ``slab`` [m] thick (default two median diameters): the fluid-weighted
    mean pressure of each row, then its running mean over the slab. For an ordered bed a slab of one period
    removes the pressure's periodic part exactly; a line fitted to the rows themselves is off by the first moment
    of that part (3 % of k for a square array of c = 0.5 over four periods)."""
    dx = scene.fluid.dx
    rho, nu = scene.fluid.density, scene.fluid.viscosity
    g = scene.fluid.body_acceleration[1]
    y = (np.arange(solid.shape[0]) + 0.5) * dx
    clear = solid.max(axis=1) == 0.0
    superficial = float(np.asarray(fields["velocity_y"])[clear].mean())
    inside = (y > bed.window[0]) & (y < bed.window[1])
    weight = 1.0 - solid[inside]
    pressure = (np.asarray(fields["pressure"])[inside] * weight).sum(axis=1) / weight.sum(axis=1)
    rows = max(1, round((2.0 * bed.median_diameter() if slab is None else slab) / dx))
    if rows > pressure.size // 2:
        raise SceneError("slab", slab, f"must be at most half the bed's bulk window ({pressure.size * dx:.4g} m)")
    kernel = np.full(rows, 1.0 / rows)
    slope = float(np.polyfit(np.convolve(y[inside], kernel, "valid"), np.convolve(pressure, kernel, "valid"), 1)[0])
    driving = rho * g - slope
    return {"permeability": rho * nu * superficial / driving, "superficial_velocity": superficial,
            "pressure_gradient": slope, "driving_gradient": driving,
            "reynolds": abs(superficial) * bed.median_diameter() / nu}


def square_array_bed(fraction: float, diameter: float, rows: int) -> Bed:
    """The ordered limit of a bed: ``rows`` discs of ``diameter`` [m] stacked in one periodic column of width
    L = diameter sqrt(pi / (4 c)), a square array of solid fraction c = ``fraction``. Its permeability is exact:
    with Sangani & Acrivos's (1982) drag K = F / (mu q) per disc and one disc per L^2, Darcy's law gives
    k = L^2 / K (:func:`square_array_permeability`)."""
    period = diameter * math.sqrt(math.pi / (4.0 * fraction))
    position = np.stack([np.full(rows, 0.5 * period), (np.arange(rows) + 0.5) * period], axis=1)
    return bed_from_discs(position, np.full(rows, 0.5 * diameter), width=period, periodic=True, density=2650.0,
                          material=SOFT)


def square_array_permeability(fraction: float, diameter: float) -> float:
    """k = L^2 / K [m^2] of the square array of :func:`square_array_bed`, K from Sangani & Acrivos (1982)."""
    period = diameter * math.sqrt(math.pi / (4.0 * fraction))
    return period**2 / SANGANI_ACRIVOS_SQUARE[fraction]


# ------------------------------------------------------------------------------------ upward seepage
def critical_gradient(bed: Bed, solid_density: float, fluid_density: float = WATER["density"]) -> float:
    """Terzaghi's critical hydraulic gradient i_c = (1 - n) (rho_s / rho_f - 1) of ``bed`` (its bulk porosity n):
    the gradient at which the upward seepage force per unit volume, i rho_f g, carries the submerged weight
    (1 - n) (rho_s - rho_f) g of the grains."""
    return (1.0 - bed.porosity) * (solid_density / fluid_density - 1.0)


def kozeny_carman_onset(bed: Bed, ratio: float, solid_density: float, gravity: float = 9.81) -> float:
    """The superficial velocity [m/s] at which Darcy's law with the Kozeny-Carman k of what the fluid sees of
    ``bed`` at ``ratio`` reaches Terzaghi's critical gradient: q = k i_c rho_f g / mu. An estimate (Kozeny-Carman
    overestimates the k of these beds, docs/validation/geotech.md), for choosing the velocities of a first run."""
    seen = fluid_view(bed, ratio)
    permeability = kozeny_carman(seen["porosity"], seen["diameter"])
    return permeability * critical_gradient(bed, solid_density) * gravity / WATER["viscosity"]  # rho_f g / mu = g / nu


def seepage_scene(bed: Bed, ratio: float, superficial_velocity: float, *, material: Material,
                  solid_density: float, duration: float, cells_per_d50: float = 10.0, tau: float = 0.6,
                  gap_d50: float = 3.0, gravity: float = 9.81, outputs=()) -> Scene:
    """Water pushed up through ``bed`` of free discs (density ``solid_density``, contacts of ``material``) at the
    superficial velocity ``superficial_velocity`` [m/s]: a domain periodic in x with a Zou-He velocity inlet at the
    floor and a pressure outlet at the top; the bed rests on a DEM wall ``gap_d50`` median diameters above the
    inlet (the fluid passes through it), with 60 % of its height plus six median diameters of clear water above.
    The fluid carries no gravity: the grains have their weight and the explicit Archimedes force (coupler
    buoyancy "auto"), so the fluid's pressure p is the excess pore pressure and the hydraulic gradient is
    i = -dp/dy / (rho_f g). tau = 0.6 by default: the bed's pressure settles with the diffusivity
    k rho_f c^2 / mu of the lattice's artificial sound speed c, and its time to steady state goes as (tau - 1/2)^-2
    (0.04 s for 1-2 x 0.1 mm grains at tau 0.6, 25 times longer at tau 1)."""
    dx = lattice_spacing(bed, cells_per_d50, "seepage")
    d50 = bed.median_diameter()
    floor = math.ceil(gap_d50 * d50 / dx) * dx
    height = math.ceil((floor + 1.6 * bed.surface + 6.0 * d50) / dx) * dx
    nu, rho = WATER["viscosity"], WATER["density"]
    inlet = BoundarySpec("zou_he_velocity", {"side": "south", "velocity": [0.0, superficial_velocity]})
    outlet = BoundarySpec("zou_he_pressure", {"side": "north", "density": rho})
    floor_wall = Wall((-bed.width, floor), (2.0 * bed.width, floor), material.name)  # longer than the period
    return Scene(name=f"seepage-q{superficial_velocity:.4g}",
                 domain=Domain(size=(bed.width, height), periodic=(True, False)),
                 run=Run(duration=duration, check_every=500),
                 fluid=Fluid(**WATER, dx=dx, dt=lattice_units(dx, nu, tau), solver=COUPLED_FLUID,
                             reference_velocity=superficial_velocity, reference_length=d50,
                             boundaries=(inlet, outlet)),
                 particles=Particles(discs=bed.discs(density=solid_density, material=material.name,
                                                     shift=(0.0, floor)),
                                     materials=(material,), walls=(floor_wall,), gravity=(0.0, -gravity)),
                 coupling=Coupling(options={"hydrodynamic_ratio": ratio}), outputs=tuple(outputs))


def seepage_state(sim, bed: Bed) -> dict[str, float]:
    """What a :func:`seepage_scene` run measures at its current step: the pressure drop across the bed, dp [Pa],
    between the mean pressure of the rows between 30 % and 80 % of the gap under the floor and that of the rows
    from one median diameter above the highest disc to two below the outlet; the hydraulic gradient
    i = dp / (rho_f g L) over the bed's height L = bed.surface; dp over the bed's submerged weight per unit width
    (equal to i / i_c); and the mean rise of the discs since the start of the scene, in median diameters."""
    scene = sim.scene
    dx, rho = scene.fluid.dx, scene.fluid.density
    gravity = -scene.particles.gravity[1]
    solid_density = scene.particles.discs[0].density
    floor = scene.particles.walls[0].start[1]
    pressure = np.asarray(sim.fluid.fields()["pressure"])
    y = (np.arange(pressure.shape[0]) + 0.5) * dx
    position = np.asarray(sim.particles.state()["position"])
    d50 = bed.median_diameter()
    top = float((position[:, 1] + bed.radius).max())
    below = pressure[(y > 0.3 * floor) & (y < 0.8 * floor)].mean()
    above = pressure[(y > top + d50) & (y < scene.domain.size[1] - 2.0 * d50)].mean()
    drop = float(below - above)
    weight = (solid_density - rho) * gravity * float((math.pi * bed.radius**2).sum()) / bed.width
    start = np.array([disc.position[1] for disc in scene.particles.discs])
    return {"pressure_drop": drop, "gradient": drop / (rho * gravity * bed.surface),
            "weight_fraction": drop / weight, "rise_d50": float((position[:, 1] - start).mean()) / d50}


def settling_velocity(diameter: float, solid_density: float, viscosity: float, gravity: float = 9.81,
                      fluid_density: float = WATER["density"]) -> float:
    """A grain's velocity scale [m/s]: Stokes's settling velocity (rho_s / rho_f - 1) g d^2 / (18 nu), but at most
    the inertial scale sqrt((rho_s / rho_f - 1) g d) (the lattice's Mach check uses it)."""
    reduced = (solid_density / fluid_density - 1.0) * gravity
    return min(reduced * diameter**2 / (18.0 * viscosity), math.sqrt(reduced * diameter))


def submerged_collapse_scene(column: Bed, *, material: Material, solid_density: float, duration: float,
                             viscosity: float = 1e-5, ratio: float = 0.8, cells_per_d50: float = 8.0,
                             tau: float = 0.6, water_above: float = 1.0, gravity: float = 9.81,
                             outputs=()) -> Scene:
    """The dry column collapse of hybrid2d_core.collapse.collapse_scene (the column against the west wall on a
    floor of fixed discs) under a liquid of kinematic ``viscosity`` [m^2/s] (default 1e-5, ten times water's, as
    the water-glycerol mixtures of Rondon, Pouliquen & Aussillous 2011), filling the box to ``water_above`` column
    heights above the column: bounce-back on the west, east and south sides, a pressure outlet on the north. The
    lattice has ``cells_per_d50`` cells per median diameter and relaxation time ``tau``; imb_noble sees the discs
    at the hydrodynamic ``ratio``. As in :func:`seepage_scene` the liquid carries no gravity: the grains have their
    weight and the explicit Archimedes force, so the fluid's pressure is the excess pore pressure."""
    dry = collapse_scene(column, material=material, density=solid_density, gravity=gravity)
    d50 = column.median_diameter()
    dx = d50 / cells_per_d50
    top = float((column.position[:, 1] + column.radius).max()) + d50  # the column raised onto the floor
    length = math.ceil(dry.domain.size[0] / dx) * dx
    height = math.ceil(top * (1.0 + water_above) / dx) * dx
    walls = BoundarySpec("bounce_back", {"sides": ["west", "east", "south"]})
    outlet = BoundarySpec("zou_he_pressure", {"side": "north", "density": WATER["density"]})
    speed = settling_velocity(d50, solid_density, viscosity, gravity)
    return dry.evolve(name=f"submerged column collapse ({column.porosity:.3f} porosity)",
                      domain=Domain(size=(length, height)), run=Run(duration=duration, check_every=500),
                      fluid=Fluid(density=WATER["density"], viscosity=viscosity, dx=dx,
                                  dt=lattice_units(dx, viscosity, tau), solver=COUPLED_FLUID,
                                  reference_velocity=speed, reference_length=d50, boundaries=(walls, outlet)),
                      coupling=Coupling(options={"hydrodynamic_ratio": ratio}), outputs=tuple(outputs))


def submerged_collapse_state(sim, column: Bed) -> dict[str, float]:
    """What a :func:`submerged_collapse_scene` run measures at its current step: the run-out ratio
    (L_f - L_i) / L_i of the deposit (hybrid2d_core.collapse.deposit_edge, from the floor's top), and the excess
    pore pressure under the column: the mean fluid pressure [Pa] over the window from the back wall to 0.6 L_i
    and from 0.1 to 0.3 H_i above the floor, alone and over the submerged weight pressure (rho_s - rho_f) g H_i
    of the column."""
    scene = sim.scene
    dx = scene.fluid.dx
    d50 = column.median_diameter()
    length = column.width
    initial_height = float((column.position[:, 1] + column.radius).max())
    pressure = np.asarray(sim.fluid.fields()["pressure"])
    rows = slice(int(round((d50 + 0.1 * initial_height) / dx)), int(round((d50 + 0.3 * initial_height) / dx)))
    base = float(pressure[rows, : int(round(0.6 * length / dx))].mean())
    position = np.asarray(sim.particles.state()["position"])[: column.count] - (0.0, d50)
    edge, _ = deposit_edge(position, column.radius, d50)
    gravity = -scene.particles.gravity[1]
    solid_density = float(scene.particles.discs[0].density)  # the column's discs come first
    weight = (solid_density - scene.fluid.density) * gravity * initial_height
    return {"run_out_ratio": (edge - length) / length, "base_pressure": base, "base_pressure_ratio": base / weight}


def follow_submerged_collapse(sim, column: Bed, records: int) -> list[dict[str, float]]:
    """Run ``sim`` (a :func:`submerged_collapse_scene`) to its end in ``records`` equal chunks, returning after
    each chunk its time [s] and :func:`submerged_collapse_state`."""
    chunk = max(1, round(sim.total_steps / records))
    series = []
    while sim.step_count + chunk <= sim.total_steps:
        sim.advance(chunk)
        series.append({"time": sim.time, **submerged_collapse_state(sim, column)})
    return series
