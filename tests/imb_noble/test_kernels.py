"""The imb_noble kernels against plain numpy oracles (marked ``kernel``; small enough for NUMBA_DISABLE_JIT=1)."""

import math

import numpy as np
import pytest

from hybrid2d_imb_noble import kernels
from hybrid2d_imb_noble.coupler import Workspace, build_cell_map, lattice_scratch

pytestmark = pytest.mark.kernel



def chord_area_oracle(x0, y0, x1, y1, r, samples=400_000):
    """Midpoint rule over x of the chord clipped to [y0, y1]: error O(h^1.5) near x = +-r, below 1e-8 here."""
    x = x0 + (np.arange(samples) + 0.5) * (x1 - x0) / samples
    s = np.sqrt(np.clip(r * r - x * x, 0.0, None))
    inside = r * r - x * x > 0
    length = np.clip(np.minimum(s, y1) - np.maximum(-s, y0), 0.0, None) * inside
    return length.sum() * (x1 - x0) / samples


def test_exact_area_matches_the_integral_oracle():
    rng = np.random.default_rng(1)
    for _ in range(40):
        r = rng.uniform(0.3, 6.0)
        x0, y0 = rng.uniform(-r - 1, r, size=2)
        x1, y1 = x0 + rng.uniform(0.1, 2.5), y0 + rng.uniform(0.1, 2.5)
        got = kernels.disc_square_area(x0, y0, x1, y1, r)
        assert got == pytest.approx(chord_area_oracle(x0, y0, x1, y1, r), abs=1e-7)


def test_exact_area_special_cases():
    # whole disc inside the rectangle, rectangle inside the disc, a half and a quarter disc: closed values
    assert kernels.disc_square_area(-3, -3, 3, 3, 2.0) == pytest.approx(math.pi * 4, rel=1e-14)
    assert kernels.disc_square_area(-0.5, -0.5, 0.5, 0.5, 2.0) == pytest.approx(1.0, rel=1e-14)
    assert kernels.disc_square_area(0, -3, 3, 3, 2.0) == pytest.approx(math.pi * 2, rel=1e-14)
    assert kernels.disc_square_area(0, 0, 3, 3, 2.0) == pytest.approx(math.pi, rel=1e-14)
    assert kernels.disc_square_area(2.0, 0, 3, 3, 2.0) == 0.0


