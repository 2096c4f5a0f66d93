"""Published flows: lid-driven cavity (Marchi, Suero & Araki 2009; Ghia, Ghia & Shin 1982), confined cylinder
(Schafer et al. 1996), and the thesis's cylinder channel (CYLINDER.CPP). Quick versions run by default; full
resolution behind ``-m full``."""

from collections import namedtuple

import numpy as np
import pytest

from hybrid2d_core import OutputSpec, Simulation
from hybrid2d_lbm_bgk.cases import (GHIA_U, GHIA_Y, MARCHI_U_RE100, MARCHI_Y, SCHAFER_TUREK,
                                     SCHAFER_TUREK_PRESSURE_POINTS, cavity_centre_line, lid_driven_cavity,
                                     parabolic_start, recirculation_length, refined_start, schafer_turek,
                                     schafer_turek_offset, schafer_turek_point, thesis_channel)

pytestmark = pytest.mark.validation


def run_to_steady(sim, chunk, tol, limit):
    """Advance until max |u| changes by less than ``tol`` (relative to max |u|) over ``chunk`` steps."""
    fluid = sim.fluid
    previous = fluid.fields()["velocity_x"]
    while fluid.step_count < limit:
        sim.advance(chunk)
        current = fluid.fields()["velocity_x"]
        if np.abs(current - previous).max() < tol * np.abs(current).max():
            return current
        previous = current
    raise AssertionError(f"not steady after {limit} steps")


def steady_cavity_profile(reynolds, cells, tol, heights):
    """u / U on x = L/2 at ``heights`` of the steady cavity on ``cells``^2 (lid 0.1 lattice, Ma = 0.17)."""
    sim = Simulation(lid_driven_cavity(reynolds, cells))
    run_to_steady(sim, 2000, tol, 400_000)
    return cavity_centre_line(sim.fluid, heights)


@pytest.mark.filterwarnings("ignore:.*Mach")
def test_lid_driven_cavity_re100_against_marchi():
    """u on the vertical centre line at Marchi et al.'s 15 stations (error 1e-7 U), 64 x 64 cells. The tolerance
    0.0075 U is our own discretisation error (full tests below): the vortex core converges at first order from
    the lid corners, measured 0.0066 U at 64^2, 0.0035 at 128^2, 0.0021 at 256^2 (steady to 1e-7), plus about 15 %
    for the looser steady-state criterion of this quick run.
    Giving the corner links half the lid speed halved that error but made each lid-corner cell a mass source of
    3 w rho U per step (the cavity gained 1.2e-3 of its mass in 4000 steps): an accidental cancellation, not a
    better corner; docs/validation/lbm_bgk.md. Ghia et al.'s table, 3.3e-3 U off Marchi's at y = L/2, could not
    serve here."""
    profile = steady_cavity_profile(100, 64, 1e-5, MARCHI_Y)
    assert np.abs(profile - MARCHI_U_RE100).max() < 0.0075


@pytest.mark.filterwarnings("ignore:.*Mach")
def test_lid_driven_cavity_keeps_its_mass():
    """A closed cavity keeps its mass: bounce-back and a tangential moving wall (Ladd 1994) add no net mass when a
    link through a lid corner carries the sum of the two walls' velocities (the lid speed), so after 4000 steps on
    64^2 the total equals the initial one to round-off (1e-12, as the closed box of test_solver.py; measured
    1e-15). With half the lid speed on the corner links it gained 1.2e-3."""
    sim = Simulation(lid_driven_cavity(100, 64))
    initial = sim.fluid.lattice_moments()[0].sum()
    sim.advance(4000)
    assert abs(sim.fluid.lattice_moments()[0].sum() / initial - 1) < 1e-12


