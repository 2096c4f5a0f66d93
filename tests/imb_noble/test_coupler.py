"""The coupler on its own, with the numpy fluid and disc doubles of doubles.py (lattice units: dx = dt = 1)."""

import math

import numpy as np
import pytest
from hybrid2d_core import SceneError
from hybrid2d_core.units import Units

from .doubles import FreeDiscs, PeriodicBGK, equilibrium
from hybrid2d_imb_noble.coupler import NobleCoupler
from hybrid2d_imb_noble.params import CouplerParams

LATTICE = Units(dx=1.0, dt=1.0, rho0=1.0)


def coupled(fluid, discs, **options):
    ny, nx = fluid.shape
    return NobleCoupler(fluid, discs, CouplerParams(**options), (True, True), np.zeros((discs.count, 2)),
                        (float(nx), float(ny)))


def run(coupler, fluid, discs, steps):
    for _ in range(steps):
        coupler.map_particles()
        fluid.step()
        coupler.exchange()
        discs.step(1.0)


@pytest.mark.validation
@pytest.mark.parametrize("operator", ["noble", "superposition"])
def test_galilean_invariance_disc_moving_with_the_flow(operator):
    # f = feq(rho, U) everywhere and v_s = U make Omega^S vanish identically: the force is round-off, while the
    # disc crosses 15 cells (and the periodic side) so that the fractions change every step. The coupler takes
    # v_s from the displacement over a step, which carries the round-off eps |x| / dt ~ 2e-16 * 35 of a position
    # of 35 cells; the interior fluid (pi r^2 = 113 cells) turns it into a force ~ 113 * 8e-15 = 1e-12, i.e.
    # 5e-11 of rho U^2 d / 2: bound 1e-9.
    velocity = (0.05, 0.02)
    fluid = PeriodicBGK((40, 40), 0.7, LATTICE, velocity=velocity)
    discs = FreeDiscs(np.array([[30.3, 19.7]]), np.array([6.0]), np.array([1.5 * math.pi * 36]),
                      velocity=np.array([velocity]))
    coupler = coupled(fluid, discs, solid_operator=operator)
    scale = 0.5 * np.hypot(*velocity) ** 2 * 12.0  # rho U^2 d / 2
    worst = 0.0
    for _ in range(300):
        run(coupler, fluid, discs, 1)
        worst = max(worst, np.abs(coupler.force).max() / scale, abs(coupler.torque[0]) / (scale * 6.0))
    assert worst < 1e-9
    np.testing.assert_allclose(discs.velocity[0], velocity, rtol=1e-10)


@pytest.mark.validation
def test_momentum_of_fluid_and_disc_is_conserved():
    # No external force: what the solid term takes from the fluid, the disc gets (Eqs. 2.42 with the sign of the
    # removed momentum), so fluid + disc momentum is constant to round-off. The disc starts moving into a fluid
    # that moves the other way, collides with its own wake across the periodic sides and spins.
    rng = np.random.default_rng(0)
    fluid = PeriodicBGK((24, 32), 0.6, LATTICE, velocity=(-0.01, 0.005))
    fluid.f *= 1 + 1e-3 * rng.standard_normal(fluid.f.shape)
    discs = FreeDiscs(np.array([[11.2, 12.7]]), np.array([4.3]), np.array([1.3 * math.pi * 4.3**2]),
                      velocity=np.array([[0.03, -0.01]]), spin=np.array([0.002]))
    coupler = coupled(fluid, discs)

    def total():
        return fluid.momentum() + discs.mass[:, None] * discs.velocity

    start = total().sum(axis=0)
    scale = np.abs(fluid.momentum()).sum() + np.abs(discs.mass[:, None] * discs.velocity).sum()
    run(coupler, fluid, discs, 2000)
    assert np.abs(total().sum(axis=0) - start).max() / scale < 1e-10
    assert np.abs(discs.velocity[0] - [0.03, -0.01]).max() > 1e-3  # the disc did exchange momentum


