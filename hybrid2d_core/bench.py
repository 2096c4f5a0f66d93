"""Speed against error: ``hybrid2d bench`` and ``benchmarks/speed_vs_error.py``.

Every validation case with a published or analytic reference is run on a ladder of resolutions, in each precision
and with each collision operator that the installed fluid plugins offer (discovered through the registry: every
``fluid`` component is an operator; a precision is offered when the component's options have a ``precision`` key
and its factory accepts the value). Each run records the wall time and the CPU time of its time loop (numba
compilation excluded by one untimed warm-up step), the throughput per CPU-second (MLUPS = million lattice-cell
updates, or particle-steps), the peak memory traced by :mod:`tracemalloc` during the build and the run (numpy arrays: populations,
fields, particle state) and the error against the reference. The result is one :class:`xarray.Dataset` with dims
(case, resolution, precision, operator), written as netCDF; :func:`markdown` and :func:`plot` turn it into the
tables of docs/speed-vs-error.md and one log-log PNG per case.

The scenes are the plugins' own reference set-ups (``hybrid2d_lbm_bgk.cases``, ``hybrid2d_imb_noble.cases``)
where they exist; the Poiseuille, Taylor-Green and DEM contact scenes are built here in SI units.
"""

from __future__ import annotations

import math
import time
import tracemalloc
import warnings
from pathlib import Path
from typing import Callable

import attrs
import numpy as np

from .errors import DivergenceError, SceneError
from .scene import BoundarySpec, Disc, Domain, Fluid, Material, Particles, Run, Scene

PRECISIONS = ("float64", "float32")
#: The numbers each run of a ladder records (besides its status).
MEASURED = ("error", "wall_time", "cpu_time", "throughput", "memory", "steps")
#: The operator label of cases without a fluid.
NO_FLUID = "none"


@attrs.frozen
class Case:
    """A validation case: ``scene(resolution)`` builds it, ``drive(sim)`` runs it and returns the error.

    ``prepare(sim)`` sets an initial state after the build (None: the scene's own). ``resolution_name`` says what
    the ladder counts; ``error_name`` what the error is, against which ``reference`` (author, year, table).
    """

    name: str
    title: str
    reference: str
    error_name: str
    resolution_name: str
    quick: tuple
    default: tuple
    scene: Callable
    drive: Callable
    prepare: Callable | None = None
    uses_fluid: bool = True


# ------------------------------------------------------------------------------------------------ helpers
def fluid_operators(registry) -> dict[str, tuple[str, ...]]:
    """Fluid component name -> the precisions its options name (float64 only without a ``precision`` key)."""
    out = {}
    for name in registry.names("fluid"):
        params = registry.get("fluid", name).params
        has_precision = params is not None and "precision" in attrs.fields_dict(params)
        out[name] = PRECISIONS if has_precision else ("float64",)
    return out


def only(available: dict, names) -> dict:
    """The entries of ``available`` named in ``names`` (all when None); an unknown name is a SceneError."""
    if names is None:
        return available
    unknown = sorted(set(names) - set(available))
    if unknown:
        raise SceneError("--operators", unknown, f"not an installed operator; installed: {', '.join(available)}")
    return {name: value for name, value in available.items() if name in names}


class NotSteady(Exception):
    """A drive reached its step limit before its steady criterion held; ``error`` is the error measured there."""

    def __init__(self, error: float, criterion: str):
        super().__init__(criterion)
        self.error = error
        self.criterion = criterion


def run_to_steady(sim, chunk: int, tol: float, limit: int) -> bool:
    """Advance in chunks until max |u - u_previous| < tol max |u| (x velocity), or ``limit`` steps; whether the
    criterion held."""
    previous = sim.fluid.fields()["velocity_x"]
    while sim.step_count < limit:
        sim.advance(chunk)
        current = sim.fluid.fields()["velocity_x"]
        if np.abs(current - previous).max() < tol * np.abs(current).max():
            return True
        previous = current
    return False


# --------------------------------------------------------------------------------------------- Poiseuille
POISEUILLE = dict(height=1.0, viscosity=1e-2, reynolds=1.0, tau=0.8)


