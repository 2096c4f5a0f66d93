"""Numba kernels of the linear-contact DEM for discs (Cundall & Strack 1979), SI units, per unit depth.

Data layout (structure of arrays, float64 unless said):

* particles: ``position`` (n, 2), ``velocity`` (n, 2) at the half step t - dt/2 (leapfrog), ``spin`` (n,) at the
  half step, ``inverse_mass`` (n,), ``inverse_inertia`` (n,), ``free`` (n, 3) with 1.0 where x, y or the rotation
  may accelerate and 0.0 where the degree of freedom is blocked;
* neighbour pairs (i < j within r_i + r_j + skin), in rows by i: ``row_start`` (n + 1,) int64 and ``pair_j``
  (p,) int32; the transposed index ``column_start`` (n + 1,) and ``column_pair`` (p,) lists, for each particle,
  the pairs in which it is the second member; ``shear`` (p,) holds the tangential force of each pair, the contact
  history;
* walls: segments ``wall_start`` (w, 2), ``wall_end`` (w, 2); ``wall_shear`` (n, w) is the history of each
  disc-wall contact;
* contact parameters per material pair, looked up as ``material_i * n_materials + material_j``: the table
  ``law`` (n_materials^2, 5) with columns kn [N/m/m], ks [N/m/m], tan(phi), cohesion [N/m] and the damping
  ratio zeta of the normal dashpot (0: none).

Sign convention of a contact between a "first" body A and a "second" body B: n is the unit vector from A to B,
t = (-n_y, n_x). The scalar tangential force ``fs`` acts on A along +t and on B along -t; the normal force fn
pushes A along -n and B along +n. The contact point is the middle of the overlap, so the lever arms are
l = r - overlap / 2 for two discs (l_A + l_B = distance: angular momentum is conserved exactly) and l = r - overlap
for a disc on a wall; torques are l_A fs on A and l_B fs on B. For a wall, A is the wall (infinite mass, at rest)
and B the disc.
"""

from __future__ import annotations

import math

import numpy as np
from hybrid2d_core.numba_setup import configure, threaded

numba = configure()
njit = numba.njit
prange = numba.prange

LAW_COLUMNS = 5  # kn, ks, tan(phi), cohesion, zeta


@njit(cache=True)
def ordered_column_sums(per_disc):
    """Column sums of ``per_disc`` (n, k) in disc order. The energy diagnostics of the parallel kernels are kept
    per disc and summed here, serially, so that they do not depend on how prange splits the discs among threads
    (a scalar reduction inside prange adds one partial sum per thread, whose rounding changes with the thread
    count)."""
    totals = np.zeros(per_disc.shape[1])
    for i in range(per_disc.shape[0]):
        for k in range(per_disc.shape[1]):
            totals[k] += per_disc[i, k]
    return totals


# ----------------------------------------------------------------------------------------------- contact law
@njit(cache=True, inline="always")
def contact_law(law, row, overlap, normal_speed, tangential_speed, shear, inverse_mass_sum, dt):
    """One contact of the linear law (thesis Eqs. 2.17-2.22, Cundall & Strack 1979).

    fn = kn overlap - c_n w_n (total overlap; optional dashpot c_n = 2 zeta sqrt(m_eff kn), m_eff = 1/(1/m_A +
    1/m_B)); fs <- fs + ks v_t dt (incremental tangential spring), capped at |fs| <= kn overlap tan(phi) + c
    (Coulomb, Eq. 2.22; the cap uses the elastic normal force). v_n and v_t are the normal and tangential speeds
    of B relative to A at the contact point over the last step (v_n < 0: approaching). The dashpot acts on the
    synchronous normal speed w_n = v_n + fn (1/m_A + 1/m_B) dt / 2 of the pair, solved with fn (implicit in the
    dashpot, exact for an isolated pair), so that it is second-order like the springs; its work over the coming
    kick is c_n w_n^2 dt.
    Returns (fn, fs, friction work, viscous work, sliding flag) of this step; works in J/m."""
    kn = law[row, 0]
    ks = law[row, 1]
    zeta = law[row, 4]
    elastic = kn * overlap
    fn = elastic
    viscous_work = 0.0
    if zeta > 0.0 and inverse_mass_sum > 0.0:
        damping = 2.0 * zeta * math.sqrt(kn / inverse_mass_sum)
        half = 0.5 * dt * inverse_mass_sum
        synchronous = (normal_speed + half * elastic) / (1.0 + half * damping)
        fn -= damping * synchronous
        viscous_work = damping * synchronous * synchronous * dt
    trial = shear + ks * tangential_speed * dt
    cap = elastic * law[row, 2] + law[row, 3]
    friction_work = 0.0
    sliding = 0
    if abs(trial) > cap:
        limited = math.copysign(cap, trial)
        friction_work = cap * abs(trial - limited) / ks
        trial = limited
        sliding = 1
    return fn, trial, friction_work, viscous_work, sliding


