"""Each kernel against a plain numpy oracle (small sizes: these also run with NUMBA_DISABLE_JIT=1)."""

import numpy as np
import pytest

from hybrid2d_lbm_bgk import kernels, streaming
from hybrid2d_lbm_bgk.lattice import OPPOSITE, VELOCITIES, WEIGHTS, equilibrium

from .conftest import coupled_rows, oracle_collide, oracle_solid_term, oracle_stream

pytestmark = pytest.mark.kernel


def random_state(rng, ny, nx, amplitude=0.05):
    rho = 1.0 + 0.1 * rng.random((ny, nx))
    u = amplitude * (rng.random((2, ny, nx)) - 0.5)
    return equilibrium(rho, u[0], u[1]) * (1.0 + 0.02 * (rng.random((9, ny, nx)) - 0.5))


def buffers(f, dtype=np.float64):
    """Two padded (9, P) buffers, the first holding the (9, ny, nx) state f, and their cell views."""
    _, ny, nx = f.shape
    both = streaming.allocate_populations(ny, nx, dtype)
    streaming.cell_view(both[0], ny, nx)[...] = f
    return both[0], both[1], streaming.cell_view(both[0], ny, nx), streaming.cell_view(both[1], ny, nx)


#: The (neighbours, weights) rows of a link table without interpolated bounce-back links.
NO_INTERPOLATION = (np.zeros((0, 2), np.int64), np.zeros((0, 5)))


def test_allocation_spaces_the_planes_across_a_page():
    """Every plane of both buffers starts at its own offset modulo 4 KiB, also for a power-of-two lattice."""
    for dtype in (np.float64, np.float32):
        both = streaming.allocate_populations(1024, 1024, dtype)
        starts = {(both[k, i].ctypes.data - both.ctypes.data) % 4096 for k in range(2) for i in range(9)}
        assert len(starts) == 18
        assert both.shape[2] >= 1024 * 1024 and both[0].flags.c_contiguous


def test_allocation_spreads_large_planes_across_a_mebibyte():
    """Planes of 8 MiB or more (2048^2 float32 and float64) also start at least 32 KiB
    apart modulo 1 MiB, still at their own offsets modulo 4 KiB, and pad by less than 1/8 of a plane."""
    for dtype in (np.float64, np.float32):
        both = streaming.allocate_populations(2048, 2048, dtype)
        starts = sorted((both[k, i].ctypes.data - both.ctypes.data) % (1 << 20) for k in range(2) for i in range(9))
        gaps = np.diff(starts + [starts[0] + (1 << 20)])
        assert gaps.min() >= 32 * 1024
        assert len({start % 4096 for start in starts}) == 18
        assert 2048 * 2048 <= both.shape[2] < 2048 * 2048 * 9 / 8


def test_large_allocation_starts_on_a_huge_page_and_is_zero():
    """From 2 MiB on, the buffers start on a 2 MiB boundary (so the plane offsets modulo 1 MiB hold in physical
    memory with transparent huge pages), are zero after their first touch, C-contiguous and writable."""
    both = streaming.allocate_populations(300, 256, np.float64)
    assert both.nbytes >= streaming.HUGE_PAGE
    assert both.ctypes.data % streaming.HUGE_PAGE == 0
    assert both.flags.c_contiguous and both.flags.writeable
    assert not both.any()
    both[1, 8, -1] = 1.0
    assert both.sum() == 1.0


@pytest.mark.parametrize("forcing", ["none", "uniform", "field"])
@pytest.mark.parametrize("dense", ["stream_collide", "stream_collide_serial"])
def test_stream_collide_matches_numpy(forcing, dense):
    rng = np.random.default_rng(1)
    ny, nx, tau = 5, 7, 0.7
    f = random_state(rng, ny, nx)
    accel = None if forcing == "none" else (1e-3, -2e-3)
    field = rng.normal(scale=1e-3, size=(2, ny, nx)) if forcing == "field" else None
    src, dst, _, out = buffers(f)
    getattr(kernels, dense)(src, dst, ny, nx, kernels.BGKRates(1.0 / tau), accel, field)
    pre = oracle_stream(f)
    rho = pre.sum(axis=0)
    force = None if accel is None else np.stack([rho * accel[0], rho * accel[1]]) + (0 if field is None else field)
    np.testing.assert_allclose(out, oracle_collide(pre, tau, force), rtol=0, atol=1e-14)


