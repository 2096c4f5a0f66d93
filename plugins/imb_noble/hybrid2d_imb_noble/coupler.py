"""The "imb_noble" coupler: Noble & Torczynski's (1998) immersed moving boundary between a fluid that supports
partially saturated cells and a particle solver that accepts a hydrodynamic load.

Phase 1 (:meth:`NobleCoupler.map_particles`): for every disc, seen with its hydrodynamic radius
(CouplerParams.hydrodynamic_radius), the cells of its bounding box, the solid fraction eps of each, and the arm from the disc centre to the cell centre; cells shared by two discs are grouped so that
their summed fraction is capped at 1, and per covered cell the weight B and the solid velocity, handed to the
fluid with the cells. Phase 2: the fluid's step applies the solid term on those cells inside its collision pass
and records the momentum each cell gives the solid. Phase 3 (:meth:`NobleCoupler.exchange`): that momentum
shared among the discs of each cell and summed into a force and torque per disc in N/m and N, handed to the
particles.

Every quantity is converted with the fluid's :class:`~hybrid2d_core.units.Units`; the kernels work in lattice
units. Forces are per unit depth (N/m), torques N (N.m/m).

Solid velocity. After the first step the disc velocity used in Omega^S is the mean over the last fluid step,
(x(t) - x(t - dt)) / dt (and the same for the angle where the particle state has one), not the synchronous
velocity v(t) of the particle state. The fluid inside a disc is forced to the disc's velocity every step and
pushes back with F ~ -M_inside (v_s(t) - v_s(t - dt)) / dt. With the synchronous velocity of a leapfrog
integrator, v(t) = v(t - dt/2) + a(t) dt/2, that feedback is amplified by the extrapolation a(t) dt/2 and the
explicit coupling diverges for density ratios below 2 (amplification factor -1.25 per step measured at 1.3);
with the mean velocity it is stable for any disc heavier than the fluid it displaces (a root of modulus
M_inside / m < 1). docs/imb_noble.md gives the analysis. "odd_bounce_reset" also bounces the momentum of its
partly covered cells back about the disc's, which about doubles that feedback; it uses the mean over the last two
fluid steps, (x(t) - x(t - 2 dt)) / (2 dt), whose feedback y_n = -g (y_(n-1) + y_(n-2)) / 2 has roots of modulus
sqrt(g / 2), stable up to g = 2.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import attrs
import numpy as np
from hybrid2d_core.errors import SceneError

from . import kernels
from .params import CouplerParams

_FRACTION_CODES = {"exact": kernels.EXACT, "subcell": kernels.SUBCELL, "distance": kernels.DISTANCE}
_WEIGHT_CODES = {"noble": kernels.WEIGHT_NOBLE, "fraction": kernels.WEIGHT_FRACTION,
                 "viscous": kernels.WEIGHT_VISCOUS}


@attrs.define
class CellMap:
    """The covered cells of one step: unique flat ``cells`` (what the fluid is told), and the entries (one per
    (cell, disc) pair with eps > 0) grouped by cell: entries ``cell_start[k]:cell_start[k+1]`` cover
    ``cells[k]``. ``arm`` is cell centre minus disc centre in cells (unwrapped across periodic sides).
    ``disc_start``, when no cell is shared (else None): entry k covers cell k, and disc d's entries are
    ``disc_start[d]:disc_start[d + 1]``."""

    cells: np.ndarray
    cell_start: np.ndarray
    disc: np.ndarray
    fraction: np.ndarray
    arm: np.ndarray
    disc_start: np.ndarray | None = None

    @classmethod
    def empty(cls) -> "CellMap":
        return cls(np.zeros(0, np.int64), np.zeros(1, np.int64), np.zeros(0, np.int64), np.zeros(0),
                   np.zeros((0, 2)))


class Workspace:
    """Flat arrays kept between steps, so that a step whose sizes have not grown allocates nothing: a fresh
    multi-megabyte array costs more in page faults than the kernel that fills it."""

    def __init__(self):
        self._arrays: dict[str, np.ndarray] = {}

    def array(self, name: str, shape, dtype=np.float64) -> np.ndarray:
        """A C-contiguous array of ``shape``: a view of the first elements of buffer ``name``, grown by a quarter
        beyond the request when too small. Its content is whatever the last user left."""
        size = math.prod(shape) if isinstance(shape, tuple) else shape
        buffer = self._arrays.get(name)
        if buffer is None or buffer.size < size or buffer.dtype != dtype:
            buffer = np.empty(size + size // 4 + 16, dtype=dtype)
            self._arrays[name] = buffer
        return buffer[:size].reshape(shape)


def lattice_scratch(shape) -> tuple[np.ndarray, np.ndarray]:
    """The lattice-sized scratch of :func:`.kernels.group_by_cell`: a zeroed bit set (uint64 words) and an int64
    array of -1; the kernel leaves both as it found them."""
    cells = int(np.prod(shape))
    return np.zeros(-(-cells // 64), dtype=np.uint64), np.full(cells, -1, dtype=np.int64)


def build_cell_map(position, radius, shape, periodic, method: int, subcells: int, scratch=None,
                   workspace: Workspace | None = None) -> CellMap:
    """The cell map of discs at ``position`` (n, 2) with ``radius`` (n,), in cells, on a lattice of ``shape``
    (ny, nx) with ``periodic`` (x, y) axes. ``scratch``: reusable (seen, slot) of :func:`lattice_scratch`;
    ``workspace``: where the map's arrays live (a new one when not given; the map is a view into it, valid
    until the workspace's next map)."""
    ny, nx = shape
    px = np.ascontiguousarray(position[:, 0], dtype=np.float64)
    py = np.ascontiguousarray(position[:, 1], dtype=np.float64)
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    box, offsets = kernels.bounding_boxes(px, py, radius, nx, ny, bool(periodic[0]), bool(periodic[1]))
    space = Workspace() if workspace is None else workspace
    total = int(offsets[-1])
    disc_start = space.array("disc_start", px.size + 1, np.int64)
    box_fraction = kernels.box_fractions(px, py, radius, box, offsets, method, subcells,
                                         space.array("box_fraction", total), disc_start)
    seen, slot = lattice_scratch(shape) if scratch is None else scratch
    cells, cell_start = space.array("cells", total, np.int64), space.array("cell_start", total + 1, np.int64)
    disc, fraction, arm = space.array("disc", total, np.int64), space.array("fraction", total), \
        space.array("arm", (total, 2))
    n_cells, n_entries = kernels.group_by_cell(px, py, box, offsets, disc_start, nx, ny, box_fraction, seen, slot,
                                               space.array("rank", total, np.int64), cells, cell_start, disc,
                                               fraction, arm)
    return CellMap(cells[:n_cells], cell_start[:n_cells + 1], disc[:n_entries], fraction[:n_entries],
                   arm[:n_entries], disc_start if n_cells == n_entries else None)