@njit(cache=True, inline="always")
def minimum_image(d, length, periodic):
    """The shortest periodic image of a separation ``d`` along an axis of ``length``."""
    if periodic:
        d -= length * math.floor(d / length + 0.5)
    return d


# --------------------------------------------------------------------------------------------- pair forces
@threaded
def pair_forces(position, velocity, spin, radius, inverse_mass, material, row_start, pair_j, shear, law,
                n_materials, box, periodic_x, periodic_y, dt, pair_force):
    """Contact force of every neighbour pair at the current positions; ``shear`` is updated in place and
    ``pair_force`` (p, 4) receives (fx, fy, l_i fs, l_j fs): the force on the first disc and the two torques.
    A pair that does not overlap loses its history (shear = 0). ``dt`` is the step that brought the discs
    here (0 at the start). Returns (touching pairs, sliding pairs, friction work, viscous work)."""
    n = radius.shape[0]
    touching = 0
    sliding = 0
    works = np.empty((n, 2))
    for i in prange(n):
        friction_work = 0.0
        viscous_work = 0.0
        for p in range(row_start[i], row_start[i + 1]):
            j = pair_j[p]
            dx = minimum_image(position[j, 0] - position[i, 0], box[0], periodic_x)
            dy = minimum_image(position[j, 1] - position[i, 1], box[1], periodic_y)
            distance = math.sqrt(dx * dx + dy * dy)
            overlap = radius[i] + radius[j] - distance
            if overlap <= 0.0:
                shear[p] = 0.0
                pair_force[p, 0] = 0.0
                pair_force[p, 1] = 0.0
                pair_force[p, 2] = 0.0
                pair_force[p, 3] = 0.0
                continue
            arm_i = radius[i] - 0.5 * overlap
            arm_j = radius[j] - 0.5 * overlap
            nx = dx / distance
            ny = dy / distance
            rvx = velocity[j, 0] - velocity[i, 0]
            rvy = velocity[j, 1] - velocity[i, 1]
            normal_speed = rvx * nx + rvy * ny
            tangential_speed = -rvx * ny + rvy * nx - (spin[i] * arm_i + spin[j] * arm_j)
            fn, fs, wf, wv, slip = contact_law(law, material[i] * n_materials + material[j], overlap,
                                               normal_speed, tangential_speed, shear[p],
                                               inverse_mass[i] + inverse_mass[j], dt)
            shear[p] = fs
            pair_force[p, 0] = -fn * nx - fs * ny
            pair_force[p, 1] = -fn * ny + fs * nx
            pair_force[p, 2] = arm_i * fs
            pair_force[p, 3] = arm_j * fs
            touching += 1
            sliding += slip
            friction_work += wf
            viscous_work += wv
        works[i, 0] = friction_work
        works[i, 1] = viscous_work
    totals = ordered_column_sums(works)
    return touching, sliding, totals[0], totals[1]


@njit(cache=True, inline="always")
def closest_on_segment(px, py, ax, ay, bx, by):
    """The point of the segment [a, b] closest to p."""
    sx = bx - ax
    sy = by - ay
    s = ((px - ax) * sx + (py - ay) * sy) / (sx * sx + sy * sy)
    s = min(max(s, 0.0), 1.0)
    return ax + s * sx, ay + s * sy