@pytest.mark.parametrize("forced", [False, True])
def test_float32_populations_collide_in_float32(forced):
    """float32 buffers give the float64 result to float32 round-off (a few ulp of ~0.1 over one step)."""
    rng = np.random.default_rng(11)
    ny, nx, tau = 6, 9, 0.8
    f = random_state(rng, ny, nx)
    accel = (np.float32(1e-3), np.float32(-2e-3)) if forced else None
    src, dst, _, out = buffers(f, np.float32)
    kernels.stream_collide_serial(src, dst, ny, nx, kernels.BGKRates(np.float32(1.0 / tau)), accel, None)
    pre = oracle_stream(f.astype(np.float32).astype(float))
    force = None if accel is None else np.stack([pre.sum(axis=0) * float(a) for a in accel])
    np.testing.assert_allclose(out, oracle_collide(pre, tau, force), rtol=0, atol=2e-7)


def test_zou_he_west_velocity_matches_zou_he_1997():
    """Zou & He (1997) Eqs. for a west inlet, written out: rho = (f0 + f2 + f4 + 2 (f3 + f6 + f7)) / (1 - ux),
    f1 = f3 + 2/3 rho ux, f5 = f7 - (f2 - f4)/2 + rho ux/6 + rho uy/2, f8 = f6 + (f2 - f4)/2 + rho ux/6 - rho uy/2."""
    rng = np.random.default_rng(2)
    f = equilibrium(1.0, 0.03, 0.01) * (1 + 0.05 * rng.random(9))
    ux, uy = 0.04, 0.01
    expected = f.copy()
    rho = (f[0] + f[2] + f[4] + 2 * (f[3] + f[6] + f[7])) / (1 - ux)
    expected[1] = f[3] + 2 / 3 * rho * ux
    expected[5] = f[7] - 0.5 * (f[2] - f[4]) + rho * ux / 6 + rho * uy / 2
    expected[8] = f[6] + 0.5 * (f[2] - f[4]) + rho * ux / 6 - rho * uy / 2
    got = f.copy()
    rho_k, ux_k, uy_k = streaming.zou_he(got, np.array([ux, uy]), 1, 0, 1)
    np.testing.assert_allclose(got, expected, rtol=1e-14)
    assert rho_k == pytest.approx(rho, rel=1e-14)


@pytest.mark.parametrize("normal", [(1, 0), (-1, 0), (0, 1), (0, -1)])
@pytest.mark.parametrize("kind", [1, 2])
def test_zou_he_gives_the_prescribed_moments_on_every_side(normal, kind):
    """Whatever the side, after Zou-He the node has the prescribed velocity (kind 1) or density with zero
    tangential velocity (kind 2): sum f = rho, sum f c = rho u (no force)."""
    rng = np.random.default_rng(3)
    f = equilibrium(1.0, 0.02, -0.01) * (1 + 0.05 * rng.random(9))
    value = np.array([0.03, -0.02]) if kind == 1 else np.array([1.01, 0.0])
    rho, ux, uy = streaming.zou_he(f, value, normal[0], normal[1], kind)
    j = VELOCITIES.T.astype(float) @ f
    assert f.sum() == pytest.approx(rho, rel=1e-14)
    np.testing.assert_allclose(j, [rho * ux, rho * uy], atol=1e-15)
    if kind == 1:
        np.testing.assert_allclose([ux, uy], value, rtol=1e-15)
    else:
        assert rho == value[0]
        assert ux * normal[1] - uy * normal[0] == 0.0  # tangential component