@pytest.fixture(scope="module")
def re100_profiles():
    """The Re = 100 centre line at Marchi's stations on 64^2, 128^2, 256^2, steady to 1e-7 over 2000 steps (the
    slowest transient decays by 0.92 per 2000 steps, so what is left is below 2e-6 U)."""
    return {cells: steady_cavity_profile(100, cells, 1e-7, MARCHI_Y) for cells in (64, 128, 256)}


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_lid_driven_cavity_re100_extrapolated_against_marchi(re100_profiles):
    """Re = 100 on 64^2, 128^2, 256^2: the three-grid extrapolation u* of u = u* + a h + b h^2 (the lattice has
    both a first-order corner error and second-order errors, see the test below) lies within 1e-3 U of Marchi et
    al. (2009) at all 15 stations (measured 7.6e-4 U; the raw 256^2 profile is 2.1e-3 U off). Marchi's error is
    1e-7 U; what the extrapolation leaves is the Ma- and tau-dependent error of the fixed lattice lid speed, which
    does not shrink as tau grows with N (lid 0.1 -> 0.05 moves the profile by 1.3e-4 U at 64^2, 4.1e-4 U at
    128^2), and higher terms of the corner singularity. Ghia et al.'s table is 3.3e-3 U off
    Marchi's at y = L/2 and our u* about 4.5e-3 U off Ghia's at y = 0.85: Ghia's 129^2 solution is the cause of the
    0.005 U failure against it at 128^2, not our lattice."""
    coarse, middle, fine = (re100_profiles[n] for n in (64, 128, 256))
    extrapolated = (8 * fine - 6 * middle + coarse) / 3
    assert np.abs(extrapolated - MARCHI_U_RE100).max() < 1e-3


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
@pytest.mark.xfail(strict=True, reason="first order in the vortex core from the lid corners (solver link table); "
                                       "docs/validation/lbm_bgk.md, lid-driven cavity")
def test_lid_driven_cavity_re100_converges_at_second_order(re100_profiles):
    """A second-order lattice: the differences between successive grids 64 -> 128 -> 256 shrink by 2^1.8 or more
    (max over Marchi's stations). Measured 2.01 (order 1.0): the vortex core converges at first order, the lid
    layer at second. The lid corners are the cause (the error of the core follows what the corner links do:
    0.0066 U at 64^2 with the lid speed, 0.0034 U with half of it, which adds mass), not the bulk scheme (second
    order in the Taylor-Green test) nor the lid layer. No mass-exact corner treatment tried is second order."""
    coarse, middle, fine = (re100_profiles[n] for n in (64, 128, 256))
    assert np.abs(coarse - middle).max() / np.abs(middle - fine).max() > 2**1.8


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_lid_driven_cavity_re1000_against_ghia():
    """Re = 1000 on 256^2 against Ghia et al. (1982) Table I to 0.02 U (thin lid and wall layers, tau = 0.5077:
    BGK near its stability limit). Steady to 1e-6 per 2000 steps: even the slowest viscous mode of the box
    (decay time L^2 / (2 pi^2 nu) = 130,000 steps, 0.985 per 2000) leaves below 67 times that, 7e-5 U, under 0.4 %
    of the tolerance."""
    profile = steady_cavity_profile(1000, 256, 1e-6, GHIA_Y)
    assert np.abs(profile - GHIA_U[1000]).max() < 0.02


def strouhal(lift, dt_sample, diameter, speed):
    """St = f D / U from the mean period between upward zero crossings of the lift (linear interpolation)."""
    lift = np.asarray(lift) - np.mean(lift)
    up = np.flatnonzero((lift[:-1] < 0) & (lift[1:] >= 0))
    times = (up + lift[up] / (lift[up] - lift[up + 1])) * dt_sample
    return diameter / (np.diff(times).mean() * speed), len(up)


SteadyCylinder = namedtuple("SteadyCylinder", "cd cl length pressure_difference flux fields dx")


