"""Small numpy stand-ins for a fluid and a particle solver, to test the coupler on its own.

``PeriodicBGK`` is a periodic D2Q9 BGK fluid (streaming by np.roll, Guo forcing, optional bounce-back nodes)
that implements the
``SupportsPartialSaturation`` contract of hybrid2d_core.protocols; ``FreeDiscs`` integrates discs with the
hydrodynamic load only (explicit Euler on velocity, then position). Neither is a product component: they exist
so the coupler's tests do not depend on the lbm_bgk and dem_linear plugins.
"""

import attrs
import numpy as np
from hybrid2d_core.units import Units

C = np.array([[0, 0], [1, 0], [0, 1], [-1, 0], [0, -1], [1, 1], [-1, 1], [-1, -1], [1, -1]])
W = np.array([4 / 9] + [1 / 9] * 4 + [1 / 36] * 4)
OPP = np.array([0, 3, 4, 1, 2, 7, 8, 5, 6])


def equilibrium(rho, u):
    """feq (9, ...) of density rho (...) and velocity u (2, ...)."""
    cu = np.tensordot(C, u, axes=(1, 0))
    wshape = (9,) + (1,) * rho.ndim
    return W.reshape(wshape) * rho * (1 + 3 * cu + 4.5 * cu**2 - 1.5 * (u**2).sum(axis=0))


@attrs.define
class PeriodicBGK:
    shape: tuple
    tau: float
    units: Units
    velocity: tuple = (0.0, 0.0)
    acceleration: tuple = (0.0, 0.0)  # lattice units
    wall: np.ndarray = None  # (ny, nx) bool: fullway bounce-back nodes (the wall sits halfway to the fluid)
    f: np.ndarray = None
    cells: np.ndarray = None
    weight: np.ndarray = None
    solid_velocity: np.ndarray = None
    solid_operator: str = "noble"
    fraction: np.ndarray = None
    exchange: np.ndarray = None

    def __attrs_post_init__(self):
        ny, nx = self.shape
        u = np.zeros((2, ny, nx)) + np.asarray(self.velocity, float)[:, None, None]
        self.f = equilibrium(np.ones((ny, nx)), u)
        self.cells = np.zeros(0, np.int64)

    @property
    def relaxation_time(self):
        return self.tau

    @property
    def dt(self):
        return self.units.dt

    def set_coupled_cells(self, cells, weight, solid_velocity, operator, fraction=None):
        self.cells = np.asarray(cells)
        self.weight, self.solid_velocity, self.solid_operator = np.asarray(weight), np.asarray(solid_velocity), operator
        self.fraction = self.weight if fraction is None else np.asarray(fraction)

    def step(self):
        f = np.stack([np.roll(self.f[i], shift=(C[i, 1], C[i, 0]), axis=(0, 1)) for i in range(9)])
        force = np.asarray(self.acceleration, float)
        rho = f.sum(axis=0)
        u = (np.tensordot(C.T, f, axes=(1, 0)) + 0.5 * force[:, None, None] * rho) / rho
        source = np.stack([W[i] * (3 * (C[i][:, None, None] - u) + 9 * (C[i] @ u.reshape(2, -1)).reshape(
            u.shape[1:]) * C[i][:, None, None]) for i in range(9)])
        source = (source * (force[:, None, None] * rho)[None]).sum(axis=1)
        post = f - (f - equilibrium(rho, u)) / self.tau + (1 - 0.5 / self.tau) * source
        if self.wall is not None:
            post[:, self.wall] = f[OPP][:, self.wall]
        if self.cells is not None and self.cells.size:
            self._partially_saturated(f.reshape(9, -1)[:, self.cells], post.reshape(9, -1),
                                      rho.reshape(-1)[self.cells], u.reshape(2, -1)[:, self.cells], force)
        self.f = post

    def _partially_saturated(self, f, post, rho, u, acceleration):
        """f* = g - B (g - f) + B Omega^S on the coupled cells (Noble & Torczynski 1998; Owen et al. 2011 for the
        superposition operator), or the odd bounce-back f* = g+ + (1 - B) g- + B (6 w rho c.v - f-) with the body
        force moved from (1 - B) F to (1 - eps) F (where B = 1 a share s of the momentum set to the solid's, not
        reflected: a tenth for "odd_bounce", all of it for "odd_bounce_reset"), and the momentum the solid receives, -B sum_i Omega^S_i c_i."""
        b, v = self.weight, self.solid_velocity
        fe_u, fe_v = equilibrium(rho, u), equilibrium(rho, v)
        if self.solid_operator in ("odd_bounce", "odd_bounce_reset"):
            g = post[:, self.cells]
            force = acceleration[:, None] * rho
            covered = b >= 1
            fe_u = equilibrium(rho, u - 0.5 * self.fraction * force / rho)  # the velocity of (1 - eps) F
            reset = {"odd_bounce": 0.1, "odd_bounce_reset": 1.0}[self.solid_operator]  # of the momentum, set
            target = np.where(covered, (1 - reset) * (fe_v - fe_v[OPP]) + reset * (fe_u - fe_u[OPP] + fe_v - fe_v[OPP])
                              / 2, fe_v - fe_v[OPP])
            omega = f[OPP] - f + target
            even = np.where(covered, f + f[OPP], g + g[OPP]) / 2
            odd = (1 - b) * (g - g[OPP]) / 2 + b * (target - (f - f[OPP]) / 2)
            moved = 3 * W[:, None] * (C @ force) * (b - self.fraction)
            post[:, self.cells] = even + odd + moved
            self.exchange = -b * (C.T @ omega)
            return
        if self.solid_operator == "noble":
            omega = (f[OPP] - fe_u[OPP]) - (f - fe_v)
        else:
            omega = fe_v - f + (1 - 1 / self.tau) * (f - fe_u)
        g = post[:, self.cells]
        post[:, self.cells] = g - b * (g - f) + b * omega
        self.exchange = -b * (C.T @ omega)

    def coupled_exchange(self):
        return self.exchange

    def momentum(self):
        """Total momentum of the populations (lattice units)."""
        return np.tensordot(C.T, self.f, axes=(1, 0)).sum(axis=(1, 2))


@attrs.define
class FreeDiscs:
    position: np.ndarray  # SI
    radius: np.ndarray
    mass: np.ndarray  # kg/m
    velocity: np.ndarray = None
    spin: np.ndarray = None
    inertia: np.ndarray = None
    fixed: np.ndarray = None
    force: np.ndarray = None
    torque: np.ndarray = None
    dt: float = 1.0

    def __attrs_post_init__(self):
        n = len(self.radius)
        self.velocity = np.zeros((n, 2)) if self.velocity is None else np.asarray(self.velocity, float)
        self.spin = np.zeros(n) if self.spin is None else np.asarray(self.spin, float)
        self.inertia = 0.5 * self.mass * self.radius**2 if self.inertia is None else self.inertia
        self.fixed = np.zeros(n, bool) if self.fixed is None else self.fixed
        self.force, self.torque = np.zeros((n, 2)), np.zeros(n)

    @property
    def count(self):
        return len(self.radius)

    def set_hydrodynamic_load(self, force, torque):
        self.force, self.torque = np.array(force), np.array(torque)

    def step(self, dt):
        free = ~self.fixed
        self.velocity[free] += dt * self.force[free] / self.mass[free, None]
        self.spin[free] += dt * self.torque[free] / self.inertia[free]
        self.position[free] += dt * self.velocity[free]

    def state(self):
        return {"position": self.position, "velocity": self.velocity, "spin": self.spin, "radius": self.radius,
                "fixed": self.fixed}
