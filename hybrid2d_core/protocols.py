"""The component protocols. The core knows these, never their implementations.

One step of a run, as the scheduler (:mod:`hybrid2d_core.scheduler`) drives it::

    1. coupler.map_particles()            solid fraction / weights of the cells under each particle,
                                          handed to the fluid (fluid.set_coupled_cells)
    2. fluid.step()                       collide (with the coupler's solid term on the covered cells) and
                                          stream; the fluid's boundaries are applied inside
    3. coupler.exchange()                 hydrodynamic load from the momentum the covered cells gave the solid
                                          -> particles.set_hydrodynamic_load(force, torque)
    4. particles.step(dt_particles)       n_sub times, with the hydrodynamic load held fixed
    5. observers whose interval has come: observer.record(time, step)

A scene without particles skips 1, 3 and 4; a scene without fluid runs only 4, with its own time step.

Units: the scheduler and the observers speak SI (per unit depth, docs/units.md). Solvers may work in any
internal units; a fluid solver exposes its :class:`~hybrid2d_core.units.Units`.

Capabilities are strings in a component's registration record. The ones the core and the shipped plugins use:

``"partially_saturated_cells"``
    a fluid solver that implements :class:`SupportsPartialSaturation`, so a coupler can add the
    Noble-Torczynski solid collision term on the cells it covers.
``"hydrodynamic_load"``
    a particle solver that accepts :meth:`ParticleSolver.set_hydrodynamic_load`.
``"lattice_fluid"``
    a fluid built on the D2Q9 lattice plugin's public API: it applies that plugin's boundaries (side rules,
    obstacles) and offers ``lattice_moments`` and ``obstacle_forces`` to its observers, which require it.
``"initial_overlaps"``
    a particle solver that starts from discs that overlap each other or a wall (a settled bed) and refuses, with a
    SceneError naming the pair, the overlaps it cannot start from. For a solver without it the scheduler refuses
    any overlap above 1e-6 of the radius (:func:`hybrid2d_core.scene.refuse_initial_overlaps`).

A component's record may list capabilities it ``requires`` (:class:`hybrid2d_core.registry.ComponentRecord`): a
boundary the capabilities its fluid must offer to apply it, an observer or a coupler those that one of the scene's
solvers must offer. A scene that breaks this is refused when it is built, with the names of both components.
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np


#: What :meth:`FluidSolver.fields` returns (every fluid: all but "vorticity", which a fluid may add), as
#: name -> (units, long_name). A fluid that returns other fields describes them in its ``field_attributes``.
FLUID_FIELDS = {
    "density": ("kg m-3", "fluid density"),
    "pressure": ("Pa", "pressure relative to rho0, p - p0 = cs^2 (rho - rho0)"),
    "velocity_x": ("m s-1", "fluid velocity, x component"),
    "velocity_y": ("m s-1", "fluid velocity, y component"),
    "vorticity": ("s-1", "vorticity dv/dx - du/dy"),
    "solid": ("1", "fixed solid obstacle mask (1 = solid)"),
}
OPTIONAL_FLUID_FIELDS = ("vorticity",)

#: What :meth:`ParticleSolver.state` returns: name -> (shape of one particle's value, units).
PARTICLE_STATE = {
    "position": ((2,), "m"), "velocity": ((2,), "m s-1"), "spin": ((), "rad s-1"), "radius": ((), "m"),
    "force": ((2,), "N m-1"), "torque": ((), "N"), "fixed": ((), "1"),
}


def field_attributes(fluid) -> dict[str, tuple[str, str]]:
    """(units, long_name) of each field the fluid can return: :data:`FLUID_FIELDS` and the fluid's own
    ``field_attributes`` (a mapping of the same form, optional)."""
    return {**FLUID_FIELDS, **dict(getattr(fluid, "field_attributes", {}))}


@runtime_checkable
class Problem(Protocol):
    """What a solver reports when its state went bad (see :meth:`FluidSolver.check_state`)."""

    what: str  # "NaN in the populations", "Mach 0.41 > 0.3", ...
    where: str  # "cell (x=12, y=40) at x = 0.0125 m, y = 0.0405 m", "disc 17", ...


@runtime_checkable
class FluidSolver(Protocol):
    """A fluid on a lattice.

    Owns: the populations (or whatever its state is), the macroscopic fields, its boundaries.
    Reads: the scene's ``fluid`` section and its ``options`` (its parameter class), its :class:`Boundary` list.
    Writes: only its own state; couplers change it through :class:`SupportsPartialSaturation`.
    Called: ``step()`` once per fluid time step (phase 2); ``check_state()`` every ``run.check_every`` steps and
    before every output; ``fields()`` by observers.
    """

    units: Any  # hybrid2d_core.units.Units
    shape: tuple[int, int]  # (ny, nx) cells
    dt: float  # time step [s]

    def step(self) -> None:
        """Advance one time step."""

    def check_state(self) -> Problem | None:
        """None if the state is finite and below the Mach limit, else where and what went wrong."""

    def fields(self) -> Mapping[str, np.ndarray]:
        """Macroscopic fields in SI as (ny, nx) arrays: at least "density" [kg/m^3], "pressure" [Pa]
        (p - p0 = cs^2 (rho - rho0)), "velocity_x", "velocity_y" [m/s] and "solid" (0/1 mask of fixed solids,
        an integer array), floats for the others; units as :data:`FLUID_FIELDS` (and the fluid's own
        ``field_attributes`` for any other field it returns)."""


@runtime_checkable
class SupportsPartialSaturation(Protocol):
    """Contract between a fluid solver and a partially-saturated-cells coupler (capability
    ``"partially_saturated_cells"``). Lattice units throughout; ``cells`` are flat indices ``y * nx + x``.

    Order within one step: the coupler hands the fluid the covered cells with B and the solid velocity of each
    (``set_coupled_cells``, phase 1); the fluid's ``step()`` collides those cells as partially saturated cells
    (Noble & Torczynski 1998), inside its own collision pass,

        f*_i = f_i + (1 - B) Omega^F_i + B Omega^S_i,

    with Omega^F its own collision (forcing included) and Omega^S the solid operator it was asked for, and keeps
    per cell the momentum the solid received; the coupler reads it with ``coupled_exchange`` (phase 3) and turns
    it into force and torque per particle.
    """

    relaxation_time: float  # tau of the fluid (for the weighting B(eps, tau) of Eq. 2.40)

    def set_coupled_cells(self, cells: np.ndarray, weight: np.ndarray, solid_velocity: np.ndarray,
                          operator: str, fraction: np.ndarray | None = None) -> None:
        """The covered cells of the next step (any order, unique; the fluid keeps its own copy, so the coupler
        may reuse that array), B per cell (n,) in [0, 1], the solid velocity per cell (2, n), and the solid
        operator: "noble" (Omega^S_i = [f_opp(i) - feq_opp(i)(rho, u)] - [f_i - feq_i(rho, v_s)], Noble &
        Torczynski 1998), "superposition" (feq_i(rho, v_s) - f_i + (1 - 1/tau) [f_i - feq_i(rho, u)], Owen et
        al. 2011), "odd_bounce" (f*_i = g+_i + (1 - B) g-_i + B (6 w_i rho c_i.v_s - f-_i), the even and odd
        parts f+-_i = (f_i +- f_opp(i))/2; where B = 1, g+ replaced by f+ and a share s = 0.1 of the momentum set
        to rho v_s instead of reflected; the cell's body force weighted by 1 - eps, ``fraction`` eps (n,), default
        B) or "odd_bounce_reset" (the same with s = 1, for moving discs); f, rho and u those of the fluid's
        collision (u half-force corrected). ``weight``, ``solid_velocity`` and ``fraction`` are read during the next step: the coupler
        leaves them alone until then."""

    def coupled_exchange(self) -> np.ndarray:
        """After ``step()``: per coupled cell the momentum the solid received, -B sum_i Omega^S_i c_i, shape
        (2, n) in the order of ``cells``."""


@runtime_checkable
class ParticleSolver(Protocol):
    """Rigid particles (discs) and their contacts.

    Owns: positions, velocities, spins, contact list and contact history, energies.
    Reads: the scene's ``particles`` section; a hydrodynamic load set by a coupler.
    Writes: only its own state.
    Called: ``step(dt)`` n_sub times per fluid step (phase 4), or once per step in a particle-only scene;
    ``check_state()`` with the same cadence as the fluid's; ``state()`` by observers and couplers.
    """

    dt: float  # the stable time step this solver chose or accepted [s]
    count: int  # number of particles

    def step(self, dt: float) -> None:
        """Advance the particles by ``dt`` seconds (dt <= self.dt)."""

    def set_hydrodynamic_load(self, force: np.ndarray, torque: np.ndarray) -> None:
        """Force (n, 2) [N/m] and torque (n,) [N] on each particle from the fluid, held until the next call."""

    def check_state(self) -> Problem | None:
        """None if the state is finite, else which particle went bad."""

    def state(self) -> Mapping[str, np.ndarray]:
        """SI arrays: "position" (n, 2) [m], "velocity" (n, 2) [m/s], "spin" (n,) [rad/s], "radius" (n,) [m],
        "force" (n, 2) [N/m], "torque" (n,) [N], "fixed" (n,) bool."""


@runtime_checkable
class Coupler(Protocol):
    """Exchanges momentum between a fluid and particles.

    Owns: the map from particles to the cells they cover, the hydrodynamic force and torque per particle.
    Reads: particle state (positions, velocities, radii); fluid populations through the fluid's capability.
    Writes: the covered cells, their weights and solid velocities (the fluid applies the solid term); the
    particles' hydrodynamic load.
    Called: ``map_particles()`` before the fluid step (phase 1) and ``exchange()`` after it (phase 3).
    """

    def map_particles(self) -> None:
        """Work out which cells each particle covers, and how much."""

    def exchange(self) -> None:
        """Hand the hydrodynamic load of the last fluid step to the particles."""

    def hydrodynamic_load(self) -> tuple[np.ndarray, np.ndarray]:
        """The load of the last ``exchange()``: force (n, 2) [N/m] and torque (n,) [N] per particle (zero before
        the first step). Read between steps (:meth:`Simulation.hydrodynamic_load
        <hybrid2d_core.scheduler.Simulation.hydrodynamic_load>`); the caller must not change the arrays."""


@runtime_checkable
class Boundary(Protocol):
    """A boundary condition owned by one solver (a fluid's wall, inlet, outlet or obstacle).

    Owns: its parameters and the index arrays of the cells or links it acts on.
    Reads/writes: the owning solver's state, through that solver's own interface.
    Called: never by the scheduler. The registry builds it from a ``[[fluid.boundaries]]`` table; the solver
    calls ``attach(solver)`` once when it is built (where the boundary checks itself against the solver, e.g.
    that a side exists or that a prescribed velocity is below the Mach limit) and then applies it inside its
    step, at the point its documentation gives.
    """

    kind: str

    def attach(self, solver: Any) -> None:
        """Check this boundary against its solver and precompute what it needs."""


@runtime_checkable
class Observer(Protocol):
    """Reads state at its interval and returns it as data; never changes the state.

    Owns: its options (what to record, where).
    Reads: the components it was built with (fluid, particles, coupler).
    Called: ``template()`` once when the output is opened; ``record(time, step)`` whenever its interval comes
    (phase 5), after ``check_state`` confirmed the state is sound.
    """

    name: str  # the netCDF group this observer writes

    def template(self) -> Any:
        """An ``xarray.Dataset`` without the "time" dimension: the variables one record holds, with their
        dims, coordinates (SI, with ``units``) and ``units`` / ``long_name`` attributes. Values are ignored."""

    def record(self, time: float, step: int) -> Mapping[str, np.ndarray]:
        """One record: an array for each variable of the template, with the template's shape."""


@runtime_checkable
class Checkpointable(Protocol):
    """A component that saves and restores its own state for a bit-exact restart (optional).

    Without it, :mod:`hybrid2d_core.checkpoint` walks the component's attrs fields (arrays, numbers, strings,
    dicts, lists and tuples of them, nested mutable attrs objects); implement this when a component holds state
    that walk cannot see or cannot rebuild. Called between two complete steps, never inside one.
    """

    def checkpoint_state(self) -> Mapping[str, np.ndarray]:
        """Everything needed to continue bit for bit: name -> array (0-d arrays for scalars)."""

    def restore_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Put back what :meth:`checkpoint_state` returned (on a component freshly built from the same scene)."""