@threaded
def gather_forces(position, velocity, spin, radius, inverse_mass, material, row_start, pair_j, column_start,
                  column_pair, pair_force, wall_start, wall_end, wall_material, wall_shear, law, n_materials, dt,
                  force, torque):
    """Sum the pair forces on each disc (+ on the first member, - on the second: Newton's third law holds
    bit for bit) and add the disc-wall contacts, whose history ``wall_shear`` (n, w) is updated in place.
    Writes ``force`` (n, 2) [N/m] and ``torque`` (n,) [N]. Returns (wall contacts, sliding wall contacts,
    friction work, viscous work) of the wall contacts."""
    n = radius.shape[0]
    walls = wall_start.shape[0]
    touching = 0
    sliding = 0
    works = np.empty((n, 2))
    for i in prange(n):
        friction_work = 0.0
        viscous_work = 0.0
        fx = 0.0
        fy = 0.0
        tq = 0.0
        for p in range(row_start[i], row_start[i + 1]):
            fx += pair_force[p, 0]
            fy += pair_force[p, 1]
            tq += pair_force[p, 2]
        for k in range(column_start[i], column_start[i + 1]):
            p = column_pair[k]
            fx -= pair_force[p, 0]
            fy -= pair_force[p, 1]
            tq += pair_force[p, 3]
        for w in range(walls):
            qx, qy = closest_on_segment(position[i, 0], position[i, 1], wall_start[w, 0], wall_start[w, 1],
                                        wall_end[w, 0], wall_end[w, 1])
            dx = position[i, 0] - qx
            dy = position[i, 1] - qy
            distance = math.sqrt(dx * dx + dy * dy)
            overlap = radius[i] - distance
            if overlap <= 0.0 or distance == 0.0:
                wall_shear[i, w] = 0.0
                continue
            nx = dx / distance
            ny = dy / distance
            normal_speed = velocity[i, 0] * nx + velocity[i, 1] * ny
            tangential_speed = -velocity[i, 0] * ny + velocity[i, 1] * nx - spin[i] * distance
            fn, fs, wf, wv, slip = contact_law(law, wall_material[w] * n_materials + material[i], overlap,
                                               normal_speed, tangential_speed, wall_shear[i, w],
                                               inverse_mass[i], dt)
            wall_shear[i, w] = fs
            fx += fn * nx + fs * ny
            fy += fn * ny - fs * nx
            tq += distance * fs
            touching += 1
            sliding += slip
            friction_work += wf
            viscous_work += wv
        force[i, 0] = fx
        force[i, 1] = fy
        torque[i] = tq
        works[i, 0] = friction_work
        works[i, 1] = viscous_work
    totals = ordered_column_sums(works)
    return touching, sliding, totals[0], totals[1]


# --------------------------------------------------------------------------------------------- integration
@njit(cache=True, inline="always")
def damped_acceleration(force, speed_estimate, weight, inverse_mass, alpha, undamped):
    """Acceleration of one degree of freedom under Cundall's local damping (thesis Eqs. 2.25-2.27):
    (F - alpha |F| sign(v) + F_undamped) / m. sign(0) = 0. Returns (acceleration, damping force)."""
    damping = 0.0
    if speed_estimate > 0.0:
        damping = -alpha * abs(force)
    elif speed_estimate < 0.0:
        damping = alpha * abs(force)
    return (force + damping + undamped) * inverse_mass * weight, damping


@njit(cache=True, inline="always")
def translation_acceleration(i, k, velocity, contact_force, load_force, mass, inverse_mass, free, gravity, alpha,
                             damp_gravity, previous_dt):
    """Damped acceleration of disc i along axis k at time t, and its damping force: gravity joins the damped force
    or not (``damp_gravity``), and the damping sign uses v(t) = v(t - dt/2) + a(t) previous_dt / 2."""
    weight_g = gravity[k] * mass[i]
    total = contact_force[i, k] + load_force[i, k]
    undamped = 0.0
    if damp_gravity:
        total += weight_g
    else:
        undamped = weight_g
    estimate = velocity[i, k] + 0.5 * previous_dt * (total + undamped) * inverse_mass[i]
    return damped_acceleration(total, estimate, free[i, k], inverse_mass[i], alpha, undamped)