def steady_cylinder(cells_per_diameter, tol, u_max_lattice=0.05, wall="halfway", start=None, solver="lbm_bgk"):
    """2D-1 run to steady state (max change of u below ``tol`` of max |u| over 1000 steps) in the fluid ``solver``
    from the inlet parabola, or from ``start`` (a coarser SteadyCylinder: its fields interpolated onto this
    lattice). Cd and Cl
    on U_mean = 0.2 m/s, the recirculation length, the pressure difference between the front and rear points of
    the cylinder (the core's probes observer), the mass flux through sections at x = 0.1, 1.0, 2.0 m."""
    points = {name: schafer_turek_point(cells_per_diameter, point)
              for name, point in SCHAFER_TUREK_PRESSURE_POINTS.items()}
    probes = OutputSpec("probes", every=1, options={"points": points, "variables": ["pressure"]})
    sim = Simulation(schafer_turek(20, cells_per_diameter, u_max_lattice=u_max_lattice, wall=wall,
                                   outputs=[probes]).with_fluid_solver(solver))
    if start is None:
        parabolic_start(sim.fluid, 0.3)
    else:
        shift = schafer_turek_offset(cells_per_diameter) - schafer_turek_offset(0.1 / start.dx)
        refined_start(sim.fluid, start.fields, start.dx, shift)
    run_to_steady(sim, 1000, tol, 800_000)
    fx, fy = sim.fluid.obstacle_forces()["cylinder"]
    dynamic = 0.5 * 1.0 * 0.2**2 * 0.1  # rho U_mean^2 D / 2, U_mean = 0.2 m/s
    columns = [int(x / sim.fluid.units.dx) for x in (0.1, 1.0, 2.0)]  # sections at x = 0.1, 1.0, 2.0 m
    flux = [sim.fluid.lattice_moments(np.s_[:, i]) for i in columns]
    flux = np.array([(rho * ux).sum() for rho, ux, _ in flux])
    length = recirculation_length(sim.fluid, schafer_turek_point(cells_per_diameter, (0.2, 0.2)), 0.05)
    front, back = sim.observers["probes"].record(sim.time, sim.step_count)["pressure"]
    return SteadyCylinder(fx / dynamic, fy / dynamic, length, front - back, flux, sim.fluid.fields(),
                          sim.fluid.units.dx)


def schafer_turek_steady(cells_per_diameter, tol, u_max_lattice=0.05):
    """Cd, Cl, the recirculation length and the mass fluxes of :func:`steady_cylinder` (halfway wall)."""
    run = steady_cylinder(cells_per_diameter, tol, u_max_lattice)
    return run.cd, run.cl, run.length, run.flux


def within(value, bounds, relative):
    low, high = bounds
    return low * (1 - relative) <= value <= high * (1 + relative)


def assert_within_2d1_bands(run, *, drag, lift, length, pressure):
    """A SteadyCylinder's Cd, Cl, L_a and Delta p within the given relative margins of Schafer et al.'s 2D-1 bands,
    and its mass flux through the three sections constant to 1 %."""
    ref = SCHAFER_TUREK[20]
    for value, key, margin in ((run.cd, "drag_coefficient", drag), (run.cl, "lift_coefficient", lift),
                               (run.length, "recirculation_length", length),
                               (run.pressure_difference, "pressure_difference", pressure)):
        assert within(value, ref[key], margin), (key, value)
    assert np.ptp(run.flux) / run.flux.mean() < 0.01, run.flux


def test_schafer_turek_2d1_quick():
    """Schafer et al. (1996) 2D-1 (Re = 20, blockage 0.244) with D = 10 cells. The staircase disc of halfway
    bounce-back places the surface to within dx/2, an O(dx/D) error in the effective diameter (up to 10 % at
    D = 10): Cd within 10 % (measured 6.09, +9 %; it converges with D, full test), the lift (0.0104-0.011, from
    the 0.01 m off-centre position) of the right sign and size within a factor 3, mass flux through three
    sections equal to 1 %. Which cells the staircase holds depends on where the disc sits on the lattice, and the
    recirculation length follows: 0.0861 m with the disc's centre on a cell corner, 0.0936 m (+10 %) on a cell
    centre's column, where the benchmark's geometry puts it (cases.schafer_turek); L_a is checked at D = 40
    (full test) and with the interpolated wall below."""
    cd, cl, _, flux = schafer_turek_steady(10, 1e-4)
    ref = SCHAFER_TUREK[20]
    assert within(cd, ref["drag_coefficient"], 0.10), cd
    assert ref["lift_coefficient"][0] / 3 < cl < 3 * ref["lift_coefficient"][1], cl
    assert np.ptp(flux) / flux.mean() < 0.01, flux