@pytest.mark.parametrize("radius, centre", [(5.0, (10.0, 10.0)), (3.7, (7.31, 8.92)), (6.0, (0.4, 9.5))])
def test_exact_fractions_sum_to_the_disc_area(radius, centre):
    # a periodic 20 x 20 lattice: the disc at (0.4, 9.5) crosses the west side and covers cells on both sides
    m = build_cell_map(np.array([centre]), np.array([radius]), (20, 20), (True, True), kernels.EXACT, 1)
    assert m.fraction.sum() == pytest.approx(math.pi * radius**2, rel=1e-12)
    assert np.all((m.fraction > 0) & (m.fraction <= 1))
    ny, nx = 20, 20
    ix, iy = m.cells % nx, m.cells // nx
    # arms are cell centre - disc centre, unwrapped: |arm| <= r + sqrt(2)/2 for every covered cell
    arm = np.repeat(m.cells, np.diff(m.cell_start))
    assert np.all(np.hypot(*m.arm.T) <= radius + math.sqrt(0.5) + 1e-12)
    # wrapped cells of each entry agree with the unwrapped arm modulo the lattice
    entry_cells = arm
    assert np.all((np.round(m.arm[:, 0] + centre[0] - 0.5) % nx) == entry_cells % nx)
    assert np.all((np.round(m.arm[:, 1] + centre[1] - 0.5) % ny) == entry_cells // nx)
    if centre[0] < radius:
        assert ix.max() == nx - 1 and ix.min() == 0


def _random_cells(rng, count, radius):
    """Cell centres (relative to the disc centre) scattered across the disc boundary."""
    angle = rng.uniform(0, 2 * np.pi, count)
    distance = radius + rng.uniform(-0.8, 0.8, count)
    return distance * np.cos(angle), distance * np.sin(angle)


def test_subcell_sampling_error_is_bounded_and_falls_with_n():
    # A boundary arc of length <= 2 (radius >= 2) crosses at most 2 * 2 n + 4 of the n^2 sub-cells, each
    # misclassified by at most 1/n^2: |error| <= (4 n + 4) / n^2. The mean error must also fall as n grows.
    rng = np.random.default_rng(2)
    radius = 5.0
    dx, dy = _random_cells(rng, 300, radius)
    exact = np.array([kernels.cell_fraction(a, b, radius, kernels.EXACT, 1) for a, b in zip(dx, dy)])
    mean_errors = []
    for n in (4, 16):
        approx = np.array([kernels.cell_fraction(a, b, radius, kernels.SUBCELL, n) for a, b in zip(dx, dy)])
        error = np.abs(approx - exact)
        assert error.max() <= (4 * n + 4) / n**2
        mean_errors.append(error.mean())
    assert mean_errors[1] < 0.5 * mean_errors[0]


def test_distance_ramp_error_is_bounded():
    # The ramp is exact for a straight boundary along a lattice axis; at 45 degrees a straight boundary differs
    # from it by at most (sqrt(2)/2 - 1/2)^2 = 0.043 (the corner triangle); the curvature of a disc of radius r
    # adds at most the sagitta over one cell, 1/(4 r) for r = 5: bound 0.043 + 0.05.
    rng = np.random.default_rng(3)
    radius = 5.0
    dx, dy = _random_cells(rng, 400, radius)
    exact = np.array([kernels.cell_fraction(a, b, radius, kernels.EXACT, 1) for a, b in zip(dx, dy)])
    ramp = np.array([kernels.cell_fraction(a, b, radius, kernels.DISTANCE, 1) for a, b in zip(dx, dy)])
    assert np.abs(ramp - exact).max() <= (math.sqrt(0.5) - 0.5) ** 2 + 0.25 / radius


def test_closed_axis_clips_the_box():
    m = build_cell_map(np.array([[1.0, 5.0]]), np.array([2.5]), (10, 10), (False, False), kernels.EXACT, 1)
    assert np.all(m.cells % 10 <= 4)
    assert m.fraction.sum() < math.pi * 2.5**2  # the part beyond the west side is not a lattice cell


def box_fractions_oracle(px, py, radius, box, method, subcells):
    """Per box cell, row by row: the midpoint-rule area (exact), the share of sub-cell centres inside, or the
    distance ramp, in plain numpy."""
    out = []
    for d in range(px.size):
        ix0, iy0, width, height = box[d]
        r = radius[d]
        for j in range(height):
            y0 = iy0 + j - py[d]
            for i in range(width):
                x0 = ix0 + i - px[d]
                if method == kernels.EXACT:
                    out.append(chord_area_oracle(x0, y0, x0 + 1, y0 + 1, r, samples=20_000))
                elif method == kernels.SUBCELL:
                    s = (np.arange(subcells) + 0.5) / subcells
                    sx, sy = np.meshgrid(x0 + s, y0 + s)
                    out.append(np.mean(sx**2 + sy**2 < r * r))
                else:
                    out.append(np.clip(r + 0.5 - np.hypot(x0 + 0.5, y0 + 0.5), 0.0, 1.0))
    return np.array(out)


@pytest.mark.parametrize("method", [kernels.EXACT, kernels.SUBCELL, kernels.DISTANCE])
@pytest.mark.parametrize("variant", ["serial", "parallel"])
def test_box_fractions_match_the_oracle(method, variant):
    # The exact areas come from quadrant areas combined at the cell corners; the oracle integrates each cell's
    # chord by the midpoint rule with 20,000 points (error O(h^1.5) at the disc's sides, below 1e-6). The other
    # methods are the same arithmetic in numpy: agreement to round-off (a sub-cell centre exactly on the circle
    # would differ, none is here).
    rng = np.random.default_rng(7)
    px, py = rng.uniform(0, 12, 3), rng.uniform(0, 10, 3)
    radius = np.array([1.3, 2.7, 4.1])
    box, offsets = kernels.bounding_boxes(px, py, radius, 12, 10, True, True)
    kernel = kernels._box_fractions.serial if variant == "serial" else kernels._box_fractions
    got, covered = np.full(offsets[-1], np.nan), np.full(4, -1)
    kernel(px, py, radius, box, offsets, method, 5, got, covered)
    want = box_fractions_oracle(px, py, radius, box, method, 5)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6 if method == kernels.EXACT else 1e-15)
    np.testing.assert_array_equal(covered[1:], [np.count_nonzero(got[offsets[d]:offsets[d + 1]]) for d in range(3)])