@attrs.define
class NobleCoupler:
    """Noble-Torczynski coupling of ``fluid`` (capability "partially_saturated_cells") and ``particles``
    (capability "hydrodynamic_load"). ``periodic`` is the domain's (x, y) periodicity and ``domain_size`` its
    (Lx, Ly) [m]; ``buoyancy`` (n, 2) [N/m] the Archimedes force added to every disc's load (zero unless
    CouplerParams.buoyancy asks for it). ``params`` holds the solid term resolved from "auto"
    (:func:`resolve_solid_term`)."""

    fluid: Any
    particles: Any
    params: CouplerParams
    periodic: tuple[bool, bool]
    buoyancy: np.ndarray
    domain_size: tuple[float, float]
    units: Any = attrs.field(init=False)
    cell_map: CellMap = attrs.field(init=False, factory=CellMap.empty)
    force: np.ndarray = attrs.field(init=False)
    torque: np.ndarray = attrs.field(init=False)
    _disc_velocity: np.ndarray = attrs.field(init=False)
    _disc_spin: np.ndarray = attrs.field(init=False)
    _previous: tuple | None = attrs.field(init=False, default=None)  # (position, angle) at the last map
    _earlier: tuple | None = attrs.field(init=False, default=None)  # and at the one before it
    _scratch: tuple = attrs.field(init=False)
    _map_space: Workspace = attrs.field(init=False, factory=Workspace)
    all_fixed: bool = attrs.field(init=False, default=False)  # every disc is fixed: the map is built once
    _handed: bool = attrs.field(init=False, default=False)  # a map has been handed to the fluid

    def __attrs_post_init__(self):
        self.units = self.fluid.units
        n = int(self.particles.count)
        self.force = np.zeros((n, 2))
        self.torque = np.zeros(n)
        self._disc_velocity = np.zeros((n, 2))
        self._disc_spin = np.zeros(n)
        self._scratch = lattice_scratch(self.fluid.shape)
        self.all_fixed = bool(n) and bool(np.all(self.particles.state().get("fixed", False)))
        self.params = resolve_solid_term(self.params, self.all_fixed)

    def check_start(self) -> None:
        """Hand the fluid the cells the discs cover where they start, so that it refuses a placement it cannot
        couple (e.g. a disc on a Zou-He side) before the run rather than at the first step."""
        state = self.particles.state()
        position = self.units.to_lattice(np.asarray(state["position"], dtype=np.float64), "length")
        self.cell_map = self._build_map(position, self._seen_radius(state))
        self._hand_cells()

    def _seen_radius(self, state) -> np.ndarray:
        """The radius the fluid sees of each disc, in cells: the hydrodynamic radius of CouplerParams."""
        radius = self.params.hydrodynamic_radius(np.asarray(state["radius"], dtype=np.float64))
        return self.units.to_lattice(radius, "length")

    def _build_map(self, position, radius) -> CellMap:
        """:func:`build_cell_map` into the coupler's workspace (the previous map is overwritten)."""
        return build_cell_map(position, radius, self.fluid.shape, self.periodic,
                              _FRACTION_CODES[self.params.solid_fraction], self.params.subcells, self._scratch,
                              self._map_space)

    def _hand_cells(self) -> None:
        """Hand the fluid the covered cells of the map with B and the solid velocity of each (the fluid copies the
        cells: SupportsPartialSaturation)."""
        m = self.cell_map
        space = self._map_space
        cell_weight, cell_velocity = kernels.cell_coupling(
            m.cell_start, m.disc, m.fraction, m.arm, self._disc_velocity, self._disc_spin,
            float(self.fluid.relaxation_time), _WEIGHT_CODES[self.params.weighting],
            space.array("cell_weight", m.cells.size), space.array("cell_velocity", (2, m.cells.size)), m.disc_start)
        self.fluid.set_coupled_cells(m.cells, cell_weight, cell_velocity, self.params.solid_operator,
                                     self._cell_fraction())
        self._handed = True

    def _cell_fraction(self) -> np.ndarray:
        """The solid fraction of each covered cell of the map, summed over its discs and capped at 1 (a view of
        the map's fractions when no cell is shared)."""
        m = self.cell_map
        if m.disc_start is not None or m.cells.size == 0:
            return m.fraction[:m.cells.size]
        summed = self._map_space.array("cell_fraction", m.cells.size)
        np.add.reduceat(m.fraction, m.cell_start[:-1], out=summed)
        return np.minimum(summed, 1.0, out=summed)

    # ------------------------------------------------------------------------------------------- phase 1
    def map_particles(self) -> None:
        """Map the discs to the cells they cover; hand the fluid the cells, B and the solid velocity per cell.
        When every disc is fixed, the first map handed to the fluid (by :meth:`check_start` or the first call)
        holds for the whole run (v_s = 0), and nothing is redone."""
        if self.all_fixed and self._handed:
            return
        state = self.particles.state()
        units = self.units
        position_si = np.array(state["position"], dtype=np.float64)
        velocity, spin = self._solid_velocity(state, position_si)
        position = units.to_lattice(position_si, "length")
        radius = self._seen_radius(state)
        self._disc_velocity = np.ascontiguousarray(units.to_lattice(velocity, "velocity"))
        self._disc_spin = np.ascontiguousarray(units.to_lattice(spin, "angular_velocity"))
        self.cell_map = self._build_map(position, radius)
        self._hand_cells()

    def _solid_velocity(self, state, position) -> tuple[np.ndarray, np.ndarray]:
        """Velocity [m/s] and spin [rad/s] of each disc over the last fluid step (module docstring), or over the
        last two with "odd_bounce_reset": the displacement since that map (minimum image on periodic axes) and the
        change of angle divided by the time between; over the one step there is at the second map of
        "odd_bounce_reset"; at the first, and for the spin of a particle state without "angle", the state's own
        values."""
        angle = np.array(state["angle"], dtype=np.float64) if "angle" in state else None
        if self.params.solid_operator == "odd_bounce_reset" and self._earlier is not None:
            steps, earlier = 2, self._earlier
        else:
            steps, earlier = 1, self._previous
        self._earlier, self._previous = self._previous, (position, angle)
        if earlier is None:
            return np.asarray(state["velocity"], dtype=np.float64), np.asarray(state["spin"], dtype=np.float64)
        dt = float(self.fluid.dt) * steps
        displacement = position - earlier[0]
        for axis in range(2):
            if self.periodic[axis]:
                length = self.domain_size[axis]
                displacement[:, axis] -= length * np.round(displacement[:, axis] / length)
        spin = (angle - earlier[1]) / dt if angle is not None else np.asarray(state["spin"], dtype=np.float64)
        return displacement / dt, spin

    # ------------------------------------------------------------------------------------------- phase 3
    def exchange(self) -> None:
        """Hand the particles the force [N/m] and torque [N] of the momentum the covered cells gave the solid in
        the fluid's step."""
        m = self.cell_map
        force, torque = kernels.load_per_disc(m.cell_start, m.disc, m.fraction, m.arm,
                                              np.ascontiguousarray(self.fluid.coupled_exchange(), dtype=np.float64),
                                              self.force.shape[0], m.disc_start)
        self.force = self.units.to_si(force, "force_per_depth") + self.buoyancy
        self.torque = self.units.to_si(torque, "torque_per_depth")
        self.particles.set_hydrodynamic_load(self.force, self.torque)

    def hydrodynamic_load(self) -> tuple[np.ndarray, np.ndarray]:
        """(force (n, 2) [N/m], torque (n,) [N]) on each disc from the last fluid step, as handed to the particles
        (the Archimedes term included when ``buoyancy`` adds it); zero before the first step (Coupler protocol)."""
        return self.force, self.torque

    # ------------------------------------------------------------------------------------------- observers
    def solid_fraction(self) -> np.ndarray:
        """The summed solid fraction per cell, capped at 1, as a (ny, nx) field of the last map."""
        ny, nx = self.fluid.shape
        m = self.cell_map
        field = np.bincount(np.repeat(m.cells, np.diff(m.cell_start)), weights=m.fraction, minlength=nx * ny)
        return np.minimum(field, 1.0).reshape(ny, nx)