@pytest.mark.validation
def test_disc_across_a_periodic_side_gets_the_full_force():
    # The periodic lattice is invariant under whole-cell shifts: a disc whose box wraps around the west/south
    # corner must feel, step by step, the force of the same disc shifted into the middle (to round-off).
    histories = []
    for centre in ((2.3, 1.6), (22.3, 21.6)):
        fluid = PeriodicBGK((40, 48), 0.8, LATTICE, acceleration=(2e-5, 0.0))
        discs = FreeDiscs(np.array([centre]), np.array([5.0]), np.array([1.0]), fixed=np.array([True]))
        coupler = coupled(fluid, discs)
        history = []
        for _ in range(200):
            run(coupler, fluid, discs, 1)
            history.append(np.r_[coupler.force[0], coupler.torque])
        histories.append(np.array(history))
    assert histories[0][-1, 0] > 0  # drag points downstream (along the body force)
    scale = np.abs(histories[1][:, 0]).max()  # round-off is relative to the drag, not to the tiny lift
    np.testing.assert_allclose(histories[0], histories[1], rtol=1e-9, atol=1e-9 * scale)


@pytest.mark.validation
def test_spinning_disc_torque_against_circular_couette():
    # A disc of radius a spinning at Omega inside a fixed cylinder of radius b (bounce-back nodes beyond
    # b + 1/2, i.e. the halfway wall at r ~ b) reaches the circular Couette torque per unit depth
    # T = -4 pi mu Omega a^2 b^2 / (b^2 - a^2) (e.g. Batchelor 1967, section 4.5), opposite to the spin.
    # Tolerance: the solid-fraction boundary sits within a fraction delta of a cell of r = a, and T ~ a^2, so
    # |dT/T| ~ 2 delta / a (1 + a^2 / (b^2 - a^2)); delta <= 0.2 at a = 6 gives 7.5 %. It halves with a
    # (the full test checks a = 12).
    a, b, tau = 6.0, 18.0, 1.0
    error = couette_torque_error(a, b, tau)
    assert abs(error) < 0.075


def couette_torque_error(a, b, tau):
    n = int(2 * b + 6)
    y, x = np.mgrid[0:n, 0:n] + 0.5
    centre = n / 2
    fluid = PeriodicBGK((n, n), tau, LATTICE, wall=np.hypot(x - centre, y - centre) > b + 0.5)
    omega = 0.005 / a
    discs = FreeDiscs(np.array([[centre, centre]]), np.array([a]), np.array([1.0]), spin=np.array([omega]),
                      fixed=np.array([True]))
    coupler = coupled(fluid, discs)
    nu = (tau - 0.5) / 3
    run(coupler, fluid, discs, int(3 * (b - a) ** 2 / nu))  # three diffusion times across the gap
    analytic = -4 * math.pi * nu * omega * a**2 * b**2 / (b**2 - a**2)
    assert coupler.torque[0] * omega < 0
    return coupler.torque[0] / analytic - 1


@pytest.mark.full
@pytest.mark.validation
def test_spinning_disc_torque_converges_with_resolution():
    coarse, fine = couette_torque_error(6.0, 18.0, 1.0), couette_torque_error(12.0, 36.0, 1.0)
    assert abs(fine) < 0.6 * abs(coarse) and abs(fine) < 0.03


@pytest.mark.validation
@pytest.mark.parametrize("operator, start_up", [("noble", 10), ("odd_bounce_reset", 30)])
def test_free_spinning_disc_slows_down_without_reversing(operator, start_up):
    # The fluid inside the disc starts at rest, so the first steps share the disc's angular momentum with it
    # (the interior fluid has the inertia of a disc of the fluid's density); after that the exterior fluid
    # brakes the disc: the torque opposes the spin and the spin falls monotonically, without reversing. The
    # start-up rings: the torque alternates in sign for about 5 steps with the noble operator and 20 with the odd
    # bounce-back, whose partly covered cells reflect the rim's momentum (docs/imb_noble.md).
    fluid = PeriodicBGK((32, 32), 0.8, LATTICE)
    radius = 6.0
    mass = 2.0 * math.pi * radius**2
    discs = FreeDiscs(np.array([[16.0, 16.0]]), np.array([radius]), np.array([mass]), spin=np.array([0.004]))
    coupler = coupled(fluid, discs, solid_operator=operator)
    run(coupler, fluid, discs, start_up)
    spins, torques = [], []
    for _ in range(300):
        run(coupler, fluid, discs, 1)
        spins.append(discs.spin[0])
        torques.append(coupler.torque[0])
    spins = np.array(spins)
    assert np.all(np.array(torques) < 0)
    assert np.all(np.diff(spins) < 0) and 0 < spins[-1] < 0.2 * 0.004


