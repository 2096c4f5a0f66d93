"""The D2Q9 lattice Boltzmann fluid component (FluidSolver and SupportsPartialSaturation of
hybrid2d_core.protocols), with the collision operator as a part: BGK here, TRT/MRT in other plugins.

State: two population buffers (9, P) holding post-collision populations (the current one and the one the next
step writes), in float64 or float32, padded planes (streaming.allocate_populations); ``f`` is the (9, ny, nx) view
of the current one. Macroscopic fields are computed when asked, not stored. One step is the dense
pull-stream-collide kernel over the whole lattice (periodic wrap) followed by the sparse boundary pass over the
boundary cells; with a coupler, the coupled (partially saturated) cells get the solid term inside those two
passes (see streaming.py). Lattice units inside, SI outside.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from hybrid2d_core.errors import SceneError, StateProblem
from hybrid2d_core.scene import MACH_LIMIT, SIDES, check_mach

from . import curved_walls, kernels, streaming
from .boundaries import INWARD, Obstacle, SideBoundary, side_cells
from .lattice import CS2, OPPOSITE, Q, VELOCITIES, WEIGHTS, equilibrium
from .loops import LoopKernels

#: Lattices (and coupled-cell lists) smaller than this run their kernels on one thread.
PARALLEL_MIN_CELLS = 32768
#: Cells per block of rows in set_equilibrium: its temporaries (some ten arrays of nine populations) stay at a few
#: MB, instead of 2.6 times the populations' steady footprint when the whole lattice was done at once.
EQUILIBRIUM_BLOCK = 4096

_CORNERS = (("west", "south"), ("west", "north"), ("east", "south"), ("east", "north"))


@attrs.frozen
class CollisionOperator:
    """What a collision operator brings to :class:`LatticeFluid`: ``kernels``, the six loop kernels bound to its
    collision (:func:`.loops.bind_loops`), and ``rates``, the named tuple its collision reads, built for the
    scene's tau and precision."""

    name: str
    kernels: LoopKernels
    rates: tuple


def bgk_operator(tau: float, dtype) -> CollisionOperator:
    """BGK with omega = 1/tau (thesis Eq. 2.13)."""
    return CollisionOperator("bgk", kernels.LOOPS, kernels.BGKRates(np.dtype(dtype).type(1.0 / tau)))