@pytest.mark.full
@pytest.mark.long
def test_schafer_turek_2d1_full():
    """D = 20 and 40 cells at the same tau = 0.6 (U_m = 0.05 and 0.025 on the lattice: diffusive scaling, Mach
    halved with dx). The staircase disc gives a first-order error in Cd, so the check is on the first-order
    Richardson extrapolation 2 Cd(40) - Cd(20), which must lie within 1 % of Schafer et al.'s band, with the error
    at least 1.7 times smaller at D = 40; L_a at D = 40 within 3 %; mass flux constant to 1 %. Measured: BGK
    +3.40 % and +1.59 %, extrapolation 5.568; TRT +2.19 % and +1.01 %, 5.570.

    Not in acoustic scaling (the same U_m at every D): tau then grows with D (0.55, 0.6, 0.7 at
    D = 10, 20, 40), which moves BGK's bounce-back wall and TRT's odd relaxation rate, and the Mach error stays.
    The error then stops falling at first order (BGK +7.11, +3.40, +2.03 %; TRT +3.22, +2.19, +1.69 %), and
    which pair of resolutions passed depended on the operator (docs/validation/lbm_mrt.md)."""
    coarse, _, _, _ = schafer_turek_steady(20, 1e-5, u_max_lattice=0.05)
    fine, cl, length, flux = schafer_turek_steady(40, 1e-5, u_max_lattice=0.025)
    ref = SCHAFER_TUREK[20]
    assert within(2 * fine - coarse, ref["drag_coefficient"], 0.01), (coarse, fine)
    assert abs(coarse - 5.58) > 1.7 * abs(fine - 5.58), (coarse, fine)
    assert within(length, ref["recirculation_length"], 0.03), length
    assert np.ptp(flux) / flux.mean() < 0.01, flux


INTERPOLATED = "interpolated_quadratic"


def test_schafer_turek_2d1_interpolated_quick():
    """2D-1 with the cylinder's wall interpolated (Bouzidi et al. 2001, quadratic) at D = 10 cells, U_m = 0.05 on
    the lattice (tau = 0.55). The wall is second order, so the bounds are those of the full tests grown by their
    resolution's ratio squared: Cd and the pressure difference within 4 % of their bands (1 % at D = 20), Cl
    within 50 % and L_a within 10 % (the bands' own widths, +-3 % and +-0.6 %, grown 16 times from D = 40).
    Measured Cd 5.707 (+2.3 %), Cl 0.0136, dP 0.1151 (-1.8 %), L_a 0.0794 m (-5.7 %); halfway bounce-back on
    the same lattice gives Cl 0.017 (+55 %). Mass flux constant to 1 %."""
    assert_within_2d1_bands(steady_cylinder(10, 1e-4, wall=INTERPOLATED), drag=0.04, lift=0.5, length=0.10,
                            pressure=0.04)