def poiseuille_scene(cells: int) -> Scene:
    """Force-driven channel of height H = 1 m between halfway bounce-back walls, periodic along x (4 cells),
    nu = 1e-2 m^2/s, u_max = Re nu / H with Re = 1, tau = 0.8 (diffusive scaling), run 1.5 H^2 / nu (15 decay
    times of the slowest mode, so the start is forgotten to 1e-6)."""
    c = POISEUILLE
    dx = c["height"] / cells
    u_max = c["reynolds"] * c["viscosity"] / c["height"]
    accel = 8 * c["viscosity"] * u_max / c["height"] ** 2
    dt = (c["tau"] - 0.5) * dx * dx / (3 * c["viscosity"])
    steps = int(math.ceil(1.5 * c["height"] ** 2 / c["viscosity"] / dt))
    fluid = Fluid(density=1.0, viscosity=c["viscosity"], dx=dx, tau=c["tau"], body_acceleration=(accel, 0.0),
                  boundaries=[BoundarySpec("bounce_back", {"sides": ["south", "north"]})])
    return Scene(name=f"poiseuille-{cells}", domain=Domain((4 * dx, c["height"]), periodic=(True, False)),
                 run=Run(steps=steps), fluid=fluid)


def poiseuille_drive(sim) -> float:
    """L2 error of u(y) against u = a y (H - y) / (2 nu), relative to its L2 norm."""
    sim.advance(sim.total_steps - sim.step_count)
    c = POISEUILLE
    u = sim.fluid.fields()["velocity_x"].mean(axis=1)
    _, y = sim.fluid.cell_centres()
    accel = sim.scene.fluid.body_acceleration[0]
    exact = accel * y * (c["height"] - y) / (2 * c["viscosity"])
    return float(np.sqrt(((u - exact) ** 2).sum() / (exact**2).sum()))


# ------------------------------------------------------------------------------------------- Taylor-Green
TAYLOR_GREEN = dict(size=1.0, viscosity=1e-2, tau=0.8, reynolds=6.4)


def taylor_green_scene(cells: int, *, tau: float | None = None, velocity: float | None = None) -> Scene:
    """Periodic box of side L = 1 m, nu = 1e-2 m^2/s, run for one decay time 1 / (2 nu k^2), k = 2 pi / L.
    Default: tau = 0.8 and u0 = Re nu / L with Re = 6.4 (diffusive scaling: u0 is 0.64 / cells on the lattice).
    ``velocity`` is u0 in lattice units (cells per step) where given."""
    c = TAYLOR_GREEN
    tau = c["tau"] if tau is None else tau
    dx = c["size"] / cells
    dt = (tau - 0.5) * dx * dx / (3 * c["viscosity"])
    k = 2 * math.pi / c["size"]
    steps = max(1, int(round(1.0 / (2 * c["viscosity"] * k * k) / dt)))
    fluid = Fluid(density=1.0, viscosity=c["viscosity"], dx=dx, tau=tau, reference_length=c["size"],
                  reference_velocity=(c["reynolds"] * c["viscosity"] / c["size"] if velocity is None
                                      else velocity * dx / dt))
    return Scene(name=f"taylor-green-{cells}", domain=Domain((c["size"], c["size"]), periodic=(True, True)),
                 run=Run(steps=steps), fluid=fluid)


def taylor_green_modes(fluid):
    x, y = fluid.cell_centres()
    k = 2 * math.pi / TAYLOR_GREEN["size"]
    X, Y = np.meshgrid(x, y)
    return k, X, Y, np.sin(k * X) * np.cos(k * Y), -np.cos(k * X) * np.sin(k * Y)


def taylor_green_prepare(sim) -> None:
    """u = u0 (sin kx cos ky, -cos kx sin ky), p = -rho u0^2 (cos 2kx + cos 2ky) / 4: an exact Navier-Stokes
    solution decaying as exp(-2 nu k^2 t) (Taylor & Green 1937)."""
    u0 = sim.scene.fluid.reference_velocity
    k, X, Y, mode_x, mode_y = taylor_green_modes(sim.fluid)
    rho0 = sim.scene.fluid.density
    cs2 = sim.fluid.units.scale("velocity") ** 2 / 3.0  # (dx/dt)^2 / 3
    pressure = -rho0 * u0 * u0 / 4 * (np.cos(2 * k * X) + np.cos(2 * k * Y))
    sim.fluid.set_equilibrium(rho0 + pressure / cs2, u0 * np.stack([mode_x, mode_y]))


def taylor_green_drive(sim) -> float:
    """Relative error of the amplitude of the vortex mode (projection of u on it) after one decay time."""
    sim.advance(sim.total_steps - sim.step_count)
    return taylor_green_error(sim)


def taylor_green_error(sim) -> float:
    u0 = sim.scene.fluid.reference_velocity
    k, _, _, mode_x, mode_y = taylor_green_modes(sim.fluid)
    fields = sim.fluid.fields()
    measured = (fields["velocity_x"] * mode_x + fields["velocity_y"] * mode_y).sum() / (mode_x**2 + mode_y**2).sum()
    exact = u0 * math.exp(-2 * TAYLOR_GREEN["viscosity"] * k * k * sim.time)
    return float(abs(measured / exact - 1))