def _requires(context, kind: str, name: str, capability: str) -> None:
    record = context.registry.get(kind, name)
    if capability not in record.capabilities:
        raise SceneError(f"{'fluid.solver' if kind == 'fluid' else 'particles.solver'}", name,
                         f"the imb_noble coupler needs a {kind} solver with capability {capability!r}; "
                         f"{name!r} declares {sorted(record.capabilities)}")


#: The (solid_operator, weighting) with which a disc's drag does not move with tau in a TRT fluid, or in an MRT
#: fluid whose energy rates follow tau (measured on square arrays of fixed cylinders and on a settling disc,
#: docs/imb_noble.md); BGK moves it whatever the solid term (its magic parameter is (tau - 1/2)^2).
TAU_INDEPENDENT_SOLID_TERMS = (("odd_bounce", "viscous"), ("odd_bounce_reset", "viscous"))


def resolve_solid_term(params: CouplerParams, all_fixed: bool) -> CouplerParams:
    """``params`` with "auto" operator and weighting resolved: the odd bounce-back and the viscous weighting when
    every disc is fixed, else Noble & Torczynski's operator and weighting; the viscous weighting with either odd
    bounce-back. "odd_bounce" reflects most of the momentum of the fluid inside a disc about the disc's, which
    feeds a moving disc's motion back on itself (docs/imb_noble.md): it is refused for scenes with moving discs,
    for which "odd_bounce_reset" is the odd bounce-back to use."""
    operator = params.solid_operator
    if operator == "auto":
        operator = "odd_bounce" if all_fixed else "noble"
    if operator == "odd_bounce" and not all_fixed:
        raise SceneError("coupling.options.solid_operator", operator,
                         "the odd bounce-back is for fixed discs only: it reflects most of the momentum of the "
                         "fluid inside a disc about the disc's, which feeds a moving disc's motion back on itself "
                         "(docs/imb_noble.md); use 'odd_bounce_reset' (its variant for moving discs, whose drag "
                         "does not move with tau) or 'noble' (the default for moving discs)")
    weighting = params.weighting
    if weighting == "auto":
        weighting = "viscous" if operator.startswith("odd_bounce") else "noble"
    return attrs.evolve(params, solid_operator=operator, weighting=weighting)