def test_boundary_pass_bounce_back_and_moving_wall():
    """One cell whose direction-2 link comes from a wall moving at u_w = (0.05, 0) (and direction 5, 6 too):
    f_i = f*_opp(i) + 6 w_i rho c_i.u_w (Ladd 1994), the others pulled from their sources; then BGK."""
    rng = np.random.default_rng(4)
    f = random_state(rng, 1, 4).reshape(9, -1)
    out = np.zeros_like(f)
    cell = 1
    src = np.array([[1, 0, -1, 2, 3, -1, -1, 3, 0]])
    u_w = np.array([0.05, 0.0])
    wall = np.zeros((1, 9))
    for i in (2, 5, 6):
        wall[0, i] = 6 * WEIGHTS[i] * VELOCITIES[i] @ u_w
    table = (np.array([cell]), src, wall, np.zeros(1, np.int64), np.zeros((1, 2), np.int64), np.zeros((1, 2)),
             *NO_INTERPOLATION)
    kernels.boundary_pass(f, out, table, 1, kernels.BGKRates(1 / 0.9), None, None, 4, np.full(1, -1),
                          no_coupling())
    pre = np.array([f[i, src[0, i]] if src[0, i] >= 0 else f[OPPOSITE[i], cell] + f[:, cell].sum() * wall[0, i]
                    for i in range(9)])
    np.testing.assert_allclose(out[:, cell], oracle_collide(pre, 0.9), atol=1e-15)
    assert not out[:, [0, 2, 3]].any()


def no_coupling():
    """The coupling tuple of no coupled cell."""
    return streaming.coupling_arrays(np.zeros(0), np.zeros((2, 0)), np.zeros((2, 0)), "noble", 0.8)


def coupling_of(rng, n, operator, tau):
    """Random B in (0, 1] (one cell fully covered), solid fractions eps >= B (1 where B = 1) and solid velocities
    for n coupled cells, with output arrays holding garbage."""
    weight = rng.uniform(0.05, 1.0, n)
    weight[0] = 1.0
    fraction = np.minimum(1.0, weight + rng.uniform(0.0, 0.3, n))
    velocity = rng.uniform(-0.04, 0.04, (2, n))
    return streaming.coupling_arrays(weight, velocity, np.full((2, n), np.nan), operator, tau, fraction)


OPERATORS = ["odd_bounce", "odd_bounce_reset", "noble", "superposition"]