@attrs.define(eq=False, slots=False)
class LatticeFluid:
    """D2Q9 lattice Boltzmann fluid with Guo forcing (thesis section 2.1; Guo et al. 2002) and the collision of
    ``operator`` (BGK by default).

    Built by :func:`build_fluid` from the scene. Densities are kg/m^3; forces on obstacles N/m (per unit depth).
    """

    units: object
    shape: tuple[int, int]
    domain_size: tuple[float, float]
    periodic: tuple[bool, bool]
    tau: float
    dtype: np.dtype
    boundaries: list = attrs.field(factory=list)
    reference_velocity: float | None = None
    reference_length: float | None = None
    accel: tuple[float, float] | None = None  # uniform body acceleration, lattice units
    force_field: np.ndarray | None = None  # (2, ny, nx) force density, lattice units
    operator: CollisionOperator | None = None  # None: BGK
    step_count: int = 0
    _populations: np.ndarray = attrs.field(init=False)  # (2, 9, P): the current buffer and the next one
    _current: int = attrs.field(init=False, default=0)

    # ------------------------------------------------------------------------------------------------ building
    def __attrs_post_init__(self):
        ny, nx = self.shape
        if self.operator is None:
            self.operator = bgk_operator(self.tau, self.dtype)
        self._populations = streaming.allocate_populations(ny, nx, self.dtype)
        if self.accel is not None:
            self.accel = tuple(self.dtype.type(a) for a in self.accel)
        for boundary in self.boundaries:
            if not isinstance(boundary, (SideBoundary, Obstacle)):  # it would be attached and then ignored
                raise SceneError(f"fluid.boundaries[{getattr(boundary, 'kind', '?')}]", type(boundary).__name__,
                                 "the lattice fluid applies only boundaries derived from hybrid2d_lbm_bgk.api's "
                                 "SideBoundary or Obstacle")
            boundary.attach(self)
        self._build_solids()
        self._build_link_table()
        self.set_coupled_cells(np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((2, 0)), "noble")
        self.set_equilibrium(density=self.units.rho0, velocity=(0.0, 0.0))

    @property
    def f(self) -> np.ndarray:
        """The current post-collision populations as a (9, ny, nx) view; assigning copies into it."""
        return streaming.cell_view(self._populations[self._current], *self.shape)

    @f.setter
    def f(self, values) -> None:
        self.f[...] = values

    @property
    def dt(self) -> float:
        """Time step [s]."""
        return self.units.dt

    @property
    def relaxation_time(self) -> float:
        return self.tau

    lattice_velocities = VELOCITIES
    lattice_weights = WEIGHTS
    opposite = OPPOSITE

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates x (nx,) and y (ny,) [m]."""
        ny, nx = self.shape
        dx = self.units.dx
        return (np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dx

    def _side_rules(self) -> dict[str, SideBoundary]:
        rules: dict[str, SideBoundary] = {}
        for boundary in self.boundaries:
            if not isinstance(boundary, SideBoundary):
                continue
            for side in boundary.sides:
                if side in rules:
                    raise SceneError(f"fluid.boundaries[{boundary.kind}]", side,
                                     f"the {side} side already has a {rules[side].kind} boundary")
                rules[side] = boundary
        for side in SIDES:
            axis = 0 if side in ("west", "east") else 1
            if not self.periodic[axis] and side not in rules:
                raise SceneError("fluid.boundaries", side, f"the {side} side is closed (Domain.periodic is False "
                                                          f"along {'xy'[axis]}) but has no boundary; add one "
                                                          f"(bounce_back, moving_wall, zou_he_*, outflow)")
        for a, b in _CORNERS:
            if a in rules and b in rules:
                ra, rb = rules[a].rule, rules[b].rule
                if ra != "wall" and rb != "wall" and not (ra == rb == "outflow"):
                    raise SceneError("fluid.boundaries", (a, b),
                                     f"the {a}-{b} corner joins two open sides ({rules[a].kind}, {rules[b].kind}); "
                                     f"close one of them with a wall or make its axis periodic")
        return rules

    def _build_solids(self) -> None:
        ny, nx = self.shape
        self.obstacles = [b for b in self.boundaries if isinstance(b, Obstacle)]
        names = [o.name for o in self.obstacles]
        if len(set(names)) != len(names):
            raise SceneError("fluid.boundaries[obstacle].name", names, "obstacle names must be unique")
        self.obstacle_id = np.full((ny, nx), -1, dtype=np.int32)
        for k, obstacle in enumerate(self.obstacles):
            self.obstacle_id[obstacle.solid_mask(self)] = k
        self.solid = self.obstacle_id >= 0
        self._solid_cells = np.flatnonzero(self.solid).astype(np.int64)

    def _build_link_table(self) -> None:
        """The sparse pass's cells and, per cell and direction, where its incoming population comes from."""
        ny, nx = self.shape
        rules = self._side_rules()
        special = np.zeros((ny, nx), dtype=bool)
        for side in rules:
            y, x = side_cells(side, self.shape)
            special[y, x] = True
        for i in range(1, Q):  # fluid cells with a solid neighbour
            special |= np.roll(self.solid, (-VELOCITIES[i, 1], -VELOCITIES[i, 0]), axis=(0, 1))
        special &= ~self.solid
        cells = np.flatnonzero(special).astype(np.int64)
        cy, cx = np.divmod(cells, nx)
        n = len(cells)
        src = np.empty((n, Q), dtype=np.int64)
        wall = np.zeros((n, Q))
        links = []  # (cell, direction into the solid, obstacle) for momentum exchange
        for i in range(Q):
            sx, sy = cx - VELOCITIES[i, 0], cy - VELOCITIES[i, 1]
            crossed = {}
            if self.periodic[0]:
                sx %= nx
            else:
                crossed["west"], crossed["east"] = sx < 0, sx >= nx
            if self.periodic[1]:
                sy %= ny
            else:
                crossed["south"], crossed["north"] = sy < 0, sy >= ny
            zou_he = np.zeros(n, dtype=bool)
            through_wall = np.zeros(n, dtype=bool)
            # A link through a corner crosses two walls and carries the sum of their velocities: the moving-wall
            # terms 6 w rho c.u_w of each tangential wall then cancel within every cell, so no wall adds mass.
            wall_u = np.zeros((n, 2))
            for side, hit in crossed.items():
                rule = rules[side]
                if rule.rule == "zou_he":
                    zou_he |= hit
                elif rule.rule == "wall":
                    through_wall |= hit
                    wall_u[hit] += rule.wall_velocity(side, self)
            bounce = through_wall & ~zou_he
            wall[bounce, i] = 6.0 * WEIGHTS[i] * (VELOCITIES[i, 0] * wall_u[bounce, 0] +
                                                  VELOCITIES[i, 1] * wall_u[bounce, 1])
            # outflow (and everything inside): clamp the source into the domain
            sxc, syc = np.clip(sx, 0, nx - 1), np.clip(sy, 0, ny - 1)
            source = syc * nx + sxc
            into_solid = self.solid.ravel()[source] & ~bounce & ~zou_he
            src[:, i] = np.where(bounce | zou_he | into_solid, -1, source)
            hit = np.flatnonzero(into_solid)
            links.append(np.stack([cells[hit], np.full(len(hit), OPPOSITE[i]),
                                   self.obstacle_id.ravel()[source[hit]]], axis=1))
        zh_kind = np.zeros(n, dtype=np.int64)
        zh_normal = np.zeros((n, 2), dtype=np.int64)
        zh_value = np.zeros((n, 2))
        index_of = np.full(ny * nx, -1, dtype=np.int32)
        index_of[cells] = np.arange(n)
        for side, rule in rules.items():
            if rule.rule != "zou_he":
                continue
            y, x = side_cells(side, self.shape)
            kind, values = rule.zou_he_values(self)
            fluid = ~self.solid[y, x]
            k = index_of[y[fluid] * nx + x[fluid]]
            zh_kind[k] = kind
            zh_normal[k] = INWARD[side]
            zh_value[k] = values[fluid]
        links = np.concatenate(links) if links else np.zeros((0, 3), dtype=np.int64)
        interpolation, self._link_velocity = self._obstacle_walls(links, index_of, src, wall)
        self._cells = cells
        self._table = (cells, src, wall.astype(self.dtype), zh_kind, zh_normal, zh_value, *interpolation)
        self._static_index = index_of
        self._links = links.astype(np.int64)
        self._link_rows = index_of[self._links[:, 0]].astype(np.int64)
        leaking = [o.conserve_mass and (o.wall != "halfway" or any(o.velocity) or o.angular_velocity != 0.0)
                   for o in self.obstacles]
        balanced = np.array(leaking, dtype=bool)[self._links[:, 2]] if len(self._links) else np.zeros(0, bool)
        self._balanced_links = (self._link_rows[balanced], self._links[balanced, 1], self._links[balanced, 2])

    def _obstacle_walls(self, links, index_of, src, wall):
        """The wall rule of each obstacle link (cell, direction o into the solid, obstacle): its fraction q and
        surface velocity from the obstacle (:meth:`Obstacle.wall_links`), the moving-wall term in ``wall``, and
        for interpolated walls the link's row of (neighbours, weights) marked in ``src`` (:mod:`.curved_walls`).
        Returns ((neighbours (m, 2), weights (m, 5)), the surface velocity of each link (n, 2), lattice units)."""
        ny, nx = self.shape
        dx = self.units.dx
        cell, direction, owner = links[:, 0], links[:, 1], links[:, 2]
        cy, cx = np.divmod(cell, nx)
        incoming = OPPOSITE[direction]
        velocity = np.zeros((len(links), 2))
        rows = [np.zeros((0, 2), dtype=np.int64)], [np.zeros((0, 5))]
        for k, obstacle in enumerate(self.obstacles):
            mine = np.flatnonzero(owner == k)
            c = VELOCITIES[direction[mine]]
            q, surface = obstacle.wall_links(self, (cx[mine] + 0.5) * dx, (cy[mine] + 0.5) * dx, c[:, 0] * dx,
                                             c[:, 1] * dx)
            velocity[mine] = surface / self.units.scale("velocity")
            factor = np.ones(len(mine))
            if obstacle.wall != "halfway":
                behind = [self._fluid_cell(cx[mine] - m * c[:, 0], cy[mine] - m * c[:, 1]) for m in (1, 2)]
                weights, factor, _ = curved_walls.bouzidi_weights(q, obstacle.wall, behind[0] >= 0, behind[1] >= 0)
                first = np.where((weights[:, 1] != 0) | (weights[:, 4] != 0), behind[0], -1)
                second = np.where(weights[:, 2] != 0, behind[1], -1)
                start = sum(len(r) for r in rows[1])
                src[index_of[cell[mine]], incoming[mine]] = -2 - (start + np.arange(len(mine)))
                rows[0].append(np.stack([first, second], axis=1))
                rows[1].append(weights)
            ci = VELOCITIES[incoming[mine]]
            wall[index_of[cell[mine]], incoming[mine]] = factor * 6.0 * WEIGHTS[incoming[mine]] * (
                ci[:, 0] * velocity[mine, 0] + ci[:, 1] * velocity[mine, 1])
        return (np.concatenate(rows[0]), np.concatenate(rows[1])), velocity

    def _fluid_cell(self, x, y) -> np.ndarray:
        """Flat index of the fluid cells (x, y) (wrapped along periodic axes), -1 where outside a closed side or
        solid."""
        ny, nx = self.shape
        inside = np.ones(len(x), dtype=bool)
        for axis, (value, n) in enumerate(((x, nx), (y, ny))):
            if self.periodic[axis]:
                value %= n
            else:
                inside &= (value >= 0) & (value < n)
        flat = np.where(inside, np.clip(y, 0, ny - 1) * nx + np.clip(x, 0, nx - 1), 0)
        return np.where(inside & ~self.solid.ravel()[flat], flat, -1)

    # ---------------------------------------------------------------------------------------------- state
    def set_equilibrium(self, density=None, velocity=(0.0, 0.0)) -> None:
        """Set the populations to equilibrium at ``density`` [kg/m^3] (default rho0) and ``velocity`` [m/s]:
        scalars or (2,) for uniform, or (ny, nx) / (2, ny, nx) arrays for a field. Solid cells are at rest."""
        ny, nx = self.shape
        rho = np.broadcast_to(np.asarray(self.units.rho0 if density is None else density, float), (ny, nx))
        u = np.asarray(velocity, dtype=float)
        u = np.broadcast_to(u.reshape(2, 1, 1) if u.shape == (2,) else u, (2, ny, nx))
        scale = self.units.scale("velocity")
        f = self.f
        rows = max(1, EQUILIBRIUM_BLOCK // nx)  # a block of rows at a time: no lattice-sized temporaries
        for start in range(0, ny, rows):
            block = slice(start, start + rows)
            solid = self.solid[block]
            f[:, block] = equilibrium(np.where(solid, 1.0, rho[block] / self.units.rho0),
                                      np.where(solid, 0.0, u[0, block] / scale),
                                      np.where(solid, 0.0, u[1, block] / scale))

    def set_force_field(self, force_density) -> None:
        """A per-cell body force density [N/m^3] (2, ny, nx) added to rho * body_acceleration; None removes it."""
        if force_density is None:
            self.force_field = None
            return
        field = np.asarray(force_density, dtype=float)
        if field.shape != (2,) + tuple(self.shape):
            raise ValueError(f"force field must have shape (2, ny, nx) = {(2,) + tuple(self.shape)}")
        self.force_field = np.ascontiguousarray(self.units.to_lattice(field, "force_density"))
        if self.accel is None:
            self.accel = (self.dtype.type(0.0), self.dtype.type(0.0))

    def step(self) -> None:
        """One time step: dense stream + collide (with the coupled interior cells redone row by row), sparse
        boundary pass (with the coupled boundary cells), the mass correction of interpolated and moving obstacle
        walls (streaming.balance_obstacle_mass)."""
        ny, nx = self.shape
        src, dst = self._populations[self._current], self._populations[1 - self._current]
        ops, rates = self.operator.kernels, self.operator.rates
        parallel = ny * nx >= PARALLEL_MIN_CELLS
        if len(self._coupled_interior_rows[1]):
            dense = ops.stream_collide_coupled if parallel else ops.stream_collide_coupled_serial
            dense(src, dst, ny, nx, rates, self.accel, self.force_field, self._coupled_interior_rows, self._coupling)
        else:
            dense = ops.stream_collide if parallel else ops.stream_collide_serial
            dense(src, dst, ny, nx, rates, self.accel, self.force_field)
        if len(self._cells):
            parts = streaming.boundary_parts(len(self._cells))
            if parts > 1:
                ops.boundary_pass(src, dst, self._table, parts, rates, self.accel, self.force_field, nx,
                                  self._coupled_static_slot, self._coupling)
            else:
                ops.boundary_pass_serial(src, dst, self._table, rates, self.accel, self.force_field, nx,
                                         self._coupled_static_slot, self._coupling)
        if len(self._balanced_links[0]):
            streaming.balance_obstacle_mass(src, dst, self._table, *self._balanced_links, len(self.obstacles))
        if len(self._solid_cells):
            streaming.set_rest(dst, self._solid_cells, 1.0)
        self._current = 1 - self._current
        self.step_count += 1

    def _force(self, rho, index=np.s_[...]):
        """Lattice force density F = rho a + F_cell on the cells selected by ``index``."""
        if self.accel is None:
            return None
        fx, fy = rho * self.accel[0], rho * self.accel[1]
        if self.force_field is not None:
            fx = fx + self.force_field[(0,) + index]
            fy = fy + self.force_field[(1,) + index]
        return fx, fy

    def lattice_moments(self, index=np.s_[...]):
        """rho, ux, uy (lattice units) at time t on the cells selected by ``index`` (into (ny, nx)).

        From post-collision populations: mass is unchanged by the collision and the momentum gained F, so the
        velocity of the collision is u = (sum f* c - F/2) / rho. Solid cells give rho = 1, u = 0."""
        f = self.f[(slice(None),) + (index if isinstance(index, tuple) else (index,))].astype(float)
        rho = f.sum(axis=0)
        jx = np.tensordot(VELOCITIES[:, 0].astype(float), f, axes=1)
        jy = np.tensordot(VELOCITIES[:, 1].astype(float), f, axes=1)
        force = self._force(rho, index if isinstance(index, tuple) else (index,))
        if force is not None:
            jx, jy = jx - 0.5 * force[0], jy - 0.5 * force[1]
        solid = self.solid[index]
        return rho, np.where(solid, 0.0, jx / rho), np.where(solid, 0.0, jy / rho)

    def fields(self) -> dict[str, np.ndarray]:
        """SI fields (ny, nx): density [kg/m^3], pressure p - p0 = cs^2 (rho - rho0) [Pa], velocity_x/_y [m/s],
        vorticity dv/dx - du/dy [1/s], solid (0/1). Coupled cells show the rho and u that the fluid's own collision
        used at the last step (the half-force-corrected u of the pre-collision populations: the solid term changes
        the populations that leave the cell, not the fluid's velocity there), recovered from what the step kept
        (:meth:`_coupled_velocity`)."""
        rho, ux, uy = self.lattice_moments()
        if len(self._coupled_cells):
            cells = self._coupled_cells
            ux.ravel()[cells], uy.ravel()[cells] = self._coupled_velocity(rho.ravel()[cells], ux.ravel()[cells],
                                                                         uy.ravel()[cells])
        scale = self.units.scale("velocity")
        vx, vy = ux * scale, uy * scale
        dx = self.units.dx
        return {"density": rho * self.units.rho0,
                "pressure": self.units.to_si(CS2 * (rho - 1.0), "pressure"),
                "velocity_x": vx, "velocity_y": vy,
                "vorticity": np.gradient(vy, dx, axis=1) - np.gradient(vx, dx, axis=0),
                "solid": self.solid.astype(np.int8)}

    def _coupled_velocity(self, rho, ux, uy) -> tuple[np.ndarray, np.ndarray]:
        """u of the fluid's collision on the coupled cells, from rho and u = (sum f* c - F/2) / rho of their
        post-collision populations (:meth:`lattice_moments`). There f* = (1 - B) g + B f + B Omega^S, with
        sum g c = J + F (the collision's contract), sum f c = J and -B sum Omega^S c = X, the exchange the step
        recorded; so sum f* c = J + (1 - B) F - X, and u = (J + F/2) / rho is the u given plus (X + B F) / rho.
        (The odd bounce-back weights the force by 1 - eps instead: there eps takes the place of B.)
        (Recovered rather than stored by the step: the stores cost 0.3 of its 11.5 ms with 1,000 discs.)"""
        exchange, fraction = self._coupling[2], self._coupling[5]
        force = self._force(rho, np.unravel_index(self._coupled_cells, self.shape))
        fx, fy = (0.0, 0.0) if force is None else force
        return ux + (exchange[0] + fraction * fx) / rho, uy + (exchange[1] + fraction * fy) / rho

    def total_mass(self) -> float:
        """Mass of the fluid per unit depth [kg/m] (solid cells excluded)."""
        rho = self.f.sum(axis=0, dtype=float)
        return float(rho[~self.solid].sum()) * self.units.rho0 * self.units.dx**2

    def where(self, cell_y: int, cell_x: int) -> str:
        x, y = (cell_x + 0.5) * self.units.dx, (cell_y + 0.5) * self.units.dx
        return f"cell (x={cell_x}, y={cell_y}) at x = {x:.6g} m, y = {y:.6g} m"

    def check_state(self) -> StateProblem | None:
        """NaN/Inf anywhere, or Mach |u|/cs above MACH_LIMIT (from the uniform force only; one pass)."""
        accel = self.accel if self.accel is not None else (0.0, 0.0)
        ny, nx = self.shape
        scan = streaming.state_scan if ny * nx >= PARALLEL_MIN_CELLS else streaming.state_scan_serial
        umax2, at, bad = scan(self._populations[self._current], ny, nx, accel)
        rows = np.flatnonzero(bad >= 0)
        if rows.size:
            y = int(rows[0])
            return StateProblem("NaN or Inf in the populations", self.where(y, int(bad[y])))
        y = int(np.argmax(umax2))
        mach = math.sqrt(umax2[y] / CS2)
        if mach > MACH_LIMIT:
            return StateProblem(f"Mach {mach:.3g} > {MACH_LIMIT}", self.where(y, int(at[y])))
        return None

    # -------------------------------------------------------------------------------------- obstacle forces
    def obstacle_forces(self) -> dict[str, tuple[float, float]]:
        """Force of the fluid on each obstacle [N/m] by momentum exchange over the streaming from t to t + 1."""
        links = self._links
        force = streaming.obstacle_force(self._populations[self._current], self._table, self._link_rows,
                                         links[:, 1], links[:, 2], self._link_velocity, len(self.obstacles))
        force = self.units.to_si(force, "force_per_depth")
        return {o.name: (float(force[k, 0]), float(force[k, 1])) for k, o in enumerate(self.obstacles)}

    # -------------------------------------------------------------------------- SupportsPartialSaturation
    def set_coupled_cells(self, cells, weight, solid_velocity, operator: str, fraction=None) -> None:
        """The partially saturated cells of the next step (SupportsPartialSaturation): flat y * nx + x, unique, with
        B (n,) and the solid velocity (2, n) per cell, the solid operator ("odd_bounce",
        "odd_bounce_reset", "noble" or "superposition") and, for the odd bounce-backs, the solid fraction eps (n,) that weights the body force
        (default: B). ``weight``, ``solid_velocity`` and ``fraction`` are read by the next step, so the caller must
        leave them alone until it is done; ``cells`` are copied. Handing over the same cells as last time costs one
        comparison."""
        cells = np.ascontiguousarray(cells, dtype=np.int64).ravel()
        if operator not in streaming.SOLID_OPERATORS:
            raise ValueError(f"solid operator must be one of {sorted(streaming.SOLID_OPERATORS)}, not {operator!r}")
        previous = getattr(self, "_coupled_cells", None)
        if previous is None or not np.array_equal(previous, cells):
            self._index_coupled_cells(cells)
        m = cells.size
        weight = np.ascontiguousarray(weight, dtype=np.float64)
        solid_velocity = np.ascontiguousarray(solid_velocity, dtype=np.float64)
        fraction = weight if fraction is None else np.ascontiguousarray(fraction, dtype=np.float64)
        if weight.shape != (m,) or solid_velocity.shape != (2, m) or fraction.shape != (m,):
            raise ValueError(f"{m} coupled cells need B and eps of shape ({m},) and a solid velocity of shape "
                             f"(2, {m}), not {weight.shape}, {fraction.shape} and {solid_velocity.shape}")
        exchange = self._kept("_exchange_store", 2 * m, np.float64).reshape(2, m)
        self._coupling = streaming.coupling_arrays(weight, solid_velocity, exchange, operator, self.tau, fraction)

    def _index_coupled_cells(self, cells) -> None:
        """Split new coupled cells into those of the sparse pass (slot per boundary cell) and the interior ones
        (by row, for the dense pass)."""
        ny, nx = self.shape
        m = cells.size
        store = self._kept("_coupled_index_store", 5 * m + ny + 1 + len(self._cells), np.int64)
        coupled, run_x, run_length, run_slot, run_row = (store[k * m:(k + 1) * m] for k in range(5))
        boundary_slot = store[5 * m:5 * m + len(self._cells)]
        row_start = store[5 * m + len(self._cells):]
        runs = streaming.index_coupled_cells(cells, self._static_index, nx, ny, boundary_slot, row_start, run_x,
                                             run_length, run_slot, run_row)
        if runs < 0:
            bad = int(cells[(cells < 0) | (cells >= self.solid.size)][0])
            raise ValueError(f"coupled cell {bad} lies outside the lattice: flat cells y * nx + x lie in "
                             f"[0, {self.solid.size})")
        if cells.size and len(self._solid_cells) and self.solid.ravel()[cells].any():
            raise ValueError("coupled cells must not be inside a fixed obstacle")
        on_zou_he = np.flatnonzero((boundary_slot >= 0) & (self._table[3] != 0))
        if on_zou_he.size:
            y, x = divmod(int(self._cells[on_zou_he[0]]), nx)
            raise SceneError("particles.discs", self.where(y, x),
                             "a particle covers a cell of a Zou-He side, where the boundary rule and the solid term "
                             "would both set the unknown populations; keep particles at least one cell away from "
                             "Zou-He sides")
        self._coupled_static_slot = boundary_slot
        coupled[:] = cells  # the caller may reuse its array for the next step's cells
        self._coupled_cells = coupled
        self._coupled_interior_rows = (row_start, run_x[:runs], run_length[:runs], run_slot[:runs])

    def _kept(self, name: str, size: int, dtype) -> np.ndarray:
        """The first ``size`` elements of storage ``name`` kept between steps, grown by half when too small (the
        coupled cells change by a few at each step; fresh arrays cost more in page faults than their use)."""
        store = getattr(self, name, None)
        if store is None or store.size < size:
            store = np.zeros(size + size // 2 + 16, dtype=dtype)
            setattr(self, name, store)
        return store[:size]

    def coupled_exchange(self) -> np.ndarray:
        """After ``step()``: the momentum each coupled cell gave the solid, -B sum_i Omega^S_i c_i (2, n), lattice
        units (per unit depth and time step)."""
        return self._coupling[2]


def build_fluid(context, params, operator=None) -> LatticeFluid:
    """Factory of the "lbm_bgk" fluid: reads scene.fluid and scene.domain, attaches context.boundaries.
    ``operator``: a function (tau, dtype) -> CollisionOperator; default :func:`bgk_operator`."""
    from .params import PRECISIONS

    scene = context.scene
    fluid = scene.fluid
    if params.precision not in PRECISIONS:
        raise SceneError("fluid.options.precision", params.precision, f"must be one of {PRECISIONS}")
    units = fluid.units
    nx = int(round(scene.domain.size[0] / fluid.dx))
    ny = int(round(scene.domain.size[1] / fluid.dx))
    if nx < 2 or ny < 2:
        raise SceneError("Domain.size", scene.domain.size, f"needs at least 2 x 2 cells of dx = {fluid.dx} m")
    accel = None
    if any(fluid.body_acceleration):
        scale = units.scale("acceleration")
        accel = (fluid.body_acceleration[0] / scale, fluid.body_acceleration[1] / scale)
    dtype = np.dtype(params.precision)
    solver = LatticeFluid(units=units, shape=(ny, nx), domain_size=tuple(scene.domain.size),
                      periodic=tuple(scene.domain.periodic), tau=float(fluid.relaxation_time),
                      dtype=dtype, boundaries=list(context.boundaries),
                      reference_velocity=fluid.reference_velocity, reference_length=fluid.reference_length,
                      accel=accel, operator=(operator or bgk_operator)(float(fluid.relaxation_time), dtype))
    if params.initial_fields is None:
        solver.set_equilibrium(density=fluid.density, velocity=fluid.initial_velocity)
    else:
        density, velocity = initial_fields_from_file(params.initial_fields, params.initial_fields_group, (ny, nx))
        check_mach("fluid.options.initial_fields", float(np.hypot(*velocity).max()), units)
        solver.set_equilibrium(density=density, velocity=velocity)
    return solver


def initial_fields_from_file(path, group: str, shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(density (ny, nx) [kg/m^3], velocity (2, ny, nx) [m/s]) of the last record of ``group`` in the netCDF file
    ``path``; SceneError naming fluid.options.initial_fields when it cannot serve as the start of this lattice."""
    import xarray as xr

    key = "fluid.options.initial_fields"
    names = ("density", "velocity_x", "velocity_y")
    try:
        with xr.open_dataset(path, group=group) as data:
            missing = [name for name in names if name not in data]
            if missing:
                raise SceneError(key, str(path), f"group {group!r} has no {missing}; it needs {list(names)} on "
                                                 f"(y, x), as the fields observer writes them")
            if "time" in data.dims:
                data = data.isel(time=-1)
            values = [np.asarray(data[name].values, dtype=float) for name in names]
    except (OSError, KeyError, ValueError) as error:
        raise SceneError(key, str(path), f"must be a readable netCDF file with a group {group!r} ({error})") from None
    if values[0].shape != tuple(shape):
        raise SceneError(key, str(path), f"holds fields of shape {values[0].shape} (y, x); the lattice is {shape}")
    if not all(np.isfinite(v).all() for v in values) or values[0].min() <= 0:
        raise SceneError(key, str(path), "density must be positive and all fields finite")
    return values[0], np.stack(values[1:])