def group_oracle(px, py, box, nx, ny, box_fraction):
    """Entries (cell, disc, fraction, arm) in disc order with eps > 0, then a stable sort by the rank of first
    appearance of their cell."""
    cell, disc, arm = [], [], []
    for d in range(px.size):
        ix0, iy0, width, height = box[d]
        iy, ix = np.mgrid[iy0:iy0 + height, ix0:ix0 + width]
        cell.append(((iy % ny) * nx + ix % nx).ravel())
        disc.append(np.full(width * height, d))
        arm.append(np.stack([ix.ravel() + 0.5 - px[d], iy.ravel() + 0.5 - py[d]], axis=1))
    cell, disc, arm = np.concatenate(cell), np.concatenate(disc), np.concatenate(arm)
    keep = box_fraction > 0
    cell, disc, fraction, arm = cell[keep], disc[keep], box_fraction[keep], arm[keep]
    unique, first = np.unique(cell, return_index=True)
    cells = unique[np.argsort(first)]
    rank = np.empty(nx * ny, np.int64)
    rank[cells] = np.arange(cells.size)
    order = np.argsort(rank[cell], kind="stable")
    cell_start = np.concatenate([[0], np.cumsum(np.bincount(rank[cell], minlength=cells.size))])
    return cells, cell_start, disc[order], fraction[order], arm[order]


@pytest.mark.parametrize("centres, shared", [(((3.2, 4.1), (9.7, 4.4), (15.1, 8.8)), False),
                                             (((3.2, 4.1), (6.0, 5.3), (17.5, 1.2)), True),
                                             (((0.6, 0.7), (7.0, 5.0), (14.0, 7.0)), False),
                                             (((0.0, 6.0), (8.0, 6.0), (16.0, 6.0)), True)],
                         ids=["apart", "overlapping_and_across_the_sides", "apart_across_the_sides",
                              "shared_only_across_a_side"])
@pytest.mark.parametrize("variant", ["serial", "parallel"])
def test_group_by_cell_matches_the_oracle(centres, shared, variant, monkeypatch):
    nx, ny = 20, 12
    px, py = np.array(centres).T.copy()
    radius = np.array([2.5, 2.2, 3.0])
    if variant == "parallel":
        monkeypatch.setattr(kernels, "PARALLEL_THRESHOLD", 0)
    box, offsets = kernels.bounding_boxes(px, py, radius, nx, ny, True, True)
    disc_start = np.full(4, -1)
    box_fraction = kernels.box_fractions(px, py, radius, box, offsets, kernels.EXACT, 1, np.empty(offsets[-1]),
                                         disc_start)
    seen, slot = lattice_scratch((ny, nx))
    total = offsets[-1]
    out = (np.full(total, -7), np.full(total + 1, -7), np.full(total, -7), np.full(total, np.nan),
           np.full((total, 2), np.nan))
    n_cells, n_entries = kernels.group_by_cell(px, py, box, offsets, disc_start, nx, ny, box_fraction, seen, slot,
                                               np.empty(total, np.int64), *out)
    cells, cell_start, disc, fraction, arm = group_oracle(px, py, box, nx, ny, box_fraction)
    assert (n_cells, n_entries) == (cells.size, disc.size)
    assert (n_cells < n_entries) == shared
    np.testing.assert_array_equal(out[0][:n_cells], cells)
    np.testing.assert_array_equal(out[1][:n_cells + 1], cell_start)
    np.testing.assert_array_equal(out[2][:n_entries], disc)
    np.testing.assert_array_equal(out[3][:n_entries], fraction)
    np.testing.assert_array_equal(out[4][:n_entries], arm)
    assert np.all(slot == -1) and not seen.any()
    np.testing.assert_array_equal(disc_start, np.concatenate([[0], np.cumsum(np.bincount(disc, minlength=3))]))