@pytest.fixture(scope="module")
def interpolated_ladder():
    """2D-1 with the quadratic interpolated wall at tau = 0.6 on D = 10, 20, 40 cells (U_m = 0.1, 0.05, 0.025 on
    the lattice: diffusive scaling, so the Mach error falls with dx^2 too), each lattice started from the steady
    state of the one below, steady to 1e-5 over 1000 steps."""
    runs, start = {}, None
    for cells in (10, 20, 40):
        start = runs[cells] = steady_cylinder(cells, 1e-5, u_max_lattice=1.0 / cells, wall=INTERPOLATED,
                                              start=start)
    return runs


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d1_interpolated_converges_at_second_order(interpolated_ladder):
    """At fixed tau the interpolated wall's Cd converges at second order: the observed order
    log2((Cd10 - Cd20) / (Cd20 - Cd40)) (self-convergence: the band's own width, 0.36 %, is as large as the D = 40
    error) is at least 1.8, and the Richardson extrapolation (4 Cd40 - Cd20) / 3 lies in the band. Measured Cd
    5.869, 5.644, 5.596: order 2.24, extrapolation 5.580."""
    cd = {cells: run.cd for cells, run in interpolated_ladder.items()}
    order = np.log2((cd[10] - cd[20]) / (cd[20] - cd[40]))
    assert order >= 1.8, (cd, order)
    assert within((4 * cd[40] - cd[20]) / 3, SCHAFER_TUREK[20]["drag_coefficient"], 0.0), cd


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d1_interpolated_d40_inside_the_bands(interpolated_ladder):
    """D = 40 (tau = 0.6): Cl and the pressure difference between the front and rear points (the probes
    observer at the benchmark's two points on the cylinder's surface, in front of it and behind it) inside
    Schafer et al.'s bands, L_a within 1 % of its band, mass flux constant to 1 %. Measured Cl 0.01066,
    Delta p 0.11747 Pa, L_a 0.08449 m."""
    run, ref = interpolated_ladder[40], SCHAFER_TUREK[20]
    assert within(run.cl, ref["lift_coefficient"], 0.0), run.cl
    assert within(run.pressure_difference, ref["pressure_difference"], 0.0), run.pressure_difference
    assert within(run.length, ref["recirculation_length"], 0.01), run.length
    assert np.ptp(run.flux) / run.flux.mean() < 0.01, run.flux


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
@pytest.mark.xfail(strict=True, reason="Cd at D = 40, tau = 0.6 (BGK) is 5.596, 0.1 % above the band")
def test_schafer_turek_2d1_interpolated_d40_drag_inside_the_band(interpolated_ladder):
    """The issue's target: Cd inside 5.57-5.59 at D = 40. With BGK at tau = 0.6 the wall's second-order error
    leaves +0.29 % from 5.58 (measured 5.596, the D = 20 error +1.1 % over four); BGK's error grows with tau
    (D = 20: +0.5 % at tau = 0.55), so a smaller tau or TRT may bring it inside; not measured at D = 40. Expected
    to fail until then."""
    run = interpolated_ladder[40]
    assert within(run.cd, SCHAFER_TUREK[20]["drag_coefficient"], 0.0), run.cd


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d1_interpolated_trt_at_d40_inside_the_drag_and_lift_bands():
    """The issue's target with lbm_trt (Lambda = 3/16): quadratic interpolated wall, tau = 0.55 on D = 10, 20, 40
    (U_m = 0.5 / D on the lattice, so the Mach error at D = 40 is a quarter of the tau = 0.6 ladder's), each
    lattice started from the one below. At D = 40 Cd, Cl and L_a inside Schafer et al.'s bands; Delta p within
    1 % (measured 0.5 % below its band, converging from below at order 1.4 over the ladder: 0.10846, 0.11433,
    0.11662 Pa). Measured Cd 5.5952, 5.5844, 5.5812; Cl 0.01216, 0.01075, 0.01059; L_a 0.08441 m at D = 40.
    BGK cannot run this ladder: at tau = 0.55 on D = 40 it diverges at the Zou-He inlet within 900 steps."""
    start = None
    for cells in (10, 20, 40):
        start = steady_cylinder(cells, 1e-5, u_max_lattice=0.5 / cells, wall=INTERPOLATED, start=start,
                                solver="lbm_trt")
    assert_within_2d1_bands(start, drag=0.0, lift=0.0, length=0.0, pressure=0.01)