def test_shared_cells_are_capped_and_the_field_holds_the_area():
    # Two touching discs (their boxes share the column x = 15) and a third that overlaps the second by a lens:
    # the field is capped at 1, each cell is told to the fluid once, the first disc's cells hold exactly pi r^2,
    # and the lens is counted once where cells are wholly inside it, so the total lies between
    # 3 pi r^2 - lens and 3 pi r^2.
    fluid = PeriodicBGK((30, 40), 0.8, LATTICE)
    r, d = 5.0, 9.0
    discs = FreeDiscs(np.array([[10.0, 15.0], [20.0, 15.0], [20.0 + d, 15.0]]), np.full(3, r), np.ones(3),
                      fixed=np.ones(3, bool))
    coupler = coupled(fluid, discs)
    coupler.map_particles()
    field = coupler.solid_fraction()
    assert field.max() == 1.0
    assert np.unique(coupler.cell_map.cells).size == coupler.cell_map.cells.size
    assert field[:, :15].sum() == pytest.approx(math.pi * r**2, rel=1e-12)
    lens = 2 * r**2 * math.acos(d / (2 * r)) - 0.5 * d * math.sqrt(4 * r**2 - d**2)
    assert 3 * math.pi * r**2 - lens - 1e-9 <= field.sum() < 3 * math.pi * r**2 - 0.5 * lens


@pytest.mark.validation
@pytest.mark.parametrize("operator, weighting", [("noble", "fraction"), ("noble", "noble"),
                                                  ("odd_bounce", "viscous")])
def test_buoyancy_from_a_hydrostatic_fluid(operator, weighting):
    # A fluid carrying gravity between two walls settles to hydrostatic equilibrium; a fixed disc in it then feels
    # rho g sum_n B_n upwards with the noble operator: the Archimedes force of the weighted solid area. With B = eps
    # that is pi r^2 (exact Archimedes); with Eq. 2.40 it is short by sum (eps - B) over the boundary cells,
    # O(dx / r) (7.7 % at r = 6, tau = 0.8). Tolerance 2e-3: the hydrostatic density varies by 2 g H / cs^2 ~ 4e-3
    # and the residual flow after 2000 steps from the hydrostatic start. The odd bounce-back's fully covered cells
    # are impermeable, so the buoyancy is rho g times the area its wall encloses: pi r^2 within 2 delta / r for a
    # wall within delta = 0.1 cell of the disc's (3.3 % at r = 6; measured -1.3 %).
    g, radius, tau = 1e-5, 6.0, 0.8
    wall = np.zeros((64, 40), bool)
    wall[0] = wall[-1] = True
    fluid = PeriodicBGK((64, 40), tau, LATTICE, acceleration=(0.0, -g), wall=wall)
    height = np.arange(64)[:, None] + 0.5 + np.zeros((1, 40))
    fluid.f = equilibrium(np.exp(-3 * g * (height - 32)), np.zeros((2, 64, 40)))  # cs^2 drho/dy = -rho g
    discs = FreeDiscs(np.array([[20.3, 31.7]]), np.array([radius]), np.array([1.0]), fixed=np.array([True]))
    coupler = coupled(fluid, discs, solid_operator=operator, weighting=weighting)
    run(coupler, fluid, discs, 2000)
    archimedes = g * math.pi * radius**2
    if operator == "odd_bounce":
        assert coupler.force[0, 1] == pytest.approx(archimedes, rel=2 * 0.1 / radius)
    else:
        m = coupler.cell_map
        eps = np.minimum(1.0, np.add.reduceat(m.fraction, m.cell_start[:-1]))
        weights = eps if weighting == "fraction" else eps * (tau - 0.5) / ((1 - eps) + (tau - 0.5))
        assert coupler.force[0, 1] == pytest.approx(g * weights.sum(), rel=2e-3)
        if weighting == "fraction":
            assert coupler.force[0, 1] == pytest.approx(archimedes, rel=2e-3)
    assert abs(coupler.force[0, 0]) < 1e-6 * coupler.force[0, 1]


def test_the_solid_term_defaults_to_the_odd_bounce_back_for_fixed_discs_only():
    fluid = PeriodicBGK((30, 30), 0.8, LATTICE)
    fixed = coupled(fluid, FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1), fixed=np.ones(1, bool)))
    assert (fixed.params.solid_operator, fixed.params.weighting) == ("odd_bounce", "viscous")
    free = coupled(fluid, FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1)))
    assert (free.params.solid_operator, free.params.weighting) == ("noble", "noble")
    reset = coupled(fluid, FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1)),
                    solid_operator="odd_bounce_reset")
    assert (reset.params.solid_operator, reset.params.weighting) == ("odd_bounce_reset", "viscous")
    # the odd bounce-back reflects most of the momentum inside a disc about the disc's, which feeds a moving disc's
    # motion back on itself: refused, naming its variant for moving discs
    with pytest.raises(SceneError, match="fixed discs only.*odd_bounce_reset"):
        coupled(fluid, FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1)), solid_operator="odd_bounce")