def mrt_rates_follow_tau(fluid) -> bool:
    """Whether the "lbm_mrt" ``fluid`` (the scene's section) relaxes its energy moments at the shear rate 1/tau
    (options s_e = s_eps = 1/tau) and its heat fluxes from the magic parameter (no s_q): an MRT that then has
    TRT's two rates, whose steady states depend on tau only through Lambda."""
    options, rate = fluid.options, 1.0 / float(fluid.relaxation_time)
    return "s_q" not in options and all(
        math.isclose(float(options.get(name, math.nan)), rate, rel_tol=1e-9) for name in ("s_e", "s_eps"))


def warn_if_tau_dependent(fluid, params: CouplerParams) -> None:
    """Warn when the drag on the fixed discs of a scene whose fluid section is ``fluid`` is known to move with the
    relaxation time, and say what to choose instead."""
    term = (params.solid_operator, params.weighting)
    if term not in TAU_INDEPENDENT_SOLID_TERMS:
        what = f"solid_operator = {term[0]!r} with weighting = {term[1]!r}"
    elif fluid.solver == "lbm_trt" or (fluid.solver == "lbm_mrt" and mrt_rates_follow_tau(fluid)):
        return
    elif fluid.solver == "lbm_mrt":
        rate = 1.0 / float(fluid.relaxation_time)
        warnings.warn(f"imb_noble: with fluid.solver = 'lbm_mrt' the drag on a fixed disc moves with tau (by 0.9 % "
                      f"over tau = 0.55-1.0 for a dense square array of cylinders, docs/imb_noble.md): its energy "
                      f"rates s_e and s_eps do not follow tau (nor s_q when given). For a drag independent of tau give "
                      f"fluid.options s_e = s_eps = 1/tau = {rate:.6g} and no s_q, or use fluid.solver = 'lbm_trt'",
                      stacklevel=3)
        return
    else:
        what = f"fluid.solver = {fluid.solver!r}"
    warnings.warn(f"imb_noble: with {what} the drag on a fixed disc moves with tau (by 11-22 % over tau = 0.55-1.0 "
                  f"for a dense square array of cylinders, docs/imb_noble.md); for a drag independent of tau use "
                  f"fluid.solver = 'lbm_trt' with the coupler's default solid term for fixed discs "
                  f"(solid_operator = 'odd_bounce', weighting = 'viscous')", stacklevel=3)