@pytest.mark.full
@pytest.mark.long
def test_schafer_turek_2d1_interpolated_d20_within_one_percent():
    """D = 20 with U_m = 0.025 on the lattice (tau = 0.55), started from D = 10 at the same tau: Cd within 1 % of
    the band (measured 5.606, +0.5 % from 5.58; at tau = 0.6 it is 5.644, +1.1 %: BGK's error at a given D
    grows with tau)."""
    coarse = steady_cylinder(10, 1e-5, u_max_lattice=0.05, wall=INTERPOLATED)
    run = steady_cylinder(20, 1e-5, u_max_lattice=0.025, wall=INTERPOLATED, start=coarse)
    assert within(run.cd, SCHAFER_TUREK[20]["drag_coefficient"], 0.01), run.cd


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d2_strouhal():
    """2D-2 (Re = 100 on the mean speed 1 m/s): periodic shedding with St = f D / U_mean in 0.295-0.305
    (Schafer et al. 1996, Table 5). D = 40 cells with U_m = 0.075 on the lattice (tau = 0.56). Coarser lattices
    need tau -> 1/2 (D = 20, U_m = 0.05: tau = 0.52) or a faster lattice flow (D = 30, U_m = 0.1), and both end
    with the divergence error in the impulsive start (Mach > 0.3 beside the cylinder). Allowed 3 % outside the
    band (lattice resolution)."""
    sim = Simulation(schafer_turek(100, 40, u_max_lattice=0.075))
    parabolic_start(sim.fluid, 1.5)
    sample = 20
    sim.advance(45_000)
    lift = []
    for _ in range(16_000 // sample):
        sim.advance(sample)
        lift.append(sim.fluid.obstacle_forces()["cylinder"][1])
    st, periods = strouhal(lift, sample * sim.fluid.dt, 0.1, 1.0)
    assert periods >= 5
    assert within(st, SCHAFER_TUREK[100]["strouhal"], 0.03), st


def shedding_cylinder(cells_per_diameter, u_max_lattice, wall, spin_up=6.0, sampled=3.0, every=5, solver="lbm_bgk"):
    """2D-2 from the inlet parabola in the fluid ``solver``: ``spin_up`` s of flow, then Cd and Cl (on U_mean =
    1 m/s) every ``every`` steps for ``sampled`` s. Returns St from the lift's zero crossings, the number of
    periods, and the largest Cd and Cl over the last two whole periods."""
    sim = Simulation(schafer_turek(100, cells_per_diameter, u_max_lattice=u_max_lattice,
                                   wall=wall).with_fluid_solver(solver))
    parabolic_start(sim.fluid, 1.5)
    sim.advance(int(round(spin_up / sim.fluid.dt)))
    dynamic = 0.5 * 1.0 * 1.0**2 * 0.1
    coefficients = []
    for _ in range(int(round(sampled / sim.fluid.dt)) // every):
        sim.advance(every)
        coefficients.append(np.array(sim.fluid.obstacle_forces()["cylinder"]) / dynamic)
    drag, lift = np.array(coefficients).T
    st, periods = strouhal(lift, every * sim.fluid.dt, 0.1, 1.0)
    centred = lift - lift.mean()
    up = np.flatnonzero((centred[:-1] < 0) & (centred[1:] >= 0))
    last = slice(up[-3], up[-1] + 1)
    return st, periods, drag[last].max(), lift[last].max()


@pytest.fixture(scope="module")
def interpolated_shedding():
    """2D-2 with the quadratic interpolated wall at D = 20 and 40 (:func:`shedding_cylinder`: 6 s of spin-up from
    the inlet parabola, 3 s sampled, 9 periods). U_m = 0.1 on the lattice at D = 20 (tau = 0.54); at D = 40 the
    impulsive start then passes Mach 0.3 beside the cylinder, so U_m = 0.075 there (tau = 0.56)."""
    return {20: shedding_cylinder(20, 0.1, INTERPOLATED), 40: shedding_cylinder(40, 0.075, INTERPOLATED)}


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d2_interpolated_strouhal_and_lift(interpolated_shedding):
    """St inside the band at D = 20 and 40 (Schafer et al. 1996, Table 5), and at D = 40 the largest Cl of a
    period within 2 % of its band (the issue's bound; a second-order wall leaves a quarter of the D = 20 error
    there). Measured St 0.3038 and 0.3023, Cl max 0.986 (-0.4 %) and 1.015 (+0.5 %)."""
    ref = SCHAFER_TUREK[100]
    for cells, (st, periods, _, cl_max) in interpolated_shedding.items():
        assert periods >= 8 and within(st, ref["strouhal"], 0.0), (cells, st, periods)
    assert within(interpolated_shedding[40][3], ref["lift_coefficient_max"], 0.02), interpolated_shedding[40]


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_schafer_turek_2d2_interpolated_drag_maximum():
    """The issue's target: at D = 40 the largest Cd of a period within 2 % of the band 3.22-3.24. Two errors kept
    the runs above (3.344 at D = 20, U_m 0.1; 3.332 at D = 40, U_m 0.075, BGK) that the wall's resolution does not
    explain: the lattice's compressibility, which raises the mean drag with Mach^2 (TRT at D = 40: mean Cd 3.250 at
    U_m 0.075, 3.212 at 0.025), and the sound waves of the impulsive start, which the reflecting inlet and outlet
    keep and a viscosity near tau = 1/2 barely damps (after 6 s of spin-up they add 0.05 to Cd max at D = 40,
    U_m 0.025; after 15 s nothing above 0.001 is left at 19-85 Hz). So: lbm_trt at U_m = 0.025 on the lattice
    (tau = 0.52) and 15 s of spin-up. Measured Cd max 3.243 (0.1 % above
    the band), Cl max 0.991, St 0.3015 (9 min on one thread)."""
    st, periods, cd_max, cl_max = shedding_cylinder(40, 0.025, INTERPOLATED, spin_up=15.0, solver="lbm_trt")
    ref = SCHAFER_TUREK[100]
    assert periods >= 8 and within(st, ref["strouhal"], 0.0), (st, periods)
    assert within(cd_max, ref["drag_coefficient_max"], 0.02), cd_max
    assert within(cl_max, ref["lift_coefficient_max"], 0.02), cl_max


def thesis_cylinder(reynolds, scale, tol=1e-6, limit=200_000):
    """L/d (from the rear point), drag, lift and the mass flux at three sections of the steady thesis channel."""
    sim = Simulation(thesis_channel(reynolds, scale=scale))
    parabolic_start(sim.fluid, 0.1)
    run_to_steady(sim, 1000, tol, limit)
    fluid = sim.fluid
    sections = [int(25 * scale), int(250 * scale), int(450 * scale)]
    flux = np.array([(rho * ux).sum() for rho, ux, _ in (fluid.lattice_moments(np.s_[:, i]) for i in sections)])
    fx, fy = fluid.obstacle_forces()["cylinder"]
    length = recirculation_length(fluid, (50 * scale, 50 * scale), 10 * scale) / (20 * scale)
    return length, fx, fy, flux


#: The thesis's closed-wake lengths S/d in this channel (section 4.2, after its Fig. 4.10), read to one decimal
#: off its streamline plots, without saying where S starts. Measured from the cylinder's centre, ours agree with
#: them; from the rear point, as Taneda's (1956) are, they could not (they are half a diameter shorter).
THESIS_WAKE = {25: 1.4, 45: 2.2}
#: How the thesis's lengths grow with Re (per unit Re), for the resolution's effect below.
THESIS_WAKE_SLOPE = (THESIS_WAKE[45] - THESIS_WAKE[25]) / (45 - 25)


def wake_tolerance(reynolds, diameter_cells):
    """The thesis's rounding (0.05 d) plus our staircase cylinder's first-order error: halfway bounce-back puts the
    wall within dx/2 of the surface, so the effective diameter is d (1 + e) with |e| <= dx / d. S grows with it
    directly and through Re = u_max d_eff / nu: dS/d = e (S/d + Re dS/dRe)."""
    error = 1.0 / diameter_cells
    return 0.05 + error * (THESIS_WAKE[reynolds] + reynolds * THESIS_WAKE_SLOPE)


def wake_from_centre(length_from_rear):
    return length_from_rear + 0.5


@pytest.mark.filterwarnings("ignore:.*Mach")
def test_thesis_cylinder_quick():
    """CYLINDER.CPP at 0.4 of its resolution (200 x 40, d = 8), Re = 25 on u_max: a steady symmetric closed wake
    (the cylinder is on the axis: |lift| < 1e-3 drag) whose length from the centre is the thesis's S/d = 1.4 to
    within wake_tolerance, mass flux constant to 1 % along the channel."""
    length, fx, fy, flux = thesis_cylinder(25, 0.4, tol=1e-4)
    assert abs(wake_from_centre(length) - THESIS_WAKE[25]) < wake_tolerance(25, 8), length
    assert abs(fy) < 1e-3 * fx
    assert np.ptp(flux) / flux.mean() < 0.01, flux


@pytest.mark.full
@pytest.mark.long
@pytest.mark.filterwarnings("ignore:.*Mach")
def test_thesis_cylinder_recirculation_full():
    """CYLINDER.CPP (500 x 100, d = 20, blockage 0.2) at Re = 5, 25, 45 on u_max. Re = 5 (3.3 on the mean speed)
    has no wake: unconfined flow separates only above Re ~ 6.3 (Sen, Mittal & Biswas 2009), and the thesis saw
    none either. At Re = 25 and 45 the wake's length from the cylinder's centre is the thesis's S/d within
    wake_tolerance (d = 20); mass flux is constant to 1 %. Steady to 1e-4 per 1000 steps, as the quick test: the
    slowest mode of the channel (H^2 / (pi^2 nu) = 23,000 steps at Re = 45) then leaves a velocity error below
    2.5e-3 of u_max, a tenth of the wake tolerance's share of the wake length."""
    lengths = {}
    for reynolds in (5, 25, 45):
        lengths[reynolds], fx, fy, flux = thesis_cylinder(reynolds, 1.0, tol=1e-4)
        assert np.ptp(flux) / flux.mean() < 0.01, (reynolds, flux)
        assert abs(fy) < 1e-3 * fx
    assert lengths[5] == 0.0
    for reynolds, expected in THESIS_WAKE.items():
        assert abs(wake_from_centre(lengths[reynolds]) - expected) < wake_tolerance(reynolds, 20), lengths
