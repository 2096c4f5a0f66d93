"""D2Q9 streaming, boundaries and the loops around a collision: the part of the solver every collision operator shares.

Storage. Each population array is a (9, P) C-contiguous buffer, P >= ny * nx: plane i holds f_i of cell
(y, x) at flat index y * nx + x, and the rest of the plane is padding (:func:`allocate_populations`). The padding
keeps the 18 streams of one step (9 loads, 9 stores) apart in the address bits the hardware hashes. With planes a
power-of-two size apart (a 1024^2 or 2048^2 lattice) all 18 map to the same set of the L1 cache and the same
4 KiB alias of the load/store unit: the kernel ran 1.8 times slower. Consecutive planes therefore start
:data:`PLANE_SPACING` bytes apart modulo 4 KiB. Large planes (from :data:`LARGE_PLANE` bytes on) are also spaced
:data:`LARGE_PLANE_SPACING` bytes apart modulo 1 MiB. Planes 192 B apart there left all 18 streams within 3.4 KiB
of each other modulo 32 MiB, and 2048^2 float64 on 2 threads ran at 0.68 of the roofline instead of 0.75.
Planes 64 KiB + 192 B apart did as well as 37056 B, so it is not the L2's sets (64 KiB apart): the streams
collide further out, in the L3's sets (512 KiB apart) or the DRAM banks; we did not separate the two
(docs/performance/lbm_bgk.md).

The arrays hold *post-collision* populations f*(t). One step reads f*(t) from ``src`` and writes f*(t+1) into
``dst``:

* :func:`stream_collide_row` — the dense pass over one row (the operator's kernel runs it for every row, in
  parallel): pull-streaming with periodic wrap by index arithmetic, then the collision. Specialised (numba branch
  pruning on ``None``) on the forcing: without ``accel`` it does no forcing work at all.
* :func:`boundary_pass` — the sparse pass over the short list of boundary cells (next to walls, obstacles, open
  sides): their pull is redone link by link from a precomputed table (plain pull, halfway or interpolated
  bounce-back (:mod:`.curved_walls`) with an optional moving-wall term, zero-gradient outflow), Zou-He fixes the unknown populations, and the same collision runs
  again. Cost proportional to the boundary cells.
* :func:`stream_collide_coupled_row` — the dense pass over a row that holds coupled (partially saturated)
  cells, for a coupler: the row as above, then each coupled cell of the row away from the boundaries redone while
  the row is still in the cache (:func:`_saturate_coupled_cell`: pulled again from ``src``, the fluid's collision
  read back, the solid term of :func:`solid_collision` written over it). Coupled cells on a boundary get the solid term
  in the sparse pass. Redoing the cells in a second pass after the dense one cost 200 ns per cell on a 1024^2
  lattice (every access a cache miss) against 14 ns per cell for the dense pass itself.

The collision is chosen by the type of ``rates``, a named tuple each operator defines and registers with
:func:`register_collision`: numba resolves :func:`collide` at compile time (``numba.extending.overload``) and
inlines the operator's function, so an operator module only writes the thin ``njit(cache=True)`` kernels that call
these loops (see kernels.py of BGK). The contract of a collision function::

    collide_xxx(f0, ..., f8, rates, forcing) -> ((g0, ..., g8), rho, ux, uy)

with ``forcing`` None or (ax, ay, Fx, Fy), force density F = rho (ax, ay) + (Fx, Fy), and u the
half-force-corrected velocity u = (sum_i f_i c_i + F/2) / rho (Guo, Zheng & Shi 2002). Arithmetic runs in the
populations' precision: constants go through :func:`like`.
"""

from __future__ import annotations

import mmap

import numpy as np
from numba import types
from numba.extending import overload

from hybrid2d_core.numba_setup import EXACT_ROUNDING, FUSED_MULTIPLY_ADD, NO_REFERENCE_COUNTS, configure

numba = configure()
njit = numba.njit

#: Bytes between the starts of consecutive planes, modulo 4096 (3 cache lines: 18 planes fit in 4 KiB).
PLANE_SPACING = 192
#: From this plane size on [bytes], planes are also spread modulo 1 MiB (the padding stays under 1/8 of a plane).
LARGE_PLANE = 8 << 20
#: Bytes between consecutive large planes, modulo 1 MiB: 9 pages plus PLANE_SPACING, so that the 18 planes stay
#: PLANE_SPACING apart modulo 4 KiB and at least 36 KiB apart modulo 1 MiB (18 x 37056 B < 1 MiB).
LARGE_PLANE_SPACING = 9 * 4096 + PLANE_SPACING

# The lattice as tuples, for the kernels (same order as lattice.VELOCITIES).
CX = (0, 1, 0, -1, 0, 1, -1, -1, 1)
CY = (0, 0, 1, 0, -1, 1, 1, -1, -1)
OPP = (0, 3, 4, 1, 2, 7, 8, 5, 6)
W = (4.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0)