def build_coupler(context, params: CouplerParams | None) -> NobleCoupler:
    """Factory of the "imb_noble" coupler (checks capabilities, sizes and the buoyancy choice)."""
    params = params if params is not None else CouplerParams()
    scene = context.scene
    _requires(context, "fluid", scene.fluid.solver, "partially_saturated_cells")
    _requires(context, "particles", scene.particles.solver, "hydrodynamic_load")
    fluid, particles = context.fluid, context.particles
    discs = scene.particles.discs
    radius = np.array([d.radius for d in discs], dtype=float)
    for axis in range(2):
        if scene.domain.periodic[axis] and radius.size and 2 * radius.max() + 2 * scene.fluid.dx >= \
                scene.domain.size[axis]:
            i = int(np.argmax(radius))
            raise SceneError(f"particles.discs[{i}].radius", float(radius[i]),
                             f"a disc on a periodic axis must be narrower than the domain minus two cells "
                             f"({scene.domain.size[axis]} m along {'xy'[axis]})")
    seen = params.hydrodynamic_radius(radius)
    if radius.size and not seen.min() > 0.0:
        i = int(np.argmin(seen))
        raise SceneError("coupling.options.hydrodynamic_reduction", params.hydrodynamic_reduction,
                         f"leaves disc {i} (radius {radius[i]:.6g} m) a hydrodynamic radius of {seen[i]:.6g} m; "
                         f"r_h = hydrodynamic_ratio r - hydrodynamic_reduction must be > 0 for every disc")
    if scene.particles.local_damping > 0:
        warnings.warn(f"particles.local_damping = {scene.particles.local_damping} also damps the hydrodynamic "
                      f"force in a coupled scene: a disc carried by the flow then lags it (thesis section 4.6). "
                      f"Use 0 unless that is what you want.", stacklevel=2)
    gravity = np.asarray(scene.particles.gravity, dtype=float)
    fluid_forced = any(scene.fluid.body_acceleration)
    explicit = params.buoyancy == "explicit" or (params.buoyancy == "auto" and not fluid_forced)
    area = math.pi * radius**2
    buoyancy = -scene.fluid.density * area[:, None] * gravity[None, :] if explicit else np.zeros((radius.size, 2))
    coupler = NobleCoupler(fluid, particles, params, tuple(scene.domain.periodic), buoyancy,
                           tuple(scene.domain.size))
    if coupler.all_fixed:
        warn_if_tau_dependent(scene.fluid, coupler.params)
    coupler.check_start()
    return coupler