def test_the_solid_velocity_is_the_mean_over_one_fluid_step_or_two_with_the_odd_bounce_reset():
    # A disc moving at 0.01 cells per step for two steps, then stopped: the noble operator's v_s is the last step's
    # mean (0 at once), the odd bounce-back's for moving discs the mean over the last two (half, then 0); the
    # first map takes the state's velocity.
    for operator, expected in (("noble", [0.01, 0.01, 0.01, 0.0, 0.0]),
                               ("odd_bounce_reset", [0.01, 0.01, 0.01, 0.005, 0.0])):
        fluid = PeriodicBGK((30, 30), 0.8, LATTICE)
        discs = FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1), velocity=np.array([[0.01, 0.0]]))
        coupler = coupled(fluid, discs, solid_operator=operator)
        seen = []
        for shift in (0.01, 0.01, 0.0, 0.0, 0.0):
            coupler.map_particles()
            seen.append(coupler._disc_velocity[0, 0])
            discs.position[0, 0] += shift
        np.testing.assert_allclose(seen, expected, rtol=0, atol=1e-12)


class CopyingBGK(PeriodicBGK):
    """A fluid that keeps a copy of the cells it is handed (SupportsPartialSaturation: the coupler may reuse its
    array) and rebuilds its index of them (``indexed``) only when the next cells differ, as lbm_bgk does."""

    indexed: np.ndarray = None

    def set_coupled_cells(self, cells, weight, solid_velocity, operator, fraction=None):
        if not np.array_equal(self.cells, cells):
            self.cells = np.array(cells)
            self.indexed = np.array(cells)
        self.weight, self.solid_velocity, self.solid_operator = weight, solid_velocity, operator
        self.fraction = weight if fraction is None else fraction


def test_the_fluid_sees_every_change_of_the_covered_cells():
    # The map is written into arrays the coupler reuses from step to step; the fluid must still be told each
    # change of the covered cells, also after steps where nothing changed.
    fluid = CopyingBGK((30, 30), 0.8, LATTICE)
    discs = FreeDiscs(np.array([[10.2, 12.3]]), np.array([4.0]), np.ones(1))  # moved by hand below
    coupler = coupled(fluid, discs)
    for shift in (0.0, 0.0, 0.0, 2.0, 2.0, 3.5, 3.5, 3.5, 6.0):
        discs.position[:] = [10.2 + shift, 12.3]
        coupler.map_particles()
        np.testing.assert_array_equal(fluid.indexed, coupler.cell_map.cells)


@pytest.mark.parametrize("options, seen", [({"hydrodynamic_ratio": 0.8}, 4.0), ({"hydrodynamic_reduction": 1.5}, 3.5)])
def test_the_fluid_sees_the_hydrodynamic_radius(options, seen):
    # A disc of contact radius 5 seen smaller by the fluid covers exactly the cells of a disc of radius r_h: the
    # exact fractions hold pi r_h^2, and the load on it is, step by step, that of a disc of radius r_h at ratio 1
    # (the contact radius enters nothing the fluid computes; bit for bit).
    histories, fields = [], []
    for radius, params in ((5.0, options), (seen, {})):
        fluid = PeriodicBGK((36, 40), 0.8, LATTICE, acceleration=(2e-5, 0.0))
        discs = FreeDiscs(np.array([[17.3, 15.6]]), np.array([radius]), np.array([1.0]), fixed=np.array([True]))
        coupler = coupled(fluid, discs, **params)
        history = []
        for _ in range(100):
            run(coupler, fluid, discs, 1)
            history.append(np.r_[coupler.force[0], coupler.torque])
        histories.append(np.array(history))
        fields.append(coupler.solid_fraction())
    assert fields[0].sum() == pytest.approx(math.pi * seen**2, rel=1e-12)
    np.testing.assert_array_equal(fields[0], fields[1])
    np.testing.assert_array_equal(histories[0], histories[1])
    assert histories[0][-1, 0] > 0