def test_a_reused_workspace_gives_the_same_map():
    # The map's arrays are views into the workspace: a second map of other discs, then of the first ones again,
    # must give the first map bit for bit (nothing left over from the larger map in between).
    rng = np.random.default_rng(8)
    space = Workspace()
    position, radius = rng.uniform(0, 30, (4, 2)), rng.uniform(1.5, 4.0, 4)
    fresh = build_cell_map(position, radius, (30, 30), (True, True), kernels.EXACT, 1)
    build_cell_map(rng.uniform(0, 30, (9, 2)), np.full(9, 5.0), (30, 30), (True, True), kernels.EXACT, 1,
                   workspace=space)
    again = build_cell_map(position, radius, (30, 30), (True, True), kernels.EXACT, 1, workspace=space)
    for name in ("cells", "cell_start", "disc", "fraction", "arm"):
        np.testing.assert_array_equal(getattr(again, name), getattr(fresh, name))


# ---------------------------------------------------------------------------- what the fluid's solid term needs
def random_entries(rng, n, discs=4):
    """n covered cells with one to three entries each (eps > 0, summed fractions above 1 in some cells)."""
    per_cell = rng.choice([1, 1, 1, 2, 3], n)
    cell_start = np.concatenate([[0], np.cumsum(per_cell)])
    entries = cell_start[-1]
    return (cell_start, rng.integers(0, discs, entries), rng.uniform(0.05, 0.9, entries),
            rng.uniform(-4, 4, (entries, 2)), rng.uniform(-0.03, 0.03, (discs, 2)), rng.uniform(-0.01, 0.01, discs))


@pytest.mark.parametrize("weighting", ["noble", "fraction"])
@pytest.mark.parametrize("variant", ["serial", "parallel"])
def test_cell_coupling_matches_the_oracle(weighting, variant):
    """B of the summed fraction capped at 1 (Eq. 2.40 or B = eps) and the fraction-weighted solid velocity
    v + omega x arm of the cell's discs; a cell with one disc gets that disc's velocity exactly."""
    rng = np.random.default_rng(9)
    n, tau = 40, 0.7
    cell_start, disc, fraction, arm, v, spin = random_entries(rng, n)
    code = {"noble": kernels.WEIGHT_NOBLE, "fraction": kernels.WEIGHT_FRACTION}[weighting]
    got_b, got_v = np.full(n, np.nan), np.full((2, n), np.nan)
    kernel = kernels._cell_coupling_all.serial if variant == "serial" else kernels._cell_coupling_all
    kernel(cell_start, disc, fraction, arm, v, spin, tau, code, got_b, got_v)
    solid = v[disc] + spin[disc, None] * np.stack([-arm[:, 1], arm[:, 0]], axis=1)  # per entry
    eps = np.add.reduceat(fraction, cell_start[:-1])
    capped = np.minimum(1.0, eps)
    want_b = capped if weighting == "fraction" else capped * (tau - 0.5) / ((1 - capped) + (tau - 0.5))
    want_v = np.add.reduceat(fraction[:, None] * solid, cell_start[:-1]).T / eps
    np.testing.assert_allclose(got_b, want_b, rtol=1e-15)
    np.testing.assert_allclose(got_v, want_v, rtol=1e-14, atol=1e-18)
    single = np.diff(cell_start) == 1
    np.testing.assert_array_equal(got_v[:, single], solid[cell_start[:-1][single]].T)


