"""The stability matrix: ``hybrid2d stability`` and docs/stability.md.

Each row varies one parameter of a hard case over its range; the fluid and coupled rows repeat the sweep with every
fluid operator installed (:func:`fluid_operators`: each fluid component with its default options, and the named
variants of :data:`OPERATOR_VARIANTS`). Each cell runs the case through the scheduler and says how it ended:

* ``accurate``: the run completed and the row's measure is within its tolerance of the row's reference;
* ``completes``: the run completed with a finite state, but is not within tolerance (or the row has no reference
  at that value: then the detail says so);
* ``diverged``: the divergence guard (each solver's ``check_state``) stopped it with a DivergenceError, at the step
  given;
* ``refused``: the scene was refused with a SceneError before the first step;
* ``silent NaN``: the run completed but its state holds NaN or Inf. This is a defect; tests/gallery checks that
  no cell ever ends so.

Over-critical DEM time steps: a scene asking for dt > dt_crit is refused (``Particles.dt``), which is the cell's
first answer. To show what that refusal protects against, those cells then build the scene at 0.9 dt_crit and
set the solver's step (``particles.dt``, and the scheduler's ``dt`` / ``dt_particles`` of a particles-only scene)
to the over-critical value before the first step, so the run goes through the same guard as any other.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Callable

import attrs
import numpy as np

from .errors import DivergenceError, SceneError
from .scene import BoundarySpec, BoxSide, Coupling, Disc, Domain, Fluid, Material, Particles, Run, Scene

OUTCOMES = ("accurate", "completes", "diverged", "refused", "silent NaN")
#: The operator label of the particle rows (no fluid).
NO_FLUID = "none"
#: Operators besides the fluid components' defaults: label -> (component, options). The high-Reynolds setting of
#: docs/validation/lbm_mrt.md (Smagorinsky C_s = 0.1, s_q = 1.2), run where lbm_mrt is installed.
OPERATOR_VARIANTS = {"lbm_mrt+smagorinsky": ("lbm_mrt", {"smagorinsky": 0.1, "s_q": 1.2})}


def fluid_operators(registry=None) -> dict[str, tuple[str, dict]]:
    """Label -> (fluid component, options) of every installed fluid component (default options) and of the
    installed variants of :data:`OPERATOR_VARIANTS`, lbm_bgk first."""
    from .registry import default_registry

    names = sorted((registry or default_registry()).names("fluid"), key=lambda name: (name != "lbm_bgk", name))
    operators = {name: (name, {}) for name in names}
    operators.update({label: spec for label, spec in OPERATOR_VARIANTS.items() if spec[0] in names})
    return operators


@attrs.frozen
class Cell:
    outcome: str
    detail: str = ""
    step: int = -1  # the step of a divergence
    wall_time: float = math.nan


@attrs.frozen
class Row:
    """A hard case swept over ``values`` (``quick``: the test's subset). ``run(value, quick, operator)`` returns
    (simulation after its run, measure or None, reference text), ``operator`` a (fluid component, options) pair
    (None for the particle rows); ``tolerance`` the relative or absolute bound on the measure named in
    ``accuracy``. ``remedy`` says what would make failing BGK cells pass."""

    name: str
    group: str
    title: str
    parameter: str
    values: tuple
    quick: tuple
    run: Callable
    accuracy: str
    tolerance: float
    remedy: str = ""

    @property
    def uses_fluid(self) -> bool:
        return self.group != "particles"


def finite_state(sim) -> bool:
    """True when neither solver's state holds NaN or Inf."""
    if sim.fluid is not None and not np.isfinite(sim.fluid.f).all():
        return False
    if sim.particles is not None:
        state = sim.particles.state()
        if not all(np.isfinite(state[k]).all() for k in ("position", "velocity", "spin")):
            return False
    return True


def run_cell(row: Row, value, quick: bool, operator: tuple[str, dict] | None = None) -> Cell:
    """One cell (``operator``: the fluid's (component, options), None for lbm_bgk's defaults or no fluid): never
    raises for a diverged, refused or inaccurate run."""
    started = time.perf_counter()
    if operator is None and row.uses_fluid:
        operator = ("lbm_bgk", {})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim, measure, reference = row.run(value, quick, operator)
    except SceneError as exc:
        return Cell("refused", str(exc), wall_time=time.perf_counter() - started)
    except DivergenceError as exc:
        return Cell("diverged", f"{exc.what} at {exc.where}", exc.step, time.perf_counter() - started)
    wall = time.perf_counter() - started
    if not finite_state(sim):
        return Cell("silent NaN", "the state holds NaN or Inf but no guard fired", wall_time=wall)
    if measure is None:
        return Cell("completes", f"{sim.step_count} steps; {reference}", wall_time=wall)
    ok = measure <= row.tolerance
    return Cell("accurate" if ok else "completes", f"{row.accuracy} = {measure:.3g} ({'<=' if ok else '>'} "
                f"{row.tolerance:g}); {sim.step_count} steps", wall_time=wall)


def _simulation(scene, operator=None):
    """The scene's simulation, its fluid solved by ``operator`` = (component, options) when given."""
    from .scheduler import Simulation

    if operator is not None:
        scene = scene.with_fluid_solver(operator[0], **operator[1])
    return Simulation(scene)


# ----------------------------------------------------------------------------------------------- fluid rows
def taylor_green_tau(tau, quick, operator):
    """Taylor-Green 32 x 32, u0 = 0.05 (lattice), for one decay time or at most 5000 steps (500 quick)."""
    from . import bench

    scene = bench.taylor_green_scene(32, tau=tau, velocity=0.05)
    sim = _simulation(scene.evolve(run=Run(steps=min(scene.run.steps, 500 if quick else 5000))), operator)
    bench.taylor_green_prepare(sim)
    sim.advance(sim.total_steps)
    return sim, bench.taylor_green_error(sim), "Taylor & Green (1937)"


def taylor_green_mach(mach, quick, operator):
    """Taylor-Green 32 x 32, tau = 0.8, u0 = Ma cs, one decay time (130 steps)."""
    from . import bench

    sim = _simulation(bench.taylor_green_scene(32, velocity=mach / math.sqrt(3)), operator)
    bench.taylor_green_prepare(sim)
    sim.advance(sim.total_steps)
    return sim, bench.taylor_green_error(sim), "Taylor & Green (1937)"


#: tau of the 64 x 64 cavity with lid 0.1 (lattice) at Ghia's two Reynolds numbers: tau = 1/2 + 3 U N / Re.
CAVITY_TAU = {100: 0.5 + 3 * 0.1 * 64 / 100, 1000: 0.5 + 3 * 0.1 * 64 / 1000}


def cavity_tau(tau, quick, operator):
    """Lid-driven cavity 64 x 64, lid 0.1 (lattice), Re = 19.2 / (tau - 1/2), 20000 steps (31 L/U; quick 2000).
    Ghia et al. (1982) where Re is 100 or 1000."""
    from hybrid2d_lbm_bgk.cases import lid_driven_cavity

    from . import bench

    reynolds = 3 * 0.1 * 64 / (tau - 0.5)
    scene = lid_driven_cavity(reynolds, 64)
    sim = _simulation(scene.evolve(run=Run(steps=2000 if quick else 20000)), operator)
    sim.advance(sim.total_steps)
    ghia = next((re for re, t in CAVITY_TAU.items() if abs(t - tau) < 1e-9), None)
    if ghia is None or quick:
        return sim, None, f"Re = {reynolds:.3g}: no reference at this Re"
    return sim, bench.cavity_centre_line_error(sim, ghia), "Ghia et al. (1982)"


#: Inlet centre-line speed of the cylinder row (lattice): at the thesis's 0.1 every operator trips the Mach guard
#: in the start-up beside the cylinder above Re = 100 (docs/validation/lbm_mrt.md).
CYLINDER_U_MAX = 0.05


def cylinder_reynolds(reynolds, quick, operator):
    """The thesis's channel (500 x 100, d = 20 cells) at u_max = 0.05 (tau = 0.5 + 3 u_max d / Re), from rest with a
    transverse seed of 1e-4 u_max, 20000 steps (1.3 flow-through times at the mean inlet speed; quick 1500), as in
    tests/lbm_mrt/test_cylinder.py."""
    from hybrid2d_lbm_bgk.cases import thesis_channel

    scene = thesis_channel(reynolds, u_max=CYLINDER_U_MAX, steps=1500 if quick else 20000)
    sim = _simulation(scene, operator)
    sim.fluid.set_equilibrium(None, (0.0, 1e-4 * CYLINDER_U_MAX))
    sim.advance(sim.total_steps)
    return sim, None, f"tau = {sim.fluid.relaxation_time:.4f}; no published reference for blockage 0.2"


# ------------------------------------------------------------------------------------------- particle rows
STIFF = 1e6  # N/m/m
G = 9.81


def _stack_scene(materials, stack, factor, steps, alpha=0.5):
    """Discs of r = 0.5 m, m = 1 kg/m stacked on the floor of a 10 x 10 m box (closed south), gravity, local
    damping ``alpha``; ``stack`` names each disc's material from the bottom up; dt = ``factor`` x dt_crit."""
    discs = tuple(Disc((5.0, 0.5 + i), 0.5, mass=1.0, material=name) for i, name in enumerate(stack))
    particles = Particles(discs=discs, materials=materials, box=(BoxSide("south", "stiff"),), gravity=(0.0, -G),
                          local_damping=alpha, safety_factor=min(factor, 0.9))
    return Scene(name="stack", domain=Domain((10.0, 10.0)), run=Run(steps=steps, check_every=10),
                 particles=particles)


def _drive_over_critical(sim, factor):
    """Set the particle step to ``factor`` x dt_crit (see the module docstring)."""
    if factor > 0.9:
        dt = sim.particles.dt / 0.9 * factor
        sim.particles.dt = sim.dt = sim.dt_particles = dt


def _contact_stiffness(k1, k2):
    return 2 * k1 * k2 / (k1 + k2)  # harmonic mixing (thesis Eq. 2.21; dem_linear's default)


def _stack_error(sim, stiffnesses):
    """max relative error of the contact overlaps against the static load: contact i (floor = 0) carries the
    weight of the discs above it, n_above m g, with overlap n_above m g / k_i."""
    y = sim.particles.state()["position"][:, 1]
    n = len(y)
    gaps = np.diff(np.r_[0.0, y]) - np.r_[0.5, np.ones(n - 1)]
    overlaps = -gaps
    expected = np.array([(n - i) * G / k for i, k in enumerate(stiffnesses)])
    return float(np.abs(overlaps / expected - 1).max())


def dem_time_step(stack_height, alpha):
    def run(factor, quick, operator):
        """A stack of equal discs on the floor, local damping alpha, dt = factor x dt_crit, 4000 steps (quick
        1000). With damping the measure is the static overlaps. Without there is no static state: stability only,
        and the detail gives the peak overlap of the floor contact over the run relative to its static value
        (2 for one disc started at zero overlap, exact; leapfrog's bounded oscillation stays near it when stable)."""
        materials = (Material("stiff", STIFF, 0.5 * STIFF),)
        sim = _simulation(_stack_scene(materials, ["stiff"] * stack_height, factor, 1000 if quick else 4000,
                                       alpha=alpha))
        _drive_over_critical(sim, factor)
        if alpha > 0:
            sim.advance(sim.total_steps)
            return sim, _stack_error(sim, [STIFF] * stack_height), "static overlaps n m g / k"
        peak = 0.0
        while sim.step_count < sim.total_steps:
            sim.advance(1)
            peak = max(peak, 0.5 - float(sim.particles.position[0, 1]))
        return sim, None, f"undamped: peak floor overlap = {peak / (stack_height * G / STIFF):.3g} x static"

    return run


def dem_stiffness_ratio(ratio, quick, operator):
    """Four discs on the floor alternating a stiff (1e6 N/m/m) and a soft (1e6 / ratio) material, dt = 0.1
    dt_crit (of the stiff contacts), run for 40 periods of the softest contact (quick too: it is cheap)."""
    soft = STIFF / ratio
    materials = (Material("stiff", STIFF, 0.5 * STIFF), Material("soft", soft, 0.5 * soft))
    stack = ["soft", "stiff", "soft", "stiff"]
    k_soft = _contact_stiffness(STIFF, soft)
    period = 2 * math.pi * math.sqrt(0.5 / k_soft)
    dt = 0.1 * 2 * math.sqrt(1.0 / STIFF)
    steps = int(40 * period / dt)
    sim = _simulation(_stack_scene(materials, stack, 0.1, steps))
    sim.advance(sim.total_steps)
    ks = [_contact_stiffness(STIFF, soft)] * 4  # every contact joins a soft and a stiff (the floor is stiff)
    return sim, _stack_error(sim, ks), "static overlaps n m g / k"


def dense_pile(count, quick, operator):
    """``count`` discs (r = 1 cm, m from 2500 kg/m^3) on a square grid 2.2 r apart in a closed box, gravity,
    local damping 0.3, dt = 0.1 dt_crit, 1000 steps (quick 100): the lowest rows fall onto the floor."""
    side = int(round(math.sqrt(count)))
    r = 0.01
    pitch = 2.2 * r
    size = (side * pitch, 2 * side * pitch)
    xs = (np.arange(side) + 0.5) * pitch
    discs = tuple(Disc((float(x), float(y)), r, density=2500.0) for y in xs for x in xs)
    material = Material("default", 1e7, 5e6, 30.0)
    particles = Particles(discs=discs, materials=(material,), box=tuple(BoxSide(s) for s in
                                                                        ("west", "east", "south", "north")),
                          local_damping=0.3)
    sim = _simulation(Scene(name="pile", domain=Domain(size), run=Run(steps=100 if quick else 1000),
                            particles=particles))
    sim.advance(sim.total_steps)
    y = sim.particles.state()["position"][:, 1]
    return sim, None, f"stability only; lowest disc at y = {y.min():.4g} m (r = {r} m)"


# --------------------------------------------------------------------------------------------- coupled rows
def settling_density_ratio(ratio, quick, operator):
    """The settling disc (d = 10 cells) with density ratio ``ratio`` and gravity rescaled so that Faxen's
    terminal Re stays 1; 10 Stokes relaxation times (quick too: d = 10 is cheap)."""
    from hybrid2d_imb_noble.cases import SETTLING, settling_scene, settling_terminal_velocity

    case = dict(SETTLING, density_ratio=ratio)
    sim = _simulation(settling_scene(10, case=case, relaxation_times=10.0).evolve(outputs=()), operator)
    sim.advance(sim.total_steps)
    speed = -sim.particles.state()["velocity"][0, 1]
    return sim, abs(speed / settling_terminal_velocity(case) - 1), "Faxen (1946)"


def channel_with_disc(where, quick, operator):
    """A 200 x 40 lattice channel (dx = 1 mm, water, tau = 0.8): parabolic Zou-He inlet of u_max = 0.05
    (lattice), Zou-He pressure outlet, bounce-back walls, and a fixed imb_noble disc of d = 10 cells touching the
    ``where`` boundary ("inlet": centre 5 cells from the west side; "wall": 5 cells above the south wall), from
    the inlet's parabola everywhere, 20000 steps (two diffusion times H^2 / nu; quick 1000). Measure: relative difference of the mass flux through x = 20 and x = 180 cells (mass
    conservation, steady state)."""
    from hybrid2d_imb_noble.cases import SOFT, lattice_units
    from hybrid2d_lbm_bgk.cases import parabolic_start

    dx, nu, rho, tau = 1e-3, 1e-6, 1000.0, 0.8
    dt = lattice_units(dx, nu, tau)
    u_max = 0.05 * dx / dt
    centre = {"inlet": (5 * dx, 20 * dx), "wall": (60 * dx, 5 * dx)}[where]
    boundaries = (BoundarySpec("bounce_back", {"sides": ["south", "north"]}),
                  BoundarySpec("zou_he_velocity", {"side": "west", "profile": "parabolic", "max_velocity": u_max}),
                  BoundarySpec("zou_he_pressure", {"side": "east", "density": rho}))
    disc = Disc(centre, 5 * dx, density=2 * rho, fixed=True)
    scene = Scene(name=f"disc touching the {where}", domain=Domain((200 * dx, 40 * dx)),
                  run=Run(steps=1000 if quick else 20000),
                  fluid=Fluid(density=rho, viscosity=nu, dx=dx, tau=tau, boundaries=boundaries),
                  particles=Particles(discs=(disc,), materials=(SOFT,), gravity=(0.0, 0.0)), coupling=Coupling())
    sim = _simulation(scene, operator)
    parabolic_start(sim.fluid, u_max)
    sim.advance(sim.total_steps)
    flux = [float((rho_c * ux).sum()) for rho_c, ux, _ in (sim.fluid.lattice_moments(np.s_[:, i]) for i in (20, 180))]
    return sim, abs(flux[0] / flux[1] - 1), "mass conservation"


def disc_on_floor(ratio, quick, operator):
    """A disc (d = 10 cells, density ratio ``ratio``) released touching the floor of the settling box: it must
    stay on the floor. Measure: final speed over Faxen's terminal speed of the same disc. 1000 steps (quick 200)."""
    from hybrid2d_imb_noble.cases import SETTLING, settling_scene, settling_terminal_velocity

    case = dict(SETTLING, density_ratio=ratio, release_diameters=0.5)
    scene = settling_scene(10, case=case).evolve(outputs=(), run=Run(steps=200 if quick else 1000))
    contact = Material("default", 1e4, 5e3, 30.0, restitution=0.5)  # DEM sub-cycled; submerged-weight overlap 1e-3 d
    scene = scene.evolve(particles=attrs.evolve(scene.particles, materials=(contact,)))
    sim = _simulation(scene, operator)
    sim.advance(sim.total_steps)
    speed = float(np.hypot(*sim.particles.state()["velocity"][0]))
    return sim, speed / settling_terminal_velocity(case), "at rest on the floor"


TAYLOR_GREEN_REMEDY = (
    "at tau = 2, TRT or MRT (their own odd-moment rate does not carry BGK's first-order start-up error: 0.3 % "
    "measured); near tau = 1/2 a finer lattice (tau grows with N in diffusive scaling), since TRT and MRT with "
    "Lambda = 3/16 relax the odd moments at omega- = 1 / (1/2 + Lambda / (tau - 1/2)) -> 0 and diverge there, and "
    "the Smagorinsky model completes "
    "but its eddy viscosity costs 6 % of the amplitude")
CAVITY_REMEDY = (
    "at Ghia's Re = 1000 (tau = 0.519) every operator completes but 64^2 is too coarse: a finer lattice (256^2 is "
    "accurate, tests/lbm_bgk); at tau <= 0.501 (Re >= 1.9e4) only MRT with the Smagorinsky model completes, an "
    "under-resolved large-eddy simulation with no reference")
CYLINDER_REMEDY = (
    "MRT with the Smagorinsky model (lbm_mrt+smagorinsky) completes every Re of the row; started from rest the "
    "Zou-He inlet's impulse makes BGK diverge at the inlet corner even at Re = 100 (started from the inlet parabola "
    "it completes: examples/cylinder.py); TRT and MRT with Lambda = 3/16 diverge at the Zou-He pressure outlet as "
    "the vortices leave, where a sponge or convective outflow would help")

STACK_REMEDY = ("dt below the stack's highest frequency: 2 / omega_max = 0.618 dt_crit for two equal discs on a "
                "floor (dem_linear's dt_crit = 2 sqrt(m_min / k_max) is the single-contact limit; its default "
                "safety factor 0.1 keeps far below both)")

ROWS = [
    Row("tau_taylor_green", "fluid", "Taylor-Green 32^2, u0 = 0.05", "tau",
        (0.5001, 0.501, 0.51, 0.55, 0.6, 0.8, 1.0, 1.5, 2.0), (0.5001, 0.8, 2.0), taylor_green_tau,
        "amplitude error", 0.01, TAYLOR_GREEN_REMEDY),
    Row("tau_cavity", "fluid", "Lid-driven cavity 64^2, lid 0.1", "tau",
        (0.5001, 0.501, CAVITY_TAU[1000], 0.55, CAVITY_TAU[100], 1.0, 2.0), (0.5001, CAVITY_TAU[100]),
        cavity_tau, "max |u/U - u_Ghia|", 0.02, CAVITY_REMEDY),
    Row("mach", "fluid", "Taylor-Green 32^2, tau = 0.8", "Mach", (0.05, 0.1, 0.2, 0.25, 0.3), (0.05, 0.3),
        taylor_green_mach, "amplitude error", 0.01,
        "a smaller lattice velocity (finer dt): the BGK error grows as Ma^2; Ma > 0.3 is refused by the scene"),
    Row("cylinder_reynolds", "fluid", "Thesis channel, cylinder d = 20 cells, u_max = 0.05, from rest", "Re",
        (100, 200, 500, 1000), (1000,), cylinder_reynolds, "", math.inf, CYLINDER_REMEDY),
    Row("dt_single_contact", "particles", "One disc resting on the floor, local damping 0.5", "dt / dt_crit",
        (0.05, 0.1, 0.5, 0.9, 1.0, 1.1, 1.5), (0.1, 1.5), dem_time_step(1, 0.5), "overlap error", 0.01,
        "dt <= dt_crit (the scene refuses more)"),
    Row("dt_single_contact_undamped", "particles", "One disc on the floor, undamped", "dt / dt_crit",
        (0.05, 0.1, 0.5, 0.9, 1.0, 1.1, 1.5), (0.9, 1.1), dem_time_step(1, 0.0), "", math.inf,
        "dt <= dt_crit (the scene refuses more)"),
    Row("dt_stack", "particles", "Two discs stacked on the floor, local damping 0.5", "dt / dt_crit",
        (0.05, 0.1, 0.5, 0.6, 0.7, 0.9, 1.0, 1.5), (0.1, 1.0), dem_time_step(2, 0.5), "overlap error", 0.01,
        STACK_REMEDY),
    Row("dt_stack_undamped", "particles", "Two discs stacked on the floor, undamped", "dt / dt_crit",
        (0.05, 0.1, 0.5, 0.6, 0.7, 0.9, 1.0, 1.5), (0.1, 1.5), dem_time_step(2, 0.0), "", math.inf,
        STACK_REMEDY),
    Row("stiffness_ratio", "particles", "Four discs alternating stiff / soft", "k_stiff / k_soft",
        (1, 10, 100, 1e3, 1e4), (1e4,), dem_stiffness_ratio, "overlap error", 0.01),
    Row("dense_pile", "particles", "Pile of discs falling in a box", "discs", (10_000,), (10_000,), dense_pile, "",
        math.inf),
    Row("density_ratio", "coupled", "Settling disc d = 10 cells", "rho_s / rho_f", (1.01, 1.1, 1.5, 2, 5, 10),
        (1.01, 10), settling_density_ratio, "|v / v_Faxen - 1|", 0.10,
        "a finer lattice (the d = 10 error is resolution: docs/speed-vs-error.md)"),
    Row("disc_on_floor", "coupled", "Disc resting on the floor of a fluid box", "rho_s / rho_f", (1.5, 10), (1.5,),
        disc_on_floor, "speed / v_Faxen", 0.01),
    Row("disc_at_boundary", "coupled", "Fixed disc touching a channel boundary", "boundary", ("inlet", "wall"),
        ("inlet", "wall"), channel_with_disc, "mass-flux mismatch", 0.01),
]

ROW_BY_NAME = {row.name: row for row in ROWS}


def stability_matrix(*, quick: bool = False, rows=None, operators=None, log=print):
    """Run every cell; returns an xarray.Dataset with dims (row, operator, column). ``operators``: label ->
    (fluid component, options), default :func:`fluid_operators`; the particle rows fill only operator "none"."""
    import xarray as xr

    selected = [ROW_BY_NAME[name] for name in (rows or ROW_BY_NAME)]
    operators = fluid_operators() if operators is None else operators
    labels = list(operators) + [NO_FLUID]
    columns = max(len(r.quick if quick else r.values) for r in selected)
    shape = (len(selected), len(labels), columns)
    outcome = np.full(shape, "", dtype=object)
    detail = np.full(shape, "", dtype=object)
    value = np.full(shape, "", dtype=object)
    step = np.full(shape, -1, dtype=np.int64)
    wall = np.full(shape, np.nan)
    for i, row in enumerate(selected):
        for k, label in enumerate(labels):
            if row.uses_fluid == (label == NO_FLUID):
                continue
            for j, v in enumerate(row.quick if quick else row.values):
                cell = run_cell(row, v, quick, operators.get(label))
                text = v if isinstance(v, str) else f"{v:g}"
                outcome[i, k, j], detail[i, k, j], value[i, k, j] = cell.outcome, cell.detail, text
                step[i, k, j], wall[i, k, j] = cell.step, cell.wall_time
                log(f"{row.name:18s} {label:20s} {text:>8s} {cell.outcome:10s} {cell.wall_time:7.1f} s  "
                    f"{cell.detail[:80]}")
    dims = ("row", "operator", "column")
    ds = xr.Dataset({"value": (dims, value.astype(str)), "outcome": (dims, outcome.astype(str)),
                     "detail": (dims, detail.astype(str)), "step": (dims, step, {"long_name": "step of divergence"}),
                     "wall_time": (dims, wall, {"units": "s"})},
                    coords={"row": [r.name for r in selected], "operator": labels, "column": np.arange(columns)})
    for name in ("group", "title", "parameter", "accuracy", "remedy"):
        ds[name] = (("row",), np.array([getattr(r, name) for r in selected], dtype=str))
    ds["tolerance"] = (("row",), np.array([r.tolerance for r in selected]))
    ds["operator_options"] = (("operator",), np.array([repr(operators[label]) if label in operators else ""
                                                       for label in labels], dtype=str))
    ds.attrs["mode"] = "quick mode" if quick else "default mode"
    return ds


def merge(previous: str, new):
    """The results file ``previous`` with the rows of ``new`` replaced (or added), in the order of ROWS."""
    import xarray as xr

    with xr.open_dataset(previous) as old:
        old = old.load()
    kept = [r for r in old.row.values if r not in set(new.row.values)]
    columns = max(old.sizes["column"], new.sizes["column"])
    labels = list(dict.fromkeys(list(old.operator.values) + list(new.operator.values)))

    def pad(ds):
        fill = {"value": "", "outcome": "", "detail": "", "step": -1, "wall_time": np.nan, "operator_options": ""}
        return ds.reindex(column=np.arange(columns), operator=labels, fill_value=fill)

    both = xr.concat([pad(old.sel(row=kept)), pad(new)], dim="row", data_vars="minimal")
    order = [r.name for r in ROWS if r.name in set(both.row.values)]
    both = both.sel(row=order)
    base = str(old.attrs.get("mode", "default"))
    base = base if base.endswith("mode") else f"{base} mode"
    both.attrs = {"mode": f"{base}, rows {', '.join(new.row.values)} re-run into "
                          f"an earlier results file"}
    return both


MARK = {"accurate": "accurate", "completes": "completes", "diverged": "**diverged**", "refused": "refused",
        "silent NaN": "**SILENT NaN**"}


def markdown(ds) -> str:
    out = []
    for group in ("fluid", "particles", "coupled"):
        names = [r for r in ds.row.values if str(ds.group.sel(row=r).values) == group]
        if not names:
            continue
        out += [f"## {group.capitalize()}", ""]
        for name in names:
            r = ds.sel(row=name)
            with_operator = group != "particles"
            out += [f"### {r.title.values} (`{name}`)", "",
                    f"Parameter: {r.parameter.values}. " + (f"Accurate: {r.accuracy.values} <= {float(r.tolerance):g}."
                                                           if np.isfinite(r.tolerance) else "Stability only."),
                    "", f"| {r.parameter.values} |" + (" operator |" if with_operator else "")
                    + " outcome | step | detail | wall [s] |", "|---|" + ("---|" if with_operator else "")
                    + "---|---|---|---|"]
            failed = False
            for j in r.column.values:
                for label in r.operator.values:
                    cell = r.sel(operator=label)
                    outcome = str(cell.outcome.values[j])
                    if not outcome:
                        continue
                    failed |= label == "lbm_bgk" and (outcome in ("diverged", "silent NaN") or (
                        outcome == "completes" and np.isfinite(r.tolerance)))
                    step = int(cell.step.values[j])
                    detail = str(cell.detail.values[j]).replace("|", "/")
                    out.append(f"| {cell.value.values[j]} |" + (f" {label} |" if with_operator else "")
                               + f" {MARK[outcome]} | {step if step >= 0 else ''} | {detail} | "
                               f"{float(cell.wall_time.values[j]):.1f} |")
            if failed and str(r.remedy.values):
                out += ["", f"What would make the failing cells pass: {r.remedy.values}."]
            out.append("")
    variants = [f"`{label}` = {ds.operator_options.sel(operator=label).values}" for label in ds.operator.values
                if label in OPERATOR_VARIANTS]
    if variants:
        out += ["Operator variants: " + "; ".join(variants) + " (component, options).", ""]
    return "\n".join(out)


INTRO = """# Stability on hard cases

Generated by `{command}` ({mode}, {minutes:.1f} minutes; do not edit by hand). Every row is a hard case swept
over one parameter, the fluid and coupled rows with every fluid operator installed (each fluid component with its
default options, and the named variants listed at the end); every cell ran through the scheduler with its divergence guard (`check_state` of each solver
every `run.check_every` steps). Outcomes: **accurate** (completed, and the row's measure is within its tolerance
of the reference named in the row), **completes** (completed with a finite state, not within tolerance or no
reference), **diverged** (stopped by the DivergenceError at the step given), **refused** (SceneError before the
first step), **SILENT NaN** (completed with NaN or Inf in the state: a defect; `tests/gallery/test_stability.py`
fails on it). Each row has a test in `tests/gallery/test_stability.py` running its quick cells.

Over-critical DEM time steps are refused by the scene (`Particles.dt` above dt_crit); those cells build the scene at
0.9 dt_crit and then set the solver's step to the over-critical value, to show what the refusal protects against.

"""


def main(args, command: str = "hybrid2d stability") -> int:
    unknown = sorted(set(args.rows or ()) - set(ROW_BY_NAME))
    if unknown:
        raise SceneError("--rows", unknown, f"unknown row; known: {', '.join(ROW_BY_NAME)}")
    from .bench import only

    operators = only(fluid_operators(), args.operators)
    started = time.perf_counter()
    ds = stability_matrix(quick=args.quick, rows=args.rows, operators=operators)
    if args.update:
        ds = merge(args.update, ds)
    ds.to_netcdf(args.output)
    print(f"hybrid2d stability: results -> {args.output}")
    if args.docs:
        from pathlib import Path

        arguments = " --quick" * args.quick + (f" --rows {' '.join(args.rows)}" if args.rows else "") + (
            f" --operators {' '.join(args.operators)}" if args.operators else "") + (
            f" --update {args.update}" if args.update else "")
        intro = INTRO.format(command=f"{command}{arguments} --docs {args.docs}", mode=ds.attrs["mode"],
                             minutes=(time.perf_counter() - started) / 60)
        path = Path(args.docs) / "stability.md"
        path.write_text(intro + markdown(ds))
        print(f"hybrid2d stability: table -> {path}")
    return 0