@njit(cache=True, inline="always")
def rotation_acceleration(i, spin, contact_torque, load_torque, inverse_inertia, free, alpha, previous_dt):
    """Damped angular acceleration of disc i at time t, and its damping torque (as
    :func:`translation_acceleration`)."""
    total = contact_torque[i] + load_torque[i]
    estimate = spin[i] + 0.5 * previous_dt * total * inverse_inertia[i]
    return damped_acceleration(total, estimate, free[i, 2], inverse_inertia[i], alpha, 0.0)


@threaded
def leapfrog(position, velocity, spin, angle, contact_force, contact_torque, load_force, load_torque, mass,
             inverse_mass, inverse_inertia, free, gravity, alpha, damp_gravity, previous_dt, dt, box, periodic_x,
             periodic_y, built_position, image):
    """One leapfrog step (thesis Eqs. 2.28-2.33) with local damping.

    The velocity kick spans (previous_dt + dt) / 2: half a step at the start (previous_dt = 0, Eq. 2.32) and a
    full step afterwards. The damping sign uses the estimate v(t) = v(t - dt/2) + a(t) previous_dt / 2 of the
    synchronous velocity. Positions on periodic axes are wrapped into [0, L); ``image`` (n, 2) counts the
    crossings.
    Returns (damping work, load work, largest squared displacement since ``built_position``); works in J/m,
    computed as F . (v_old + v_new) / 2 times the kick, the same product that changes the kinetic energy."""
    n = mass.shape[0]
    kick = 0.5 * (previous_dt + dt)
    works = np.empty((n, 2))
    moved = 0.0
    for i in prange(n):
        damping_work = 0.0
        load_work = 0.0
        for k in range(2):
            accel, damping = translation_acceleration(i, k, velocity, contact_force, load_force, mass, inverse_mass,
                                                      free, gravity, alpha, damp_gravity, previous_dt)
            old = velocity[i, k]
            new = old + accel * kick
            velocity[i, k] = new
            mean = 0.5 * (old + new) * kick * free[i, k]
            damping_work -= damping * mean
            load_work += load_force[i, k] * mean
            position[i, k] += new * dt
        accel, damping = rotation_acceleration(i, spin, contact_torque, load_torque, inverse_inertia, free, alpha,
                                               previous_dt)
        old = spin[i]
        new = old + accel * kick
        spin[i] = new
        mean = 0.5 * (old + new) * kick * free[i, 2]
        damping_work -= damping * mean
        load_work += load_torque[i] * mean
        angle[i] += new * dt
        if periodic_x:
            shift = math.floor(position[i, 0] / box[0])
            position[i, 0] -= box[0] * shift
            image[i, 0] += int(shift)
        if periodic_y:
            shift = math.floor(position[i, 1] / box[1])
            position[i, 1] -= box[1] * shift
            image[i, 1] += int(shift)
        mx = minimum_image(position[i, 0] - built_position[i, 0], box[0], periodic_x)
        my = minimum_image(position[i, 1] - built_position[i, 1], box[1], periodic_y)
        moved = max(moved, mx * mx + my * my)
        works[i, 0] = damping_work
        works[i, 1] = load_work
    totals = ordered_column_sums(works)
    return totals[0], totals[1], moved