def test_load_per_disc_shares_each_cell_by_fraction():
    """Each cell's exchange X goes to its entries as X eps_e / sum eps (all of it to a cell's only disc); force
    and torque arm x F summed per disc; a disc without entries gets nothing; the total is the sum of X."""
    rng = np.random.default_rng(6)
    n = 30
    cell_start, disc, fraction, arm, _, _ = random_entries(rng, n, discs=3)
    exchange = rng.normal(size=(2, n))
    got_f, got_t = kernels.load_per_disc(cell_start, disc, fraction, arm, exchange, 4)
    counts = np.diff(cell_start)
    share = fraction / np.repeat(np.add.reduceat(fraction, cell_start[:-1]), counts)
    entry_force = np.repeat(exchange.T, counts, axis=0) * share[:, None]
    want_f = np.zeros((4, 2))
    np.add.at(want_f, disc, entry_force)
    want_t = np.zeros(4)
    np.add.at(want_t, disc, arm[:, 0] * entry_force[:, 1] - arm[:, 1] * entry_force[:, 0])
    np.testing.assert_allclose(got_f, want_f, rtol=1e-13)
    np.testing.assert_allclose(got_t, want_t, rtol=1e-13)
    np.testing.assert_allclose(got_f.sum(axis=0), exchange.sum(axis=1), rtol=1e-13)
    assert np.all(got_f[3] == 0) and got_t[3] == 0


def unshared_map(variant, monkeypatch):
    """(disc, cell_start, disc_start) of a map without shared cells: one entry per cell, the entries of 4 discs
    (7, 0, 12 and 5 cells) together; with ``variant`` "parallel" the kernels run in parallel however small."""
    if variant == "parallel":
        monkeypatch.setattr(kernels, "PARALLEL_THRESHOLD", 0)
    disc = np.repeat(np.arange(4), [7, 0, 12, 5])
    return disc, np.arange(disc.size + 1), np.array([0, 7, 7, 19, 24])


@pytest.mark.parametrize("variant", ["serial", "parallel"])
def test_load_per_disc_without_shared_cells_sums_each_disc_alike(variant, monkeypatch):
    """With one entry per cell and each disc's entries together (``disc_start``), the discs are summed on their
    own, in parallel when many: the same sums in the same order as cell by cell, so bit for bit equal."""
    rng = np.random.default_rng(11)
    disc, cell_start, disc_start = unshared_map(variant, monkeypatch)
    n = disc.size
    arm, exchange = rng.uniform(-4, 4, (n, 2)), rng.normal(size=(2, n))
    got = kernels.load_per_disc(cell_start, disc, np.ones(n), arm, exchange, 4, disc_start)
    want = kernels.load_per_disc(cell_start, disc, np.ones(n), arm, exchange, 4)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
    assert np.all(got[0][1] == 0) and got[1][1] == 0


@pytest.mark.parametrize("variant", ["serial", "parallel"])
def test_cell_coupling_without_shared_cells_by_disc_is_the_same(variant, monkeypatch):
    """With one entry per cell and each disc's entries together (``disc_start``), B and the solid velocity are
    computed disc by disc, in parallel when many: bit for bit what the cell by cell kernel gives."""
    rng = np.random.default_rng(12)
    disc, cell_start, disc_start = unshared_map(variant, monkeypatch)
    n = disc.size
    fraction, arm = rng.uniform(0.05, 1.0, n), rng.uniform(-4, 4, (n, 2))
    velocity, spin = rng.uniform(-0.03, 0.03, (4, 2)), rng.uniform(-0.01, 0.01, 4)
    outputs = [(np.full(n, np.nan), np.full((2, n), np.nan)) for _ in range(2)]
    got = kernels.cell_coupling(cell_start, disc, fraction, arm, velocity, spin, 0.7, kernels.WEIGHT_NOBLE,
                                *outputs[0], disc_start)
    want = kernels.cell_coupling(cell_start, disc, fraction, arm, velocity, spin, 0.7, kernels.WEIGHT_NOBLE,
                                 *outputs[1])
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