@pytest.mark.parametrize("operator", OPERATORS)
@pytest.mark.parametrize("forcing", ["none", "field"])
@pytest.mark.parametrize("variant", ["stream_collide_coupled", "stream_collide_coupled_serial"])
def test_coupled_dense_pass_is_pull_collision_and_solid_term(operator, forcing, variant):
    """The dense pass with coupled cells against the unfused arithmetic: everywhere the dense pass alone, and on
    the coupled cells the periodic pull, the fluid's own collision (BGK with Guo forcing), then the solid term of
    oracle_solid_term. Round-off only: the populations are of order 0.1 and go through a dozen operations
    (1e-15)."""
    rng = np.random.default_rng(5)
    ny, nx, tau = 4, 6, 0.8
    f = random_state(rng, ny, nx)
    accel = None if forcing == "none" else (1e-4, -2e-4)
    field = None if forcing == "none" else rng.normal(scale=1e-4, size=(2, ny, nx))
    src, dst, _, out = buffers(f)
    rates = kernels.BGKRates(1 / tau)
    kernels.stream_collide(src, dst, ny, nx, rates, accel, field)
    dense = out.copy()
    out[...] = np.nan
    # runs (index_coupled_cells): row 1 from x = 1 to 4 (the vector loop), the corner cells (wrap on both axes),
    # row 1's ends after its middle (not in order), and all of row 2 (both wrapping ends and the middle)
    cells = np.array([7, 8, 9, 10, 0, 23, 11, 6, 12, 13, 14, 15, 16, 17])
    slots = np.arange(cells.size)
    coupling = coupling_of(rng, cells.size, operator, tau)
    getattr(kernels, variant)(src, dst, ny, nx, rates, accel, field, coupled_rows(cells, ny, nx), coupling)
    pre = oracle_stream(f).reshape(9, -1)[:, cells]
    rho = pre.sum(axis=0)
    force = None if accel is None else np.stack([rho * accel[0], rho * accel[1]]) + field.reshape(2, -1)[:, cells]
    weight, velocity, fraction = coupling[0][slots], coupling[1][:, slots], coupling[5][slots]
    want, exchange, _, _ = oracle_solid_term(pre, oracle_collide(pre, tau, force), weight, velocity, operator,
                                               tau, force, fraction)
    np.testing.assert_allclose(out.reshape(9, -1)[:, cells], want, rtol=0, atol=1e-15)
    np.testing.assert_allclose(coupling[2][:, slots], exchange, rtol=0, atol=1e-16)
    untouched = np.setdiff1d(np.arange(ny * nx), cells)
    np.testing.assert_array_equal(out.reshape(9, -1)[:, untouched], dense.reshape(9, -1)[:, untouched])
    # mass stays; the momentum the solid term gives the fluid is what the solid receives (the odd bounce-back
    # moves the body force of the cell from (1 - B) F to (1 - eps) F besides)
    solid_term = out.reshape(9, -1)[:, cells] - dense.reshape(9, -1)[:, cells] * (1 - weight) - weight * pre
    moved = 0.0 if force is None or not operator.startswith("odd_bounce") else (weight - fraction) * force
    np.testing.assert_allclose(solid_term.sum(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(VELOCITIES.T @ solid_term - moved, -coupling[2][:, slots], atol=1e-16)


@pytest.mark.parametrize("order", ["disc by disc", "shuffled"])
def test_index_coupled_cells_splits_boundary_and_interior_into_runs_by_row(order):
    """Boundary cells get their slot; the interior ones come back as runs of consecutive cells and slots, by row,
    each row's runs in the order of the cells (oracle: the runs found cell by cell in plain Python). "disc by
    disc" lists the cells as the coupler does, a disc's box row by row; "shuffled" has (almost) no runs."""
    rng = np.random.default_rng(13)
    ny, nx = 7, 6
    if order == "disc by disc":
        # rows 1, 2, 0 (wrapping across x = nx - 1), 6, 4, then 3 into 4 (consecutive flat cells across a row end)
        cells = np.array([8, 9, 10, 14, 15, 16, 17, 3, 4, 5, 0, 1, 40, 41, 29, 22, 23, 24, 25])
    else:
        cells = rng.permutation(ny * nx)[:25]
    boundary = np.array([3, 30, 16, 12])  # the sparse pass's cells (those not in ``cells`` are not coupled)
    boundary_index = np.full(ny * nx, -1, np.int32)
    boundary_index[boundary] = np.arange(4)
    m = cells.size
    boundary_slot, row_start = np.full(4, 7), np.full(ny + 1, 7)  # garbage in the kept arrays
    run_x, run_length, run_slot, scratch = (np.full(m, 7) for _ in range(4))
    runs = streaming.index_coupled_cells(cells, boundary_index, nx, ny, boundary_slot, row_start, run_x,
                                         run_length, run_slot, scratch)
    slot_of = {cell: k for k, cell in enumerate(cells)}
    np.testing.assert_array_equal(boundary_slot, [slot_of.get(cell, -1) for cell in boundary])
    expected = []  # (row, x, length, slot) cell by cell
    for k, cell in enumerate(cells):
        if cell in boundary:
            continue
        y, x = divmod(int(cell), nx)
        last = expected[-1] if expected else None
        if last and last[3] + last[2] == k and last[0] == y and last[1] + last[2] == x:
            expected[-1] = (y, last[1], last[2] + 1, last[3])
        else:
            expected.append((y, x, 1, k))
    expected.sort(key=lambda run: run[0])  # stable: each row's runs in the order of the cells
    got = list(zip(np.repeat(np.arange(ny), np.diff(row_start)), run_x[:runs], run_length[:runs], run_slot[:runs]))
    assert [tuple(map(int, run)) for run in got] == expected
    assert row_start[0] == 0 and row_start[-1] == runs
    if order == "disc by disc":
        # 8-10 | 14,15 (16 is a boundary cell) | 17 | 4,5 (3 boundary) | 0,1 | 40,41 | 29 | 22,23 | 24,25
        assert runs == 9


@pytest.mark.parametrize("operator", OPERATORS)
def test_boundary_pass_applies_the_solid_term_on_coupled_cells(operator):
    """A coupled cell of the sparse pass (a bounce-back link and a moving-wall link) gets the solid term on its
    link-by-link pull; the other listed cell only its collision."""
    rng = np.random.default_rng(12)
    f = random_state(rng, 2, 4).reshape(9, -1)
    out = np.zeros_like(f)
    src = np.array([[1, 0, -1, 2, 3, -1, -1, 3, 0], [2, 1, 6, 3, 5, 0, 7, 4, 4]])
    wall = np.zeros((2, 9))
    wall[0, 2] = 6 * WEIGHTS[2] * 0.03
    table = (np.array([1, 5]), src, wall, np.zeros(2, np.int64), np.zeros((2, 2), np.int64), np.zeros((2, 2)),
             *NO_INTERPOLATION)
    coupling = coupling_of(rng, 1, operator, 0.9)
    kernels.boundary_pass_serial(f, out, table, kernels.BGKRates(1 / 0.9), None, None, 4, np.array([0, -1]),
                                 coupling)
    pre = np.array([[f[i, src[k, i]] if src[k, i] >= 0 else f[OPPOSITE[i], cell] + f[:, cell].sum() * wall[k, i]
                     for i in range(9)] for k, cell in enumerate((1, 5))]).T
    post = oracle_collide(pre, 0.9)
    want, exchange, _, _ = oracle_solid_term(pre[:, :1], post[:, :1], coupling[0], coupling[1], operator, 0.9,
                                               fraction=coupling[5])
    np.testing.assert_allclose(out[:, 1], want[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(coupling[2], exchange, rtol=0, atol=1e-16)
    np.testing.assert_allclose(out[:, 5], post[:, 1], rtol=0, atol=1e-15)


def test_float32_coupled_cells_agree_with_float64():
    """float32 populations: the solid term computes in float64 from the float32 pull and collision and stores in
    float32, so the result is the float64 one to float32 round-off: the input populations (~0.5, ulp 3e-8) are
    rounded, the collision mixes them and the store rounds again; 2e-7 as for the dense pass alone above."""
    rng = np.random.default_rng(14)
    ny, nx, tau = 4, 6, 0.8
    f = random_state(rng, ny, nx)
    cells = np.array([3, 9, 22])
    coupling = coupling_of(rng, 3, "noble", tau)
    results = []
    for dtype in (np.float64, np.float32):
        src, dst, _, out = buffers(f, dtype)
        accel = (dtype(1e-4), dtype(0.0))
        kernels.stream_collide_coupled_serial(src, dst, ny, nx, kernels.BGKRates(dtype(1 / tau)), accel, None,
                                              coupled_rows(cells, ny, nx), coupling)
        results.append((out.reshape(9, -1)[:, cells].astype(float), coupling[2].copy()))
    np.testing.assert_allclose(results[1][0], results[0][0], rtol=0, atol=2e-7)
    np.testing.assert_allclose(results[1][1], results[0][1], rtol=0, atol=2e-7)
    assert np.abs(results[1][1]).max() > 1e-3  # the exchange is far above that tolerance


@pytest.mark.parametrize("operator", OPERATORS)
def test_solid_term_vanishes_for_a_solid_moving_with_the_fluid(operator):
    """At equilibrium with u = v the fluid's collision leaves f alone and so does the solid term: no exchange."""
    ny, nx = 3, 4
    velocity = np.array([0.04, -0.02])
    f = equilibrium(np.full((ny, nx), 1.02), np.full((ny, nx), velocity[0]), np.full((ny, nx), velocity[1]))
    src, dst, _, out = buffers(f)
    rates = kernels.BGKRates(1 / 0.7)
    cells = np.arange(ny * nx)
    coupling = streaming.coupling_arrays(np.linspace(0.1, 1, ny * nx), np.repeat(velocity[:, None], ny * nx, 1),
                                         np.zeros((2, ny * nx)), operator, 0.7)
    kernels.stream_collide_coupled_serial(src, dst, ny, nx, rates, None, None, coupled_rows(cells, ny, nx), coupling)
    np.testing.assert_allclose(out, f, rtol=1e-15)
    # u is recomputed from f: each Omega^S_i is a difference of populations of ~0.1 (ulp 1.4e-17), nine of them
    np.testing.assert_allclose(coupling[2], 0.0, atol=1e-16)


def test_obstacle_force_is_twice_the_outgoing_momentum():
    """Fixed halfway walls: F = sum over links of 2 f*_o c_o (Ladd 1994)."""
    rng = np.random.default_rng(6)
    f = rng.random((9, 10))
    cells, dirs, owner = np.array([1, 1, 4, 8]), np.array([1, 5, 2, 3]), np.array([0, 0, 1, 1])
    listed, rows = np.unique(cells, return_inverse=True)
    links = np.zeros((len(listed), 9), np.int64)
    links[rows, OPPOSITE[dirs]] = -1
    table = (listed, links, np.zeros((len(listed), 9)), np.zeros(len(listed), np.int64),
             np.zeros((len(listed), 2), np.int64), np.zeros((len(listed), 2)), *NO_INTERPOLATION)
    got = streaming.obstacle_force(f, table, rows, dirs, owner, np.zeros((len(cells), 2)), 2)
    expected = np.zeros((2, 2))
    for c, i, o in zip(cells, dirs, owner):
        expected[o] += 2 * f[i, c] * VELOCITIES[i]
    np.testing.assert_allclose(got, expected, rtol=1e-15)


@pytest.mark.parametrize("scan", ["state_scan", "state_scan_serial"])
def test_state_scan_finds_the_fastest_cell_and_nan(scan):
    rng = np.random.default_rng(7)
    f = random_state(rng, 3, 5, amplitude=0.01)
    f[:, 1, 3] = equilibrium(1.0, 0.2, 0.1)
    src, _, f, _ = buffers(f)
    umax, at, bad = getattr(streaming, scan)(src, 3, 5, (0.0, 0.0))
    rho, jx, jy = f.sum(0), VELOCITIES[:, 0] @ f.reshape(9, -1), VELOCITIES[:, 1] @ f.reshape(9, -1)
    u2 = ((jx**2 + jy**2).reshape(3, 5)) / rho**2
    np.testing.assert_allclose(umax, u2.max(axis=1), rtol=1e-12)
    assert at[1] == 3 and (bad == -1).all()
    f[4, 2, 2] = np.nan
    assert getattr(streaming, scan)(src, 3, 5, (0.0, 0.0))[2][2] == 2


def test_boundary_pass_in_parts_equals_one_pass():
    """The sparse pass split into contiguous parts (one per thread) writes exactly what one pass writes."""
    rng = np.random.default_rng(9)
    n_cells = 7
    f = random_state(rng, 2, 5).reshape(9, -1)
    cells = rng.permutation(10)[:n_cells]
    links = rng.integers(-1, 10, size=(n_cells, 9))
    wall = rng.normal(scale=1e-3, size=(n_cells, 9))
    table = (cells, links, wall, np.zeros(n_cells, np.int64), np.zeros((n_cells, 2), np.int64),
             np.zeros((n_cells, 2)), *NO_INTERPOLATION)
    outputs = []
    for parts in (1, 3):
        out = np.zeros_like(f)
        kernels.boundary_pass(f, out, table, parts, kernels.BGKRates(1 / 0.7), None, None, 5, np.full(n_cells, -1),
                              no_coupling())
        outputs.append(out)
    np.testing.assert_array_equal(outputs[0], outputs[1])
    assert outputs[0][:, cells].all()