@threaded
def synchronous_velocity(velocity, spin, contact_force, contact_torque, load_force, load_torque, mass,
                         inverse_mass, inverse_inertia, free, gravity, alpha, damp_gravity, previous_dt,
                         out_velocity, out_spin):
    """v(t) = v(t - dt/2) + a(t) dt/2 with the same damped acceleration that the next kick will use. Returns the
    works of local damping and of the load over that half step (F . (v(t - dt/2) + v(t)) / 2 dt/2): the part of the
    coming kick that belongs to the time before t, so that energies at t balance."""
    n = mass.shape[0]
    half = 0.5 * previous_dt
    works = np.empty((n, 2))
    for i in prange(n):
        damping_work = 0.0
        load_work = 0.0
        for k in range(2):
            accel, damping = translation_acceleration(i, k, velocity, contact_force, load_force, mass, inverse_mass,
                                                      free, gravity, alpha, damp_gravity, previous_dt)
            out_velocity[i, k] = velocity[i, k] + half * accel
            mean = 0.5 * (velocity[i, k] + out_velocity[i, k]) * half * free[i, k]
            damping_work -= damping * mean
            load_work += load_force[i, k] * mean
        accel, damping = rotation_acceleration(i, spin, contact_torque, load_torque, inverse_inertia, free, alpha,
                                               previous_dt)
        out_spin[i] = spin[i] + half * accel
        mean = 0.5 * (spin[i] + out_spin[i]) * half * free[i, 2]
        damping_work -= damping * mean
        load_work += load_torque[i] * mean
        works[i, 0] = damping_work
        works[i, 1] = load_work
    totals = ordered_column_sums(works)
    return totals[0], totals[1]


# -------------------------------------------------------------------------------------------------- energy
@threaded
def elastic_energy(position, radius, material, row_start, pair_j, shear, wall_start, wall_end, wall_material,
                   wall_shear, law, n_materials, box, periodic_x, periodic_y, pair_energy, wall_energy):
    """Energy stored in the contact springs [J/m]: kn overlap^2 / 2 + fs^2 / (2 ks) per contact, written per
    pair into ``pair_energy`` (p,) and per disc for its wall contacts into ``wall_energy`` (n,); returns the total."""
    n = radius.shape[0]
    per_disc = np.empty((n, 1))
    for i in prange(n):
        energy = 0.0
        for p in range(row_start[i], row_start[i + 1]):
            j = pair_j[p]
            dx = minimum_image(position[j, 0] - position[i, 0], box[0], periodic_x)
            dy = minimum_image(position[j, 1] - position[i, 1], box[1], periodic_y)
            overlap = radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy)
            stored = 0.0
            if overlap > 0.0:
                row = material[i] * n_materials + material[j]
                stored = 0.5 * law[row, 0] * overlap * overlap + 0.5 * shear[p] * shear[p] / law[row, 1]
            pair_energy[p] = stored
            energy += stored
        on_walls = 0.0
        for w in range(wall_start.shape[0]):
            qx, qy = closest_on_segment(position[i, 0], position[i, 1], wall_start[w, 0], wall_start[w, 1],
                                        wall_end[w, 0], wall_end[w, 1])
            overlap = radius[i] - math.sqrt((position[i, 0] - qx) ** 2 + (position[i, 1] - qy) ** 2)
            if overlap > 0.0:
                row = wall_material[w] * n_materials + material[i]
                on_walls += 0.5 * law[row, 0] * overlap * overlap + 0.5 * wall_shear[i, w] ** 2 / law[row, 1]
        wall_energy[i] = on_walls
        per_disc[i, 0] = energy + on_walls
    return ordered_column_sums(per_disc)[0]