def plane_size(ny: int, nx: int, itemsize: int) -> int:
    """P: the smallest length >= ny * nx whose byte size is PLANE_SPACING modulo 4 KiB, or, for planes of at least
    LARGE_PLANE bytes, LARGE_PLANE_SPACING modulo 1 MiB."""
    cells_bytes = ny * nx * itemsize
    spacing, modulus = (LARGE_PLANE_SPACING, 1 << 20) if cells_bytes >= LARGE_PLANE else (PLANE_SPACING, 4096)
    pad_bytes = (spacing - cells_bytes) % modulus
    return ny * nx + -(-pad_bytes // itemsize)


#: Allocations from this size on [bytes] start on a transparent huge page (2 MiB) boundary and are advised to use them.
HUGE_PAGE = 2 << 20


def allocate_populations(ny: int, nx: int, dtype, copies: int = 2) -> np.ndarray:
    """``copies`` population buffers as one zeroed (copies, 9, P) allocation, so that every plane of every copy
    starts at its own offset modulo 4 KiB (and, for large planes, far from the others modulo 1 MiB).
    ``buffers[k]`` is a (9, P) C-contiguous buffer; ``cell_view`` gives its (9, ny, nx) view.

    Large buffers are placed so that the plane offsets above hold in physical memory too, whatever pages the
    system hands out: an anonymous mapping starting on a 2 MiB boundary, advised to transparent huge pages
    (``madvise(MADV_HUGEPAGE)``; Linux's default "madvise" mode gives huge pages only to such regions), then
    touched first by the threads of the dense pass, row by row with its static schedule (:func:`first_touch`), so
    that on a multi-socket machine every row's pages sit at the socket of the thread that streams them. With 4 KiB
    pages the physical addresses of the 18 streams, hence their sets in the physically indexed L3 and their DRAM
    banks, changed from one allocation to the next (docs/performance/lbm_bgk.md#fresh-simulations)."""
    dtype = np.dtype(dtype)
    shape = (copies, 9, plane_size(ny, nx, dtype.itemsize))
    nbytes = int(np.prod(shape)) * dtype.itemsize
    if nbytes < HUGE_PAGE:
        return np.zeros(shape, dtype=dtype)
    # private: a shared anonymous mapping is shmem, which gets no transparent huge pages by default
    mapping = mmap.mmap(-1, nbytes + HUGE_PAGE, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    raw = np.frombuffer(mapping, dtype=np.uint8)
    start = -raw.ctypes.data % HUGE_PAGE
    length = -(-nbytes // HUGE_PAGE) * HUGE_PAGE
    if hasattr(mmap, "MADV_HUGEPAGE"):
        mapping.madvise(mmap.MADV_HUGEPAGE, start, min(length, len(mapping) - start))
    buffers = raw[start:start + nbytes].view(dtype).reshape(shape)
    for buffer in buffers:
        first_touch(buffer, ny, nx)
    return buffers


@njit(cache=True, parallel=True, error_model="numpy")
def first_touch(buffer, ny, nx):
    """Zero a (9, P) buffer row by row over the rows' threads as the dense pass runs them (prange's static
    schedule), the padding with the last row, so that each row's pages are first touched by their thread."""
    planes, size = buffer.shape
    for y in numba.prange(ny):
        end = (y + 1) * nx if y < ny - 1 else size
        for i in range(planes):
            buffer[i, y * nx:end] = 0


def cell_view(buffer: np.ndarray, ny: int, nx: int) -> np.ndarray:
    """The (9, ny, nx) view (no copy) of a (9, P) population buffer."""
    return buffer[:, : ny * nx].reshape(9, ny, nx)


# ------------------------------------------------------------------------------------- operator dispatch
_PYTHON_COLLISIONS = {}


def collide(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, forcing):
    """The collision of the operator whose rates type ``rates`` is (module docstring). Compiled code resolves this
    at compile time; plain Python (NUMBA_DISABLE_JIT=1) looks the operator up here."""
    return _PYTHON_COLLISIONS[type(rates)](f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, forcing)


def register_collision(rates_class, function) -> None:
    """Make ``function`` (njit, inline="always") the collision of the named tuple type ``rates_class``. Without a
    force the overload calls it with a literal None (numba then prunes its forcing branches); with one, its Python
    source is the overload's implementation. A rates type gets one collision: a second is refused."""
    if rates_class in _PYTHON_COLLISIONS:
        raise ValueError(f"rates type {rates_class.__module__}.{rates_class.__qualname__} already has a collision "
                         f"({_PYTHON_COLLISIONS[rates_class].__name__}); give each operator its own named tuple")
    _PYTHON_COLLISIONS[rates_class] = function

    @overload(collide, inline="always")
    def _collide(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, forcing):
        if not (isinstance(rates, types.BaseNamedTuple) and rates.instance_class is rates_class):
            return None
        if isinstance(forcing, types.NoneType):  # a literal None, so that numba prunes the forcing branches
            def unforced(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, forcing):
                return function(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, None)
            return unforced
        return getattr(function, "py_func", function)


def like(reference, value):
    """``value`` in the floating type of ``reference`` (float32 populations compute in float32)."""
    return type(reference)(value)


@overload(like, inline="always")
def _like(reference, value):
    target = reference

    def implementation(reference, value):
        return target(value)
    return implementation


@njit(cache=True, error_model="numpy", inline="always")
def with_rest_closing_mass(g, rho):
    """The post-collision populations ``g`` with g_0 replaced by rho - sum_{i>0} g_i, equal in exact arithmetic for
    any collision that conserves mass (BGK, TRT, MRT, with Guo's source, whose sum is zero). It keeps the mass of
    a closed box from drifting: computed directly, the rounding of the weights and rates changed the total mass by
    the same relative amount (~1e-16) at every step, 1.7e-12 over 10,000 steps; closed this way, the step's
    rounding errors no longer share a sign."""
    rest = rho - (g[1] + g[2] + g[3] + g[4] + g[5] + g[6] + g[7] + g[8])
    return (rest, g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8])


# ------------------------------------------------------------------------------------------ dense pass
@njit(cache=True, error_model="numpy", inline="always")
def cell_forcing(accel, field, y, x):
    """(ax, ay, Fx, Fy) of one cell from the uniform acceleration and an optional (2, ny, nx) force field."""
    if field is None:
        return (accel[0], accel[1], 0.0, 0.0)
    return (accel[0], accel[1], field[0, y, x], field[1, y, x])


@njit(error_model="numpy", inline="always")
def _pull_collide(s, d, x, w, e, rates, accel, field, y):
    """Cell x of a row: pull f_i from the row views ``s`` (f_i of the row it comes from: same row for c_y = 0,
    the southern one for c_y = +1, the northern one for c_y = -1) at column x, w = x - 1 or e = x + 1 (wrapped),
    collide, store in the row views ``d``."""
    f0 = s[0][x]
    f1 = s[1][w]
    f2 = s[2][x]
    f3 = s[3][e]
    f4 = s[4][x]
    f5 = s[5][w]
    f6 = s[6][e]
    f7 = s[7][e]
    f8 = s[8][w]
    if accel is None:
        g, rho, ux, uy = collide(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, None)
    else:
        g, rho, ux, uy = collide(f0, f1, f2, f3, f4, f5, f6, f7, f8, rates, cell_forcing(accel, field, y, x))
    for i in range(9):
        d[i][x] = g[i]


@njit(error_model="numpy", inline="always")
def row_views(src, dst, y, ny, nx):
    """The row views of a pull into row y of (9, P) buffers: per population i, ``s[i]`` the row of ``src`` that
    f_i comes from (the same row for c_y = 0, the southern one, wrapped, for c_y = +1, the northern one for
    c_y = -1), and ``d[i]`` row y of ``dst``."""
    row = y * nx
    south = (y - 1 if y > 0 else ny - 1) * nx
    north = (y + 1 if y < ny - 1 else 0) * nx
    s = (src[0, row:row + nx], src[1, row:row + nx], src[2, south:south + nx], src[3, row:row + nx],
         src[4, north:north + nx], src[5, south:south + nx], src[6, south:south + nx], src[7, north:north + nx],
         src[8, north:north + nx])
    d = (dst[0, row:row + nx], dst[1, row:row + nx], dst[2, row:row + nx], dst[3, row:row + nx],
         dst[4, row:row + nx], dst[5, row:row + nx], dst[6, row:row + nx], dst[7, row:row + nx],
         dst[8, row:row + nx])
    return s, d


@njit(error_model="numpy", **EXACT_ROUNDING)
def stream_collide_row(src, dst, y, ny, nx, rates, accel, field):
    """Pull-stream and collide row y of (9, P) buffers, periodic on both axes (boundary cells are redone by
    :func:`boundary_pass`). Each population is read through a view of the row it comes from, so that in the
    interior of the row the offsets are plain and the loop vectorises; only the two end cells wrap in x.
    Rounded exactly (EXACT_ROUNDING) also when :func:`stream_collide_coupled_row`, with fused multiply-adds,
    compiles it: the fluid's cells of a coupled row are those of the dense pass, bit for bit."""
    s, d = row_views(src, dst, y, ny, nx)
    for x in range(1, nx - 1):
        _pull_collide(s, d, x, x - 1, x + 1, rates, accel, field, y)
    _pull_collide(s, d, 0, nx - 1, 1 % nx, rates, accel, field, y)
    if nx > 1:
        _pull_collide(s, d, nx - 1, nx - 2, 0, rates, accel, field, y)


# ----------------------------------------------------------------------------------------- sparse pass
@njit(cache=True, error_model="numpy")
def zou_he(f, rho_or_u, normal_x, normal_y, kind):
    """Zou & He (1997) on one cell's populations ``f`` (length 9, changed in place) at a side with inward normal n.

    kind 1 (velocity): ``rho_or_u`` = (ux, uy) given; rho = (sum_T f + 2 sum_O f) / (1 - u.n).
    kind 2 (pressure): ``rho_or_u`` = (rho, .) given; u.n = 1 - (sum_T f + 2 sum_O f) / rho, u.t = 0.
    T are the populations with c.n = 0, O those with c.n < 0 (leaving through the side, known), U those with
    c.n > 0 (unknown). For i in U: f_i = f_opp(i) + 6 w_i rho c_i.u - (c_i.t) N_t with the transverse correction
    N_t = 1/2 sum_T (c_j.t) f_j - 1/3 rho u.t (the general form of Zou & He's Eqs. for any side; Hecht & Harting
    2010). Returns (rho, ux, uy) at the node.
    """
    tx = -normal_y
    ty = normal_x
    s_t = 0.0
    s_o = 0.0
    n_t = 0.0
    for i in range(9):
        cn = CX[i] * normal_x + CY[i] * normal_y
        if cn == 0:
            s_t += f[i]
            n_t += 0.5 * (CX[i] * tx + CY[i] * ty) * f[i]
        elif cn < 0:
            s_o += f[i]
    if kind == 1:
        ux = rho_or_u[0]
        uy = rho_or_u[1]
        rho = (s_t + 2.0 * s_o) / (1.0 - (ux * normal_x + uy * normal_y))
    else:
        rho = rho_or_u[0]
        un = 1.0 - (s_t + 2.0 * s_o) / rho
        ux = un * normal_x
        uy = un * normal_y
    n_t -= rho * (ux * tx + uy * ty) / 3.0
    for i in range(9):
        if CX[i] * normal_x + CY[i] * normal_y > 0:
            f[i] = f[OPP[i]] + 6.0 * W[i] * rho * (CX[i] * ux + CY[i] * uy) - (CX[i] * tx + CY[i] * ty) * n_t
    return rho, ux, uy


#: The sparse pass runs on more than one thread only when each gets at least this many cells.
BOUNDARY_CELLS_PER_THREAD = 256


def boundary_parts(count: int) -> int:
    """Into how many contiguous parts (one per thread) the sparse pass over ``count`` cells is split."""
    if count < 2 * BOUNDARY_CELLS_PER_THREAD:
        return 1
    return max(1, min(numba.get_num_threads(), count // BOUNDARY_CELLS_PER_THREAD))


#: The marker of a halfway bounce-back link in the link table; interpolated link j is marked -2 - j.
HALFWAY = -1


@njit(cache=True, error_model="numpy", inline="always")
def interpolated_population(src, cell, i, neighbours, weights, row):
    """f_i(x, t + 1) without the moving-wall term, for the interpolated bounce-back link of row ``row`` at flat
    cell ``cell`` (x) returning along c_i: the weighted sum of f*_o(x), f*_o(x1), f*_o(x2), f*_i(x), f*_i(x1)
    (o = opp(i), x1 = x + c_i and x2 = x + 2 c_i the cells ``neighbours[row]``) from the (9, P) buffer ``src``
    (Bouzidi et al. 2001; the weights and their rules: :mod:`.curved_walls`)."""
    o = OPP[i]
    value = weights[row, 0] * src[o, cell] + weights[row, 3] * src[i, cell]
    first = neighbours[row, 0]
    if first >= 0:
        value += weights[row, 1] * src[o, first] + weights[row, 4] * src[i, first]
        second = neighbours[row, 1]
        if second >= 0:
            value += weights[row, 2] * src[o, second]
    return value


@njit(cache=True, error_model="numpy", inline="always")
def bounced_population(src, cell, links, neighbours, weights, k, i):
    """The population f_i(x, t+1) that the wall of link ``links[k, i]`` < 0 sends back to boundary cell ``cell``,
    without the moving-wall term: f*_opp(i)(x) for halfway bounce-back (:data:`HALFWAY`), else the
    interpolated bounce-back of row -2 - links[k, i] of ``neighbours`` and ``weights``
    (:func:`interpolated_population`)."""
    s = links[k, i]
    if s == HALFWAY:
        return src[OPP[i], cell]
    return interpolated_population(src, cell, i, neighbours, weights, -2 - s)


@njit(cache=True, error_model="numpy", inline="always")
def pull_links(src, cell, links, wall, neighbours, weights, k, f):
    """Pull the populations of boundary cell ``cell``, row k of the link table, into ``f``.

    ``links[k, i]`` >= 0: plain pull from that flat cell (periodic neighbour, or the zero-gradient outflow source);
    < 0: the wall's population (:func:`bounced_population`: halfway or interpolated bounce-back) plus
    rho_x wall[k, i], with wall[k, i] = 6 w_i c_i.u_w times the rule's factor for a wall moving at u_w (Ladd
    1994; :mod:`.curved_walls`) and rho_x the cell's density at the previous step.
    """
    rho_prev = -1.0  # computed on the first moving-wall link only
    for i in range(9):
        s = links[k, i]
        if s >= 0:
            f[i] = src[i, s]
        else:
            f[i] = bounced_population(src, cell, links, neighbours, weights, k, i)
            if wall[k, i] != 0.0:
                if rho_prev < 0.0:
                    rho_prev = 0.0
                    for j in range(9):
                        rho_prev += src[j, cell]
                f[i] += rho_prev * wall[k, i]


@njit(error_model="numpy", inline="always")
def collide_store(f, dst, cell, y, x, rates, accel, field):
    """Collide one cell's pre-collision populations ``f`` (length 9) and store f* in column ``cell`` of ``dst``;
    returns the collision's (g, rho, ux, uy)."""
    if accel is None:
        collided = collide(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], rates, None)
    else:
        collided = collide(f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8], rates,
                           cell_forcing(accel, field, y, x))
    g = collided[0]
    for i in range(9):
        dst[i, cell] = g[i]
    return collided


@njit(error_model="numpy", inline="always")
def _redo_boundary_cell(src, dst, table, k, rates, accel, field, nx, f):
    """Pull (into the scratch array ``f``), Zou-He and collide listed cell k of the sparse pass into ``dst``;
    returns the collision's (g, rho, ux, uy)."""
    cells, links, wall, zh_kind, zh_normal, zh_value, neighbours, weights = table
    cell = cells[k]
    pull_links(src, cell, links, wall, neighbours, weights, k, f)
    if zh_kind[k] != 0:
        zou_he(f, zh_value[k], zh_normal[k, 0], zh_normal[k, 1], zh_kind[k])
    y = cell // nx
    return collide_store(f, dst, cell, y, cell - y * nx, rates, accel, field)


@njit(error_model="numpy")
def boundary_pass(src, dst, table, start, stop, rates, accel, field, nx, coupled_slot, coupling):
    """The sparse pass over the listed cells start <= k < stop: redo pull, Zou-He and collision.

    ``table`` = (cells, links, wall, zh_kind, zh_normal, zh_value, neighbours, weights): per listed cell k its
    flat index, link table ``links[k]``/``wall[k]`` (see :func:`pull_links`), ``zh_kind[k]`` (0 none, 1 velocity,
    2 pressure) with inward normal ``zh_normal[k]`` and ``zh_value[k]``; ``neighbours`` and ``weights``, the rows
    of the interpolated bounce-back links (:mod:`.curved_walls`). Cells with ``coupled_slot[k]`` >= 0 are coupled: they get the
    solid term of that entry of ``coupling`` (:func:`store_partially_saturated`) stored over the fluid's collision.
    ``field`` is None or (2, ny, nx).
    """
    _boundary_cells(src, dst, table, start, stop, rates, accel, field, nx, coupled_slot, coupling,
                    np.empty(9, dtype=src.dtype))


@njit(error_model="numpy", **NO_REFERENCE_COUNTS)
def _boundary_cells(src, dst, table, start, stop, rates, accel, field, nx, coupled_slot, coupling, f):
    """The loop of :func:`boundary_pass`, ``f`` a scratch array of 9 populations. Without reference counts
    (hybrid2d_core.numba_setup.NO_REFERENCE_COUNTS): 47 against 110 ns per cell for the channel's 1,280 cells on
    one thread."""
    for k in range(start, stop):
        g, rho, ux, uy = _redo_boundary_cell(src, dst, table, k, rates, accel, field, nx, f)
        if coupled_slot[k] >= 0:
            cell = table[0][k]
            fx = 0.0
            fy = 0.0
            if accel is not None:
                y = cell // nx
                forcing = cell_forcing(accel, field, y, cell - y * nx)
                fx = rho * forcing[0] + forcing[2]
                fy = rho * forcing[1] + forcing[3]
            store_partially_saturated(f, g, rho, ux, uy, fx, fy, dst, cell, coupled_slot[k], coupling)


@njit(cache=True, error_model="numpy", inline="always")
def column_moments(populations, column):
    """rho = sum_i f_i and j = sum_i f_i c_i of column ``column`` of a (9, n) array."""
    rho = 0.0
    jx = 0.0
    jy = 0.0
    for i in range(9):
        v = populations[i, column]
        rho += v
        jx += CX[i] * v
        jy += CY[i] * v
    return rho, jx, jy


# ------------------------------------------------------------------------------ partially saturated cells
#: Solid collision operators of a partially saturated cell: the odd bounce-back (the default of imb_noble, whose
#: drag does not move with tau with a TRT or MRT fluid, docs/imb_noble.md) in its two variants, Noble &
#: Torczynski's (1998) bounce-back of the non-equilibrium part, or the superposition operator that Owen et al.
#: (2011) compare with it (Holdych 2003). The two odd bounce-backs share a code and differ by the share s of a
#: fully covered cell's momentum set to the solid's (:data:`COVERED_RESET`).
SOLID_OPERATORS = {"noble": 0, "superposition": 1, "odd_bounce": 2, "odd_bounce_reset": 2}
OPERATOR_NOBLE = SOLID_OPERATORS["noble"]
OPERATOR_SUPERPOSITION = SOLID_OPERATORS["superposition"]
OPERATOR_ODD_BOUNCE = SOLID_OPERATORS["odd_bounce"]
#: The share s of a fully covered cell's momentum that each odd bounce-back sets to the solid's instead of
#: reflecting it: j* - rho v = -(1 - s) (j - rho v). "odd_bounce" (fixed discs): s = 0.1, so that momentum left
#: inside a disc dies out instead of ringing from step to step. "odd_bounce_reset" (moving discs): s = 1, the
#: momentum of the fluid inside a disc set to the disc's every step, as Noble & Torczynski's operator does; a
#: reflected share would feed the disc's motion back on itself (docs/imb_noble.md).
COVERED_RESET = {"odd_bounce": 0.1, "odd_bounce_reset": 1.0}


def coupling_arrays(weight, solid_velocity, exchange, operator: str, tau: float, fraction=None) -> tuple:
    """The ``coupling`` tuple the kernels read: (B (n,), solid velocity (2, n), exchange (2, n) written by the
    step, the operator's code, the operator's parameter (1 - 1/tau for the superposition operator, the covered
    cells' reset share s for the odd bounce-backs, unused by the noble operator), solid fraction eps (n,): the body
    force of a cell of the odd bounce-back is weighted by 1 - eps; ``weight`` itself when not given), float64
    arrays, lattice units."""
    parameter = COVERED_RESET[operator] if operator in COVERED_RESET else 1.0 - 1.0 / tau
    return (weight, solid_velocity, exchange, np.int64(SOLID_OPERATORS[operator]), parameter,
            weight if fraction is None else fraction)


@njit(cache=True, error_model="numpy", inline="always")
def _solid_pair(f_i, f_o, g_i, g_o, w, cu, cv, rho, uu, vv, b, operator, parameter):
    """The solid term on the pair of opposite directions i, o = opp(i) (weight w, c_i.u = cu, c_i.v = cv): the
    populations f*_i, f*_o of :func:`solid_collision` and Omega^S_i - Omega^S_o (times c_i: their momentum).

    With feq_i(rho, a) = w rho [E(a) + 3 c_i.a], E(a) = 1 + 9/2 (c_i.a)^2 - 3/2 a.a (thesis Eq. 2.11; feq_o has
    -c_i), the noble operator is Omega^S_i = S + A, Omega^S_o = S - A with S = w rho [E(v) - E(u)] and
    A = f_o - f_i + 3 w rho (c_i.u + c_i.v): 20 operations per pair instead of 40. The odd bounce-back keeps the
    even part g+ = (g_i + g_o)/2 of the fluid's collision (f+ = (f_i + f_o)/2 when B = 1) and weights the odd one,
    g- = (g_i - g_o)/2, against its bounce-back about the solid's momentum, 6 w rho c_i.v - f- (Ladd's moving-wall
    bounce-back; Omega^S_i = f_o - f_i + 6 w rho c_i.v); where B = 1 against the noble operator's odd part."""
    wr = w * rho
    if operator == OPERATOR_ODD_BOUNCE:
        if b >= 1.0:  # a covered cell: its even part kept, its momentum reflected but for a share s reset
            target = (1.0 - parameter) * 6.0 * wr * cv + parameter * 3.0 * wr * (cu + cv)
            even = 0.5 * (f_i + f_o)
            odd = 0.5 * (f_o - f_i) + target
            return (even + odd, even - odd, 2.0 * (f_o - f_i + target))
        omega_i = f_o - f_i + 6.0 * wr * cv
        even = 0.5 * (g_i + g_o)
        odd = 0.5 * (g_i - g_o) + b * (0.5 * (f_o - f_i) + 6.0 * wr * cv - 0.5 * (g_i - g_o))
        return (even + odd, even - odd, 2.0 * omega_i)
    if operator == OPERATOR_NOBLE:
        even = wr * (4.5 * (cv * cv - cu * cu) - 1.5 * (vv - uu))
        odd = f_o - f_i + 3.0 * wr * (cu + cv)
        omega_i = even + odd
        omega_o = even - odd
    else:
        even_u = 1.0 + 4.5 * cu * cu - 1.5 * uu
        even_v = 1.0 + 4.5 * cv * cv - 1.5 * vv
        omega_i = parameter * (f_i - wr * (even_u + 3.0 * cu)) - (f_i - wr * (even_v + 3.0 * cv))
        omega_o = parameter * (f_o - wr * (even_u - 3.0 * cu)) - (f_o - wr * (even_v - 3.0 * cv))
    return (g_i - b * (g_i - f_i) + b * omega_i, g_o - b * (g_o - f_o) + b * omega_o, omega_i - omega_o)


@njit(cache=True, error_model="numpy", inline="always")
def solid_collision(f, g, rho, ux, uy, b, vx, vy, operator, parameter):
    """The partially saturated collision of one cell (Noble & Torczynski 1998):

        f*_i = g_i - B (g_i - f_i) + B Omega^S_i,

    f the pre-collision populations (9-tuple), g the fluid's own collision of them (forcing included: the fluid's
    collision is weighted by 1 - B), rho and u the moments of that collision (u half-force corrected), B and the
    solid velocity v given. Omega^S (``operator``, a code of SOLID_OPERATORS):

        noble:          [f_opp(i) - feq_opp(i)(rho, u)] - [f_i - feq_i(rho, v)]             (N&T Eq. 8)
        superposition:  feq_i(rho, v) - f_i + (1 - 1/tau) [f_i - feq_i(rho, u)]      (Owen et al. 2011)

    with ``parameter`` = 1 - 1/tau. The odd bounce-back instead weights only the odd part of the fluid's collision
    against its bounce-back about the solid's momentum:

        odd_bounce:     f*_i = g+_i + (1 - B) g-_i + B (6 w_i rho c_i.v - f-_i),  f+-_i = (f_i +- f_opp(i))/2,

    (Ladd's 1994 moving-wall bounce-back of the odd part) where B < 1, and where B = 1 (a fully covered cell)
    f*_i = f+_i + (1 - s) 6 w_i rho c_i.v + s (feq-_i(rho, u) + feq-_i(rho, v)) - f-_i, feq-_i(rho, a) =
    3 w_i rho c_i.a, s = ``parameter`` (COVERED_RESET: 0.1 for "odd_bounce", 1 for "odd_bounce_reset"): the same
    bounce-back with a share s of the momentum set to rho v (the odd part of the noble operator's result) rather
    than reflected, so that momentum left inside a disc dies out instead of ringing from step to step. All of
    them conserve mass. Returns (f* as a 9-tuple, and the momentum the
    solid receives, -B sum_i Omega^S_i c_i, as mx, my; for the odd bounce-back Omega^S_i = f_opp(i) - f_i + (the
    term added to -f-_i), so that it is 2 B (j - rho v), j = sum_i f_i c_i, and (2 - s) (j - rho v) where B = 1).
    Computed in float64 whatever the populations' precision."""
    rho = np.float64(rho)
    ux = np.float64(ux)
    uy = np.float64(uy)
    uu = ux * ux + uy * uy
    vv = vx * vx + vy * vy
    w_a = 1.0 / 9.0
    w_d = 1.0 / 36.0
    rest = _solid_pair(f[0], f[0], g[0], g[0], 4.0 / 9.0, 0.0, 0.0, rho, uu, vv, b, operator, parameter)
    east = _solid_pair(f[1], f[3], g[1], g[3], w_a, ux, vx, rho, uu, vv, b, operator, parameter)
    north = _solid_pair(f[2], f[4], g[2], g[4], w_a, uy, vy, rho, uu, vv, b, operator, parameter)
    north_east = _solid_pair(f[5], f[7], g[5], g[7], w_d, ux + uy, vx + vy, rho, uu, vv, b, operator, parameter)
    north_west = _solid_pair(f[6], f[8], g[6], g[8], w_d, uy - ux, vy - vx, rho, uu, vv, b, operator, parameter)
    mx = -b * (east[2] + north_east[2] - north_west[2])
    my = -b * (north[2] + north_east[2] + north_west[2])
    return ((rest[0], east[0], north[0], east[1], north[1], north_east[0], north_west[0], north_east[1],
             north_west[1]), mx, my)


@njit(error_model="numpy", inline="always")
def _store_solid(f, g, rho, ux, uy, fx, fy, dst, column, slot, weight, velocity, exchange, fraction, operator,
                 parameter):
    """:func:`store_partially_saturated` with the arrays of ``coupling`` unpacked: f* stored in column ``column``
    of the (9, P) buffer ``dst``. (fx, fy) is the cell's body-force density F: the odd bounce-back adds
    3 w_i c_i.(B - eps) F, so that the fluid of the cell feels (1 - eps) F instead of the (1 - B) F of the
    weighted collision; a fully covered cell (eps = 1) has no body force, so its u is j / rho."""
    b = weight[slot]
    if operator == OPERATOR_ODD_BOUNCE:
        ux = ux - 0.5 * fraction[slot] * fx / rho
        uy = uy - 0.5 * fraction[slot] * fy / rho
    out, mx, my = solid_collision((f[0], f[1], f[2], f[3], f[4], f[5], f[6], f[7], f[8]), g, rho, ux, uy,
                                  b, velocity[0, slot], velocity[1, slot], operator, parameter)
    if operator == OPERATOR_ODD_BOUNCE:
        share = 3.0 * (b - fraction[slot])
        px = share * fx
        py = share * fy
        w_a = 1.0 / 9.0
        w_d = 1.0 / 36.0
        out = (out[0], out[1] + w_a * px, out[2] + w_a * py, out[3] - w_a * px, out[4] - w_a * py,
               out[5] + w_d * (px + py), out[6] + w_d * (py - px), out[7] - w_d * (px + py), out[8] - w_d * (py - px))
    dst[0, column] = out[0]  # literal indices: a loop index into a tuple costs a copy of it per access
    dst[1, column] = out[1]
    dst[2, column] = out[2]
    dst[3, column] = out[3]
    dst[4, column] = out[4]
    dst[5, column] = out[5]
    dst[6, column] = out[6]
    dst[7, column] = out[7]
    dst[8, column] = out[8]
    exchange[0, slot] = mx
    exchange[1, slot] = my


@njit(error_model="numpy", **FUSED_MULTIPLY_ADD)
def store_partially_saturated(f, g, rho, ux, uy, fx, fy, dst, cell, slot, coupling):
    """Store :func:`solid_collision` of a cell in column ``cell`` of ``dst``, with B and the solid velocity of
    entry ``slot`` of ``coupling`` (:func:`coupling_arrays`) and the cell's body-force density (fx, fy); record in
    that entry the momentum the solid receives. A call per cell (the sparse pass): numba 0.68 lost the stores
    into the arrays of ``coupling`` when the tuple was unpacked in a function inlined at the IR level."""
    weight, velocity, exchange, operator, parameter, fraction = coupling
    if operator == OPERATOR_NOBLE:
        _store_solid(f, g, rho, ux, uy, fx, fy, dst, cell, slot, weight, velocity, exchange, fraction,
                     OPERATOR_NOBLE, parameter)
    elif operator == OPERATOR_SUPERPOSITION:
        _store_solid(f, g, rho, ux, uy, fx, fy, dst, cell, slot, weight, velocity, exchange, fraction,
                     OPERATOR_SUPERPOSITION, parameter)
    else:
        _store_solid(f, g, rho, ux, uy, fx, fy, dst, cell, slot, weight, velocity, exchange, fraction,
                     OPERATOR_ODD_BOUNCE, parameter)


@njit(error_model="numpy", inline="always")
def _saturate_coupled_cell(src, dst, row, south, north, x, w, e, y, slot, accel, field, weight, velocity, exchange,
                           fraction, operator, parameter):
    """Coupled cell x of row y, away from any boundary, just after the dense pass over its row: f pulled again
    from the (9, P) buffer ``src`` (row offsets ``row``, ``south``, ``north`` and the wrapped neighbours w, e of
    :func:`_pull_collide`), the fluid's collision g read back from ``dst`` (both still in the cache), rho and the
    half-force-corrected u = (sum_i f_i c_i + F/2) / rho of that collision recomputed (the contract of every
    operator's collision), and the solid term of entry ``slot`` stored over g (:func:`_store_solid`). Not redoing
    the collision keeps this independent of the operator. The buffers are indexed whole, as in the sparse pass
    (through the 18 row views of the dense pass it ran no faster)."""
    column = row + x
    f = (src[0, column], src[1, row + w], src[2, south + x], src[3, row + e], src[4, north + x], src[5, south + w],
         src[6, south + e], src[7, north + e], src[8, north + w])
    g = (dst[0, column], dst[1, column], dst[2, column], dst[3, column], dst[4, column], dst[5, column],
         dst[6, column], dst[7, column], dst[8, column])
    rho = 0.0 + f[0] + f[1] + f[2] + f[3] + f[4] + f[5] + f[6] + f[7] + f[8]
    jx = 0.0 + f[1] - f[3] + f[5] - f[6] - f[7] + f[8]
    jy = 0.0 + f[2] - f[4] + f[5] + f[6] - f[7] - f[8]
    fx = 0.0
    fy = 0.0
    if accel is not None:
        forcing = cell_forcing(accel, field, y, x)
        fx = rho * forcing[0] + forcing[2]
        fy = rho * forcing[1] + forcing[3]
        jx += 0.5 * fx
        jy += 0.5 * fy
    _store_solid(f, g, rho, jx / rho, jy / rho, fx, fy, dst, column, slot, weight, velocity, exchange, fraction,
                 operator, parameter)


@njit(error_model="numpy", **FUSED_MULTIPLY_ADD)
def stream_collide_coupled_row(src, dst, y, ny, nx, rates, accel, field, coupled_rows, coupling):
    """:func:`stream_collide_row` of row y, then :func:`_saturate_coupled_cell` for the coupled interior cells of
    that row, run by run: ``coupled_rows`` = (row_start (ny + 1,), run_x, run_length, run_slot) from
    :func:`index_coupled_cells`. Within a run the cells and their slots are consecutive, so the loop over it reads
    and writes every array with unit stride; only a run's cells at x = 0 and x = nx - 1 wrap (a select on the
    neighbours' columns, so that the cell's code is inlined once per operator: a copy for each end had made the
    coupled kernels' compilation 1.7 times longer). (The loop stays
    scalar: LLVM vectorises it only with unsigned indices and some 400 runtime alias checks, and for runs of a
    disc's width, ~10 cells, the checks cost what the vectors saved: 20.9 ms per step either way, 1,000 discs on
    1024^2, one thread.) The cells are inlined, with the arrays passed one by one: a function call per cell with the
    arrays as arguments cost ~150 ns (reference counts of each array). The solid term is arithmetic-bound: it is
    compiled with fused multiply-adds (FUSED_MULTIPLY_ADD; the dense row function keeps its exact rounding), and
    the loop is copied per solid operator so that the operator is a constant in it (a test per direction pair
    had split the cell's code and spilled registers): 60 -> 47 ns per cell, one thread."""
    stream_collide_row(src, dst, y, ny, nx, rates, accel, field)
    weight, velocity, exchange, operator, parameter, fraction = coupling
    if operator == OPERATOR_NOBLE:  # the operator a constant in each copy of the loop: no branch in the cells
        _saturate_runs(src, dst, y, ny, nx, accel, field, coupled_rows, weight, velocity, exchange, fraction,
                       OPERATOR_NOBLE, parameter)
    elif operator == OPERATOR_SUPERPOSITION:
        _saturate_runs(src, dst, y, ny, nx, accel, field, coupled_rows, weight, velocity, exchange, fraction,
                       OPERATOR_SUPERPOSITION, parameter)
    else:
        _saturate_runs(src, dst, y, ny, nx, accel, field, coupled_rows, weight, velocity, exchange, fraction,
                       OPERATOR_ODD_BOUNCE, parameter)


@njit(error_model="numpy", inline="always")
def _saturate_runs(src, dst, y, ny, nx, accel, field, coupled_rows, weight, velocity, exchange, fraction, operator,
                   parameter):
    """The loop of :func:`stream_collide_coupled_row` over the coupled runs of row y."""
    row_start, run_x, run_length, run_slot = coupled_rows
    row = y * nx
    south = (y - 1 if y > 0 else ny - 1) * nx
    north = (y + 1 if y < ny - 1 else 0) * nx
    for r in range(row_start[y], row_start[y + 1]):
        first = run_x[r]
        shift = run_slot[r] - first  # slot of cell x: x + shift
        for x in range(first, first + run_length[r]):
            west = x - 1 if x > 0 else nx - 1  # one copy of the cell for the ends too (half the compile time)
            east = x + 1 if x < nx - 1 else 0
            _saturate_coupled_cell(src, dst, row, south, north, x, west, east, y, x + shift, accel, field, weight,
                                   velocity, exchange, fraction, operator, parameter)


@njit(cache=True, error_model="numpy", inline="always")
def row_of(cell, nx, inverse_nx):
    """cell // nx without the integer division (40 cycles, as much as the rest of a cell's bookkeeping): the
    product with 1/nx, rounded down, then corrected by one where the rounding of the product crossed a row."""
    y = np.int64((cell + 0.5) * inverse_nx)
    if y * nx > cell:
        y -= 1
    elif (y + 1) * nx <= cell:
        y += 1
    return y


@njit(cache=True, error_model="numpy")
def index_coupled_cells(cells, boundary_index, nx, ny, boundary_slot, row_start, run_x, run_length, run_slot,
                        run_row):
    """Split the coupled ``cells`` (flat, unique; entry k is slot k) between the sparse pass and the dense one,
    in one pass over them, into arrays the caller keeps between steps: ``boundary_slot`` the slot of each listed
    boundary cell (-1: not coupled), from ``boundary_index`` (lattice-sized: a cell's place in the boundary list,
    or -1); and the interior ones as runs, sorted by row, stably (a counting sort). A run is a stretch of entries
    k, k + 1, ... whose cells are consecutive in one row (a disc's cells in one row of its box, as the coupler
    lists them): run r starts at column ``run_x[r]`` with slot ``run_slot[r]`` and holds ``run_length[r]`` cells;
    the runs of row y are ``row_start[y]:row_start[y + 1]`` (``row_start`` (ny + 1,)). ``run_row`` is scratch.
    Every run array needs room for one run per cell. Returns the number of runs, or -1 (the arrays then hold
    nothing useful) if a cell lies outside the lattice."""
    boundary_slot[:] = -1
    row_start[:] = 0
    inverse_nx = 1.0 / nx
    runs = 0
    previous = -2  # the cell of entry k - 1 when it extends a run, else -2
    row_end = 0  # the first cell after the row of the open run
    length = 0  # of the open run, run runs - 1, kept in a register (0.46 -> 0.41 ms for 100,000 cells)
    for k in range(cells.shape[0]):
        cell = cells[k]
        if cell < 0 or cell >= nx * ny:  # here rather than by numpy: 0.07 ms for 100,000 cells
            return -1
        listed = boundary_index[cell] if boundary_slot.shape[0] else -1  # the lattice-sized lookup if needed
        if listed >= 0:
            boundary_slot[listed] = k
            previous = -2
            continue
        if cell == previous + 1 and cell < row_end:
            length += 1
        else:
            if runs:
                run_length[runs - 1] = length
            y = row_of(cell, nx, inverse_nx)
            row_end = (y + 1) * nx
            run_row[runs] = y
            run_x[runs] = cell - y * nx
            run_slot[runs] = k
            length = 1
            row_start[y + 1] += 1
            runs += 1
        previous = cell
    if runs:
        run_length[runs - 1] = length
    for y in range(ny):
        row_start[y + 1] += row_start[y]
    # place the runs by row: row_start[y] is the next free place of row y meanwhile; run_row becomes the order
    for r in range(runs):
        y = run_row[r]
        run_row[r] = row_start[y]
        row_start[y] += 1
    for y in range(ny, 0, -1):
        row_start[y] = row_start[y - 1]
    row_start[0] = 0
    _permute_runs(run_row, runs, run_x, run_length, run_slot)
    return runs


@njit(cache=True, error_model="numpy")
def _permute_runs(place, runs, run_x, run_length, run_slot):
    """Move run r to ``place[r]`` in the three run arrays, in place, cycle by cycle (``place`` is a permutation of
    0..runs-1 and is left as the identity)."""
    for start in range(runs):
        while place[start] != start:
            target = place[start]
            run_x[start], run_x[target] = run_x[target], run_x[start]
            run_length[start], run_length[target] = run_length[target], run_length[start]
            run_slot[start], run_slot[target] = run_slot[target], run_slot[start]
            place[start], place[target] = place[target], place[start]


@njit(cache=True, error_model="numpy")
def set_rest(buffer, cells, rho):
    """Equilibrium at rest, density ``rho``, on the listed (solid) cells of a (9, P) buffer."""
    for k in range(cells.shape[0]):
        for i in range(9):
            buffer[i, cells[k]] = W[i] * rho


@njit(cache=True, error_model="numpy", inline="always")
def wall_population(src, table, k, i):
    """The population f_i(x, t+1) that the wall of link ``links[k, i]`` < 0 sends back to boundary cell x =
    ``cells[k]`` over the streaming from f*(t) in ``src``, moving-wall term included (as :func:`pull_links`
    computes it), in float64."""
    cells, links, wall, _, _, _, neighbours, weights = table
    cell = cells[k]
    back = np.float64(bounced_population(src, cell, links, neighbours, weights, k, i))
    if wall[k, i] != 0.0:
        rho, _, _ = column_moments(src, cell)
        back += rho * wall[k, i]
    return back


@njit(cache=True, error_model="numpy")
def obstacle_force(buffer, table, link_row, link_dir, link_owner, link_velocity, count):
    """Momentum exchange on obstacles over the streaming from f*(t) in ``buffer`` to t + 1 (Ladd 1994), in the
    Galilean-invariant form of Wen, Zhang, Chen & Fang (2014), J. Comput. Phys. 266, 161, Eq. 17: per link from the
    fluid cell x of table row ``link_row`` along c_o = ``link_dir`` into the solid, with the wall moving at
    ``link_velocity`` u_w there and f_i(x, t+1) (c_i = -c_o) the population the wall sends back
    (:func:`wall_population`),

        F += f*_o(x) (c_o - u_w) - f_i(x, t+1) (c_i - u_w) = (f*_o + f_i) c_o - (f*_o - f_i) u_w,

    which is 2 f*_o c_o for a fixed halfway wall. Returns a (count, 2) array of lattice forces per unit depth,
    summed per ``link_owner``."""
    cells = table[0]
    force = np.zeros((count, 2))
    for n in range(link_row.shape[0]):
        k = link_row[n]
        o = link_dir[n]
        out = np.float64(buffer[o, cells[k]])
        back = wall_population(buffer, table, k, OPP[o])
        owner = link_owner[n]
        force[owner, 0] += (out + back) * CX[o] - (out - back) * link_velocity[n, 0]
        force[owner, 1] += (out + back) * CY[o] - (out - back) * link_velocity[n, 1]
    return force


@njit(cache=True, error_model="numpy")
def balance_obstacle_mass(src, dst, table, link_row, link_dir, link_owner, count):
    """The mass correction of interpolated and moving walls (:mod:`.curved_walls`): after a step from f*(t) in
    ``src`` to f*(t+1) in ``dst``, the mass each obstacle's links took into the wall and did not send back,
    sum over its links of f*_o(x) - f_i(x, t+1) (:func:`wall_population`), is added back in equal shares per link
    to the rest populations f*_0(t+1) of their cells (links as in :func:`obstacle_force`)."""
    cells = table[0]
    lost = np.zeros(count)
    links = np.zeros(count)
    for n in range(link_row.shape[0]):
        k = link_row[n]
        o = link_dir[n]
        lost[link_owner[n]] += src[o, cells[k]] - wall_population(src, table, k, OPP[o])
        links[link_owner[n]] += 1.0
    for n in range(link_row.shape[0]):
        owner = link_owner[n]
        dst[0, cells[link_row[n]]] += lost[owner] / links[owner]


@njit(cache=True, error_model="numpy")
def _scan_row(buffer, nx, accel, y, umax, where, bad):
    """Row y of :func:`state_scan`."""
    best = 0.0
    at = 0
    first_bad = -1
    for x in range(nx):
        rho, jx, jy = column_moments(buffer, y * nx + x)
        ux = jx / rho - 0.5 * accel[0]
        uy = jy / rho - 0.5 * accel[1]
        u2 = ux * ux + uy * uy
        if not (np.isfinite(u2) and np.isfinite(rho)):
            if first_bad < 0:
                first_bad = x
        elif u2 > best:
            best = u2
            at = x
    umax[y] = best
    where[y] = at
    bad[y] = first_bad


@njit(cache=True, parallel=True, error_model="numpy")
def state_scan(buffer, ny, nx, accel):
    """Per row of a (9, P) buffer: the largest |u|^2 and its column, and the first column with a non-finite
    density or velocity. u = (j - F/2)/rho from post-collision populations with F = rho a (the uniform part
    only: a cheap check)."""
    umax = np.zeros(ny)
    where = np.zeros(ny, dtype=np.int64)
    bad = np.full(ny, -1, dtype=np.int64)
    for y in numba.prange(ny):
        _scan_row(buffer, nx, accel, np.int64(y), umax, where, bad)
    return umax, where, bad


@njit(cache=True, error_model="numpy")
def state_scan_serial(buffer, ny, nx, accel):
    """:func:`state_scan` on one thread, for small lattices (a parallel region costs more than the scan there,
    up to 24 ms on a 16 x 3 lattice when another process holds a core)."""
    umax = np.zeros(ny)
    where = np.zeros(ny, dtype=np.int64)
    bad = np.full(ny, -1, dtype=np.int64)
    for y in range(ny):
        _scan_row(buffer, nx, accel, y, umax, where, bad)
    return umax, where, bad