# ------------------------------------------------------------------------------------------------- cavity
def cavity_scene(cells: int) -> Scene:
    """Ghia et al. (1982) Re = 100 (``hybrid2d_lbm_bgk.cases.lid_driven_cavity``, lid Ma 0.17), run for 30 L/U."""
    from hybrid2d_lbm_bgk.cases import lid_driven_cavity

    scene = lid_driven_cavity(100, cells)
    steps = int(round(30.0 / scene.fluid.dt))
    return scene.evolve(run=Run(steps=steps, check_every=1000))


def cavity_centre_line_error(sim, reynolds: int = 100) -> float:
    """max |u/U - u_Ghia| at Ghia's 17 points on the vertical centre line (Ghia, Ghia & Shin 1982, Table I)."""
    from hybrid2d_lbm_bgk.cases import GHIA_U, GHIA_Y

    fields = sim.fluid.fields()["velocity_x"]
    x, y = sim.fluid.cell_centres()
    nx = len(x)
    middle = fields[:, nx // 2 - 1:nx // 2 + 1].mean(axis=1) if nx % 2 == 0 else fields[:, nx // 2]
    lid = sim.scene.fluid.reference_velocity
    profile = np.interp(GHIA_Y, np.r_[0.0, y, 1.0], np.r_[0.0, middle / lid, 1.0])
    return float(np.abs(profile - GHIA_U[reynolds]).max())


def cavity_drive(sim) -> float:
    sim.advance(sim.total_steps - sim.step_count)
    return cavity_centre_line_error(sim)


# ---------------------------------------------------------------------------------------- confined cylinder
ST_MIDDLE = {"drag": 5.58, "strouhal": 0.30}  # middle of Schafer et al.'s bands [5.57, 5.59], [0.295, 0.305]


def strouhal_number(lift, dt_sample: float, diameter: float, speed: float) -> tuple[float, int]:
    """St = f D / U from the mean period between upward zero crossings of the lift (linear interpolation)."""
    lift = np.asarray(lift) - np.mean(lift)
    up = np.flatnonzero((lift[:-1] < 0) & (lift[1:] >= 0))
    if len(up) < 3:
        return math.nan, len(up)
    times = (up + lift[up] / (lift[up] - lift[up + 1])) * dt_sample
    return diameter / (np.diff(times).mean() * speed), len(up)


def strouhal_scene(cells: int) -> Scene:
    """Schafer et al. (1996) 2D-2 (Re = 100), U_max at 0.1 lattice (tau = 0.5 + 0.02 D/10), 9 s simulated."""
    from hybrid2d_lbm_bgk.cases import schafer_turek

    scene = schafer_turek(100, cells, u_max_lattice=0.1)
    return scene.evolve(run=Run(steps=int(round(9.0 / scene.fluid.dt)), check_every=500))


def strouhal_prepare(sim) -> None:
    from hybrid2d_lbm_bgk.cases import parabolic_start

    parabolic_start(sim.fluid, 1.5)


def strouhal_drive(sim) -> float:
    """|St - 0.30| / 0.30 from the lift over the last 3 s (about 9 periods), after 6 s of spin-up."""
    sample = 10
    sim.advance(int(round(6.0 / sim.dt)))
    lift = []
    while sim.step_count + sample <= sim.total_steps:
        sim.advance(sample)
        lift.append(sim.fluid.obstacle_forces()["cylinder"][1])
    st, _ = strouhal_number(lift, sample * sim.dt, 0.1, 1.0)
    return abs(st / ST_MIDDLE["strouhal"] - 1)


def drag_bounce_back_scene(cells: int) -> Scene:
    """Schafer et al. (1996) 2D-1 (Re = 20) with the lbm_bgk bounce-back obstacle, at most 10,000 steps per cell
    of the diameter (float64 is steady after about 4,300: the viscous time grows like the resolution at a fixed
    lattice velocity)."""
    from hybrid2d_lbm_bgk.cases import schafer_turek

    scene = schafer_turek(20, cells)
    return scene.evolve(run=Run(steps=10_000 * cells, check_every=1000))


def drag_bounce_back_prepare(sim) -> None:
    from hybrid2d_lbm_bgk.cases import parabolic_start

    parabolic_start(sim.fluid, 0.3)


def drag_bounce_back_drive(sim) -> float:
    """|Cd - 5.58| / 5.58 at steady state (max change < 1e-5 of max |u| over 1000 steps). float32 may not get
    there: its rounding keeps the slowest modes stirred at about that level."""
    steady = run_to_steady(sim, 1000, 1e-5, sim.total_steps)
    drag = sim.fluid.obstacle_forces()["cylinder"][0]
    error = abs(drag / (0.5 * 0.2**2 * 0.1) / ST_MIDDLE["drag"] - 1)
    if not steady:
        raise NotSteady(error, "max change of u over 1000 steps still above 1e-5 of max |u|")
    return error


def drag_imb_scene(cells: int) -> Scene:
    """Schafer et al. (1996) 2D-1 with the cylinder as an imb_noble fixed disc
    (``hybrid2d_imb_noble.cases.turek_channel``, two flow-throughs)."""
    from hybrid2d_imb_noble.cases import turek_channel

    return turek_channel(cells, coupled=True).evolve(outputs=())


def drag_imb_drive(sim) -> float:
    sim.advance(sim.total_steps - sim.step_count)
    drag = float(sim.coupler.force[0, 0])
    return abs(drag / (0.5 * 0.2**2 * 0.1) / ST_MIDDLE["drag"] - 1)


# ---------------------------------------------------------------------------------------------- settling
def settling_scene(cells: int) -> Scene:
    """``hybrid2d_imb_noble.cases.settling_scene``: a disc settling midway between walls 4 d apart."""
    from hybrid2d_imb_noble.cases import settling_scene as scene

    return scene(cells).evolve(outputs=())


def settling_drive(sim) -> float:
    """|v / v_Faxen - 1| at the end of 10 Stokes relaxation times (Faxen 1946, cylinder between plane walls)."""
    from hybrid2d_imb_noble.cases import settling_terminal_velocity

    sim.advance(sim.total_steps - sim.step_count)
    return abs(-sim.particles.state()["velocity"][0, 1] / settling_terminal_velocity() - 1)


# ------------------------------------------------------------------------------------------- DEM contact
CONTACT = dict(mass=1.0, radius=0.5, stiffness=1e6, speed=1.0)


def contact_scene(steps_fraction: float, restitution: float | None) -> Scene:
    """Two equal discs (m = 1 kg/m, r = 0.5 m) meeting head-on at 1 m/s each, no gravity, kn = 1e6 N/m/m,
    dt = ``steps_fraction`` x dt_crit (the safety factor)."""
    c = CONTACT
    material = Material("default", c["stiffness"], 0.5 * c["stiffness"], 30.0, restitution=restitution)
    discs = (Disc((3.0, 5.0), c["radius"], mass=c["mass"], velocity=(c["speed"], 0.0)),
             Disc((4.0 + 1e-3, 5.0), c["radius"], mass=c["mass"], velocity=(-c["speed"], 0.0)))
    return Scene(name="contact", domain=Domain((10.0, 10.0)), run=Run(steps=1_000_000, check_every=1000),
                 particles=Particles(discs=discs, materials=(material,), gravity=(0.0, 0.0),
                                     safety_factor=steps_fraction))


def contact_history(sim) -> tuple[np.ndarray, np.ndarray, float]:
    """Step through one contact: times, overlaps (m), and the relative speed after it."""
    times, overlaps = [], []
    while True:
        sim.advance(1)
        state = sim.particles.state()
        overlap = 2 * CONTACT["radius"] - (state["position"][1, 0] - state["position"][0, 0])
        times.append(sim.time)
        overlaps.append(overlap)
        if overlap < 0 and max(overlaps) > 0:
            velocity = state["velocity"]
            return np.array(times), np.array(overlaps), float(velocity[1, 0] - velocity[0, 0])


def contact_duration_drive(sim) -> float:
    """|t_c - pi sqrt(m_eff / kn)| / (pi sqrt(m_eff / kn)), t_c between the overlap's zero crossings (linear
    interpolation); m_eff = m / 2 (undamped linear spring: Cundall & Strack 1979)."""
    times, overlaps, _ = contact_history(sim)
    inside = np.flatnonzero(overlaps > 0)
    first, last = inside[0], inside[-1]

    def crossing(a, b):
        return times[a] - overlaps[a] * (times[b] - times[a]) / (overlaps[b] - overlaps[a])

    start = crossing(first - 1, first) if first > 0 else 0.0
    duration = crossing(last, last + 1) - start
    exact = math.pi * math.sqrt(0.5 * CONTACT["mass"] / CONTACT["stiffness"])
    return abs(duration / exact - 1)


def restitution_drive(sim) -> float:
    """|e - 0.5| / 0.5 with e the ratio of relative speeds after and before a dashpot contact of e = 0.5
    (linear spring-dashpot; e.g. Schwager & Poeschel 2007)."""
    *_, after = contact_history(sim)
    return abs(after / (2 * CONTACT["speed"]) / 0.5 - 1)


# -------------------------------------------------------------------------------------------------- cases
CASES = {
    "poiseuille": Case("poiseuille", "Poiseuille channel (body force)",
                       "analytic parabola u = a y (H - y) / (2 nu)", "relative L2 error of u(y)",
                       "cells across the channel", (8, 16), (8, 16, 32, 64), poiseuille_scene, poiseuille_drive),
    "taylor_green": Case("taylor_green", "Taylor-Green vortex decay", "Taylor & Green (1937), exact decay "
                         "exp(-2 nu k^2 t)", "relative error of the vortex amplitude after one decay time",
                         "cells per side", (16, 32), (16, 32, 64, 128), taylor_green_scene, taylor_green_drive,
                         taylor_green_prepare),
    "cavity": Case("cavity", "Lid-driven cavity, Re = 100", "Ghia, Ghia & Shin (1982), Table I",
                   "max |u/U - u_Ghia| on the vertical centre line", "cells per side", (16, 32), (16, 32, 64),
                   cavity_scene, cavity_drive),
    "strouhal": Case("strouhal", "Cylinder wake, Re = 100 (Schafer-Turek 2D-2)",
                     "Schafer et al. (1996), Table 5: St in [0.295, 0.305]", "|St - 0.30| / 0.30",
                     "cells per diameter", (), (10, 20), strouhal_scene, strouhal_drive, strouhal_prepare),
    "drag_bounce_back": Case("drag_bounce_back", "Fixed-disc drag, Re = 20 (bounce-back obstacle)",
                             "Schafer et al. (1996), Table 4: Cd in [5.57, 5.59]", "|Cd - 5.58| / 5.58",
                             "cells per diameter", (10,), (10, 20), drag_bounce_back_scene, drag_bounce_back_drive,
                             drag_bounce_back_prepare),
    "drag_imb": Case("drag_imb", "Fixed-disc drag, Re = 20 (imb_noble fixed disc)",
                     "Schafer et al. (1996), Table 4: Cd in [5.57, 5.59]", "|Cd - 5.58| / 5.58",
                     "cells per diameter", (10,), (10, 20), drag_imb_scene, drag_imb_drive),
    "settling": Case("settling", "Settling disc between walls (terminal Re = 1)",
                     "Faxen (1946) via Happel & Brenner (1965), sec. 7-4", "|v / v_Faxen - 1|",
                     "cells per diameter", (10,), (10, 20), settling_scene, settling_drive),
    "contact_duration": Case("contact_duration", "DEM contact duration (undamped)",
                             "pi sqrt(m_eff / kn) (linear spring)", "relative error of the contact duration",
                             "safety factor dt / dt_crit", (0.2, 0.1), (0.4, 0.2, 0.1, 0.05, 0.025),
                             lambda f: contact_scene(f, None), contact_duration_drive, uses_fluid=False),
    "restitution": Case("restitution", "DEM restitution (dashpot, e = 0.5)",
                        "linear spring-dashpot, zeta = -ln e / sqrt(pi^2 + ln^2 e)", "|e - 0.5| / 0.5",
                        "safety factor dt / dt_crit", (0.2, 0.1), (0.4, 0.2, 0.1, 0.05, 0.025),
                        lambda f: contact_scene(f, 0.5), restitution_drive, uses_fluid=False),
}


# ------------------------------------------------------------------------------------------------- driver
#: The status of a run that completed but stopped at its step limit before its steady criterion held: its error is
#: the one at the limit, and the plots mark it apart.
OK_NOT_STEADY = "completed, not steady at the step limit"


@attrs.frozen
class Measurement:
    status: str  # "ok", OK_NOT_STEADY + ": criterion", "diverged at step N: ...", "refused: ..."
    error: float = math.nan
    wall_time: float = math.nan
    cpu_time: float = math.nan  # CPU seconds of the process over the time loop (all its threads)
    steps: int = 0
    throughput: float = math.nan  # MLUPS (fluid) or particle-steps per second, per CPU-second
    memory: float = math.nan  # bytes


def warm_up(sim) -> None:
    """One step, one state check and one read of the state: compiles (or loads from numba's cache) the kernels
    and imports the modules a drive uses, outside the timing and the memory count."""
    sim.advance(1)
    for component in (sim.fluid, sim.particles):
        if component is not None:
            component.check_state()
    if sim.fluid is not None:
        sim.fluid.fields()
    if sim.particles is not None:
        sim.particles.state()


def measure(case: Case, resolution, operator: str | None, precision: str | None, registry) -> Measurement:
    """Build and run one member of the ladder; never raises for a diverged or refused run."""
    from .scheduler import Simulation

    scene = case.scene(resolution)
    if case.uses_fluid:
        scene = scene.with_fluid_solver(operator, precision=precision)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Mach warnings of the reference set-ups (chosen by their authors)
        try:
            warm_up(Simulation(scene, registry))  # a throwaway: compilation and imports are not the run's cost
        except SceneError as exc:
            return Measurement(f"refused: {exc}")
        except DivergenceError:
            pass  # the measured run below reports it
    tracemalloc.start()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sim = Simulation(scene, registry)
            if case.prepare is not None:
                case.prepare(sim)
            try:
                sim.advance(1)
                start, started, cpu_started = sim.step_count, time.perf_counter(), time.process_time()
                status = "ok"
                try:
                    error = case.drive(sim)
                except NotSteady as exc:
                    error, status = exc.error, f"{OK_NOT_STEADY}: {exc.criterion}"
                wall = time.perf_counter() - started
                cpu = time.process_time() - cpu_started
            except DivergenceError as exc:
                return Measurement(f"diverged at step {exc.step}: {exc.what}", steps=exc.step)
        steps = sim.step_count - start
        if sim.fluid is not None:
            throughput = sim.fluid.shape[0] * sim.fluid.shape[1] * steps / cpu / 1e6
        else:
            throughput = sim.particles.count * steps / cpu
        return Measurement(status, float(error), wall, cpu, steps, throughput,
                           float(tracemalloc.get_traced_memory()[1]))
    finally:
        tracemalloc.stop()


def speed_vs_error(*, quick: bool = False, cases=None, registry=None, precisions=PRECISIONS, operators=None,
                   log=print):
    """Run the ladders (in ``precisions`` and with the fluid components ``operators`` only, where given); returns
    the xarray.Dataset (case, resolution, precision, operator)."""
    import xarray as xr

    from .registry import default_registry

    registry = registry or default_registry()
    selected = [CASES[name] for name in (cases or CASES)]
    ladders = {c.name: (c.quick if quick else c.default) for c in selected}
    selected = [c for c in selected if ladders[c.name]]
    operators = only(fluid_operators(registry), operators)
    operator_names = list(operators) + ([NO_FLUID] if any(not c.uses_fluid for c in selected) else [])
    levels = max(len(ladders[c.name]) for c in selected)
    shape = (len(selected), levels, len(PRECISIONS), len(operator_names))
    data = {name: np.full(shape, np.nan) for name in MEASURED}
    status = np.full(shape, "", dtype=object)
    resolution = np.full((len(selected), levels), np.nan)
    for i, case in enumerate(selected):
        for j, value in enumerate(ladders[case.name]):
            resolution[i, j] = value
            for l, operator in enumerate(operator_names):
                if (operator == NO_FLUID) == case.uses_fluid:
                    continue
                for k, precision in enumerate(PRECISIONS):
                    if precision not in precisions or case.uses_fluid and precision not in operators[operator]:
                        continue
                    if not case.uses_fluid and precision != "float64":
                        continue
                    m = measure(case, value, operator, precision, registry)
                    status[i, j, k, l] = m.status
                    for name in data:
                        data[name][i, j, k, l] = getattr(m, name)
                    log(f"{case.name:18s} {value:>7g} {operator:8s} {precision:8s} {m.status[:60]:12s} "
                        f"error {m.error:.3e}  wall {m.wall_time:8.2f} s  {m.throughput:10.3g}")
    dims = ("case", "resolution", "precision", "operator")
    attrs_of = {
        "error": {"units": "1", "long_name": "error against the case's reference (see error_name)"},
        "wall_time": {"units": "s", "long_name": "wall time of the time loop (compilation excluded)"},
        "cpu_time": {"units": "s", "long_name": "CPU time of the process over the time loop, all threads"},
        "throughput": {"units": "see throughput_units",
                       "long_name": "MLUPS (fluid) or particle-steps per CPU-second (all threads)"},
        "memory": {"units": "byte", "long_name": "peak memory traced by tracemalloc over build and run"},
        "steps": {"units": "1", "long_name": "time steps timed"},
    }
    ds = xr.Dataset({name: (dims, values, attrs_of[name]) for name, values in data.items()},
                    coords={"case": [c.name for c in selected], "resolution": np.arange(levels),
                            "precision": list(PRECISIONS), "operator": operator_names})
    ds["status"] = (dims, status.astype(str), {"long_name": "ok, diverged at step N, refused (scene error)"})
    ds["resolution_value"] = (("case", "resolution"), resolution, {"long_name": "the ladder's value per case"})
    for name in ("title", "reference", "error_name", "resolution_name"):
        ds[name] = (("case",), np.array([getattr(c, name) for c in selected], dtype=str))
    ds["throughput_units"] = (("case",), np.array(["MLUPS" if c.uses_fluid else "particle-steps/s"
                                                   for c in selected], dtype=str))
    ds.attrs["mode"] = "quick" if quick else "default"
    ds.attrs["versions"] = str(registry.versions())
    ds.attrs["threads"] = numba_threads()
    return ds


def numba_threads() -> int:
    """The number of threads numba's parallel kernels run on in this process."""
    from .numba_setup import configure

    return int(configure().get_num_threads())


# ---------------------------------------------------------------------------------------------- reports
def _members(ds, case):
    sub = ds.sel(case=case)
    for operator in sub.operator.values:
        for precision in sub.precision.values:
            line = sub.sel(operator=operator, precision=precision)
            if (line.status.values != "").any():
                yield operator, precision, line


def markdown(ds, figures: str = "figures") -> str:
    """The tables of docs/speed-vs-error.md, one per case (figures referred to under ``figures``)."""
    out = []
    for case in ds.case.values:
        c = ds.sel(case=case)
        unit = str(c.throughput_units.values)
        out += [f"### {c.title.values}", "", f"Reference: {c.reference.values}. Error: {c.error_name.values}.", "",
                f"![{case}]({figures}/speed-vs-error-{case}.png)", "",
                f"| {c.resolution_name.values} | operator | precision | steps | wall time [s] | CPU time [s] | "
                f"{unit} | memory [MB] | error | status |", "|---|---|---|---|---|---|---|---|---|---|"]
        for operator, precision, line in _members(ds, case):
            for j in line.resolution.values:
                status = str(line.status.values[j]).replace("|", "\\|")  # a pipe would end the cell
                if not status:
                    continue
                value = float(c.resolution_value.values[j])
                row = line.isel(resolution=j)
                out.append(f"| {value:g} | {operator} | {precision} | {int(row.steps) if np.isfinite(row.steps) else '-'}"
                           f" | {float(row.wall_time):.3g} | {float(row.cpu_time):.3g} | {float(row.throughput):.3g} | "
                           f"{float(row.memory) / 1e6:.3g} | {float(row.error):.3g} | {status} |")
        out.append("")
    return "\n".join(out)


def plot(ds, directory: Path) -> list[Path]:
    """One log-log PNG per case: error against the CPU time of the time loop (on one thread: the wall time on an
    idle core, and unlike the wall time not inflated when other processes share the cores), one line per operator
    and precision, each point labelled with its resolution; a cross marks a run that stopped at its step limit
    before it was steady."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for case in ds.case.values:
        c = ds.sel(case=case)
        fig, ax = plt.subplots(figsize=(4.8, 3.4))
        marked = False
        for operator, precision, line in _members(ds, case):
            status = line.status.values.astype(str)
            at_limit = np.char.startswith(status, OK_NOT_STEADY)
            ok = ((status == "ok") | at_limit) & (line.error.values > 0)
            if not ok.any():
                continue
            cpu, error = line.cpu_time.values[ok], line.error.values[ok]
            ax.loglog(cpu, error, "o-", label=f"{operator} {precision}")
            for t, e, r in zip(cpu, error, c.resolution_value.values[ok]):
                ax.annotate(f"{r:g}", (t, e), textcoords="offset points", xytext=(3, 3), fontsize=7)
            if (ok & at_limit).any():
                ax.loglog(line.cpu_time.values[ok & at_limit], line.error.values[ok & at_limit], "kx",
                          label=None if marked else "not steady at the step limit")
                marked = True
        ax.set_xlabel(f"CPU time [s], {ds.attrs.get('threads', '?')} thread(s)")
        ax.set_ylabel("error")
        ax.set_title(str(c.title.values), fontsize=9)
        if ax.lines:
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = directory / f"speed-vs-error-{case}.png"
        fig.savefig(path, dpi=80)
        plt.close(fig)
        written.append(path)
    return written


# ---------------------------------------------------------------------------------------------- command
INTRO = """# Speed against error

Generated by `{command}` ({mode} mode, {timing}; numba threads: {threads}; do not edit by hand). Each case
runs a ladder of resolutions in every precision and with every collision operator of the installed fluid plugins
(found through the registry). Wall time and CPU time are those of the time loop only (compilation excluded); the
CPU time counts every thread of the process and, unlike the wall time, does not grow while the process waits for
a core, so the figures plot error against CPU time. Throughput is MLUPS (million lattice-cell updates) for fluid
cases and particle-steps for DEM cases, per CPU-second (on one thread: per second of an idle core); memory is the
peak of the numpy allocations traced by `tracemalloc` over the build and the run. Read off which resolution buys a given error at
what cost. Timings come from one run on a shared 2-core machine: compare rows of one table, not tables of
different runs. Plugin versions: {versions}.

The raw numbers are the netCDF written by the same command (dims case, resolution, precision, operator).
"""


def merge(paths) -> "xarray.Dataset":
    """Results files of separate runs (e.g. groups of cases run in parallel processes) as one Dataset."""
    import xarray as xr

    parts = [xr.open_dataset(p).load() for p in paths]
    cases = list(dict.fromkeys(c for part in parts for c in part.case.values))
    by_case = []
    for case in cases:  # one case may come from several files (e.g. one per precision): overlay their cells
        pieces = [part.sel(case=[case]) for part in parts if case in part.case.values]
        combined = pieces[0]
        for piece in pieces[1:]:
            combined, piece = xr.align(combined, piece, join="outer", fill_value={"status": ""})
            ran = piece.status.fillna("") != ""
            for name in MEASURED + ("status",):
                combined[name] = xr.where(ran, piece[name], combined[name])
        by_case.append(combined)
    merged = xr.concat(by_case, dim="case", join="outer", data_vars="all", fill_value={"status": ""})
    for name in ("status", "title", "reference", "error_name", "resolution_name", "throughput_units"):
        merged[name] = merged[name].fillna("").astype(str)
    merged.attrs = {"mode": ", ".join(sorted({p.attrs["mode"] for p in parts})),
                    "versions": parts[0].attrs["versions"],
                    "threads": ", ".join(sorted({str(p.attrs.get("threads", "?")) for p in parts}))}
    return merged


def _model_only_section(text: str) -> str:
    """The section written by benchmarks/model_only_what_is_needed.py, kept when the tables are regenerated."""
    start = text.find("<!-- model-only")
    end = text.find("<!-- /model-only -->")
    return "\n" + text[start:end + len("<!-- /model-only -->")] + "\n" if 0 <= start < end else ""


def main(args, command: str = "hybrid2d bench") -> int:
    """Run the ladders, write the netCDF and (with --docs) the Markdown page and its figures."""
    unknown = sorted(set(args.cases or ()) - set(CASES))
    if unknown:
        raise SceneError("--cases", unknown, f"unknown case; known: {', '.join(CASES)}")
    started = time.perf_counter()
    if args.merge:
        ds = merge(args.merge)
    else:
        ds = speed_vs_error(quick=args.quick, cases=args.cases, precisions=args.precisions or PRECISIONS,
                            operators=args.operators)
    ds.to_netcdf(args.output)
    print(f"hybrid2d bench: results -> {args.output}")
    if args.docs:
        docs = Path(args.docs)
        plot(ds, docs / "figures")
        arguments = " --quick" * args.quick + (f" --cases {' '.join(args.cases)}" if args.cases else "") + (
            f" --precisions {' '.join(args.precisions)}" if args.precisions else "") + (
            f" --operators {' '.join(args.operators)}" if args.operators else "") + (
            f" --merge {' '.join(args.merge)}" if args.merge else "")
        if args.merge:
            files = "the results file of an earlier run" if len(args.merge) == 1 else \
                f"merged from {len(args.merge)} results files of earlier runs"
            timing = (f"{files}; the timed loops add up to {float(ds.wall_time.sum()) / 60:.1f} minutes of wall "
                      f"time, {float(ds.cpu_time.sum()) / 60:.1f} of CPU time")
        else:
            timing = f"{(time.perf_counter() - started) / 60:.1f} minutes on this machine"
        intro = INTRO.format(command=f"{command}{arguments} --docs {args.docs}", mode=ds.attrs["mode"],
                             timing=timing, versions=ds.attrs["versions"], threads=ds.attrs.get("threads", "?"))
        page = docs / "speed-vs-error.md"
        kept = _model_only_section(page.read_text()) if page.exists() else ""
        page.write_text(intro + "\n" + markdown(ds) + kept)
        print(f"hybrid2d bench: tables -> {docs / 'speed-vs-error.md'}, figures -> {docs / 'figures'}")
    return 0