# --------------------------------------------------------------------------------------- neighbour search
@njit(cache=True)
def bin_particles(position, cell_size, cells_x, cells_y):
    """Counting sort of the discs into a uniform grid of ``cells_x`` x ``cells_y`` cells (linked cells).
    Discs outside the grid are clamped into the edge cells; clamping never separates two discs that are
    closer than a cell, so neighbours stay in neighbouring cells. Returns (cell of each disc, cell_start
    (cells + 1,), cell_members (n,))."""
    n = position.shape[0]
    cells = cells_x * cells_y
    cell = np.empty(n, np.int64)
    start = np.zeros(cells + 1, np.int64)
    for i in range(n):
        cx = min(max(int(math.floor(position[i, 0] / cell_size[0])), 0), cells_x - 1)
        cy = min(max(int(math.floor(position[i, 1] / cell_size[1])), 0), cells_y - 1)
        cell[i] = cy * cells_x + cx
        start[cell[i] + 1] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(n, np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return cell, start, members


@njit(cache=True, inline="always")
def _stencil_cell(c, a, cells, periodic):
    """The a-th (a = 0, 1, 2) neighbouring cell index of cell c along one axis, or -1. A periodic axis with
    fewer than three cells visits each of its cells once."""
    if periodic and cells < 3:
        return a if a < cells else -1
    k = c - 1 + a
    if periodic:
        return k % cells
    return k if 0 <= k < cells else -1


@njit(cache=True, inline="always")
def _scan_neighbours(i, position, radius, skin, cell, cells_x, cells_y, cell_start, cell_members, box,
                     periodic_x, periodic_y, out, offset):
    """Count the discs j > i within r_i + r_j + skin of disc i; write them to out[offset:] if out is given."""
    cx = cell[i] % cells_x
    cy = cell[i] // cells_x
    found = 0
    for b in range(3):
        ny = _stencil_cell(cy, b, cells_y, periodic_y)
        if ny < 0:
            continue
        for a in range(3):
            nx = _stencil_cell(cx, a, cells_x, periodic_x)
            if nx < 0:
                continue
            c = ny * cells_x + nx
            for m in range(cell_start[c], cell_start[c + 1]):
                j = cell_members[m]
                if j <= i:
                    continue
                dx = minimum_image(position[j, 0] - position[i, 0], box[0], periodic_x)
                dy = minimum_image(position[j, 1] - position[i, 1], box[1], periodic_y)
                reach = radius[i] + radius[j] + skin
                if dx * dx + dy * dy < reach * reach:
                    if out.shape[0] > 0:
                        out[offset + found] = j
                    found += 1
    return found


@threaded
def neighbour_pairs(position, radius, skin, cell_size, cells_x, cells_y, box, periodic_x, periodic_y):
    """Verlet list: every pair i < j with |x_j - x_i| < r_i + r_j + skin, found through the cell grid in
    O(n). Returns (row_start (n + 1,), pair_j (p,) int32), rows ordered by i."""
    n = position.shape[0]
    cell, cell_start, cell_members = bin_particles(position, cell_size, cells_x, cells_y)
    counts = np.zeros(n + 1, np.int64)
    nothing = np.empty(0, np.int32)
    for i in prange(n):
        counts[i + 1] = _scan_neighbours(i, position, radius, skin, cell, cells_x, cells_y, cell_start,
                                         cell_members, box, periodic_x, periodic_y, nothing, 0)
    for i in range(n):
        counts[i + 1] += counts[i]
    pair_j = np.empty(counts[n], np.int32)
    for i in prange(n):
        _scan_neighbours(i, position, radius, skin, cell, cells_x, cells_y, cell_start, cell_members, box,
                         periodic_x, periodic_y, pair_j, counts[i])
    return counts, pair_j


@njit(cache=True)
def transpose_pairs(row_start, pair_j, n):
    """For each disc j, the pairs in which it is the second member: (column_start (n + 1,), column_pair)."""
    pairs = pair_j.shape[0]
    start = np.zeros(n + 1, np.int64)
    for p in range(pairs):
        start[pair_j[p] + 1] += 1
    for j in range(n):
        start[j + 1] += start[j]
    fill = start[:-1].copy()
    column = np.empty(pairs, np.int64)
    for p in range(pairs):
        j = pair_j[p]
        column[fill[j]] = p
        fill[j] += 1
    return start, column


@threaded
def carry_history(old_row_start, old_pair_j, old_shear, row_start, pair_j):
    """The tangential force of each new pair, taken from the same pair in the old list (0 if it is new)."""
    n = row_start.shape[0] - 1
    shear = np.zeros(pair_j.shape[0])
    for i in prange(n):
        for p in range(row_start[i], row_start[i + 1]):
            for q in range(old_row_start[i], old_row_start[i + 1]):
                if old_pair_j[q] == pair_j[p]:
                    shear[p] = old_shear[q]
                    break
    return shear
