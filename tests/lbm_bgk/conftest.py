"""Helpers for the lbm_bgk tests: scenes in lattice units (dx = 1 m, dt = 1 s, rho0 = 1 kg/m^3), so that SI values
read as lattice values, plus one oracle: plain numpy D2Q9 BGK with Guo forcing and np.roll streaming."""

from __future__ import annotations

import numpy as np

from hybrid2d_core import BoundarySpec, Domain, Fluid, OutputSpec, Run, Scene
from hybrid2d_lbm_bgk import streaming
from hybrid2d_lbm_bgk.lattice import OPPOSITE, VELOCITIES, WEIGHTS, equilibrium


def lattice_scene(nx, ny, tau, *, periodic=(False, False), boundaries=(), steps=1, outputs=(), check_every=100,
                  **fluid):
    """A scene whose SI units are lattice units: dx = 1, nu = (tau - 1/2)/3 so that dt = 1, rho0 = 1."""
    return Scene(domain=Domain(size=(nx, ny), periodic=periodic), run=Run(steps=steps, check_every=check_every),
                 fluid=Fluid(density=1.0, viscosity=(tau - 0.5) / 3.0, dx=1.0, tau=tau,
                             boundaries=[BoundarySpec(kind, options) for kind, options in boundaries], **fluid),
                 outputs=[OutputSpec(kind, every=every, options=options) for kind, every, options in outputs])


def oracle_collide(f, tau, force=None):
    """BGK with Guo forcing on pre-collision populations f (9, ...): thesis Eqs. 2.13-2.15, written from the
    formulas with numpy (no shared code with the kernels)."""
    rho = f.sum(axis=0)
    c = VELOCITIES.astype(float)
    j = np.tensordot(c.T, f, axes=1)
    F = np.zeros_like(j) if force is None else force
    u = (j + 0.5 * F) / rho
    feq = equilibrium(rho, u[0], u[1])
    cu = np.tensordot(c, u, axes=1)
    cF = np.tensordot(c, F, axes=1)
    uF = (u * F).sum(axis=0)
    w = WEIGHTS.reshape((9,) + (1,) * rho.ndim)
    source = w * (3.0 * (cF - uF) + 9.0 * cu * cF)
    return f - (f - feq) / tau + (1.0 - 0.5 / tau) * source


def oracle_stream(f):
    """Periodic streaming f_i(x + c_i) = f_i(x) with np.roll on (9, ny, nx)."""
    return np.stack([np.roll(f[i], (VELOCITIES[i, 1], VELOCITIES[i, 0]), axis=(0, 1)) for i in range(9)])


def oracle_solid_term(f, g, weight, solid_velocity, operator, tau, force=None, fraction=None):
    """The partially saturated collision, written from the formulas with numpy: f* = g - B (g - f) + B Omega^S on
    pre-collision f (9, n) whose own collision gave g, with rho and u = (sum f c + F/2) / rho of f, and

        noble:          Omega^S_i = [f_opp(i) - feq_opp(i)(rho, u)] - [f_i - feq_i(rho, v)]   (Noble & Torczynski 1998)
        superposition:  Omega^S_i = feq_i(rho, v) - f_i + (1 - 1/tau) [f_i - feq_i(rho, u)]   (Owen et al. 2011);

    or the odd bounce-back: f* = g+ + (1 - B) g- + B (6 w rho c.v - f-) + 3 w c.(B - eps) F, f+- = (f +- f_opp)/2,
    and where B = 1 f* = f+ + (1 - s) 6 w rho c.v + s (feq-(u') + feq-(v)) - f- with s = 0.1 ("odd_bounce") or
    1 ("odd_bounce_reset") and
    u' = u - eps F / (2 rho) (``fraction`` eps: default B); Omega^S = f_opp - f + (the term added to -f-) for the
    exchange.
    Returns f* (9, n), the momentum the solid receives -B sum_i Omega^S_i c_i (2, n), rho (n,) and u (2, n)."""
    c = VELOCITIES.astype(float)
    rho = f.sum(axis=0)
    u = (c.T @ f + (0.0 if force is None else 0.5 * force)) / rho
    fe_u = equilibrium(rho, u[0], u[1])
    fe_v = equilibrium(rho, solid_velocity[0], solid_velocity[1])
    if operator in ("odd_bounce", "odd_bounce_reset"):
        eps = weight if fraction is None else fraction
        covered = weight >= 1.0
        u_cell = u if force is None else u - 0.5 * eps * force / rho  # the velocity of the force (1 - eps) F
        fe_u = equilibrium(rho, u_cell[0], u_cell[1])
        reflected = fe_v - fe_v[OPPOSITE]  # 6 w rho c.v: Ladd's bounce-back where B < 1
        reset = (fe_u - fe_u[OPPOSITE] + fe_v - fe_v[OPPOSITE]) / 2  # feq-(u) + feq-(v) where B = 1
        share = {"odd_bounce": 0.1, "odd_bounce_reset": 1.0}[operator]  # of a covered cell's momentum, set
        target = np.where(covered, (1 - share) * reflected + share * reset, reflected)
        omega = f[OPPOSITE] - f + target
        even = np.where(covered, f + f[OPPOSITE], g + g[OPPOSITE]) / 2
        odd = (1 - weight) * (g - g[OPPOSITE]) / 2 + weight * (target - (f - f[OPPOSITE]) / 2)
        share = 0.0 if force is None else 3 * WEIGHTS[:, None] * (c @ force) * (weight - eps)
        return even + odd + share, -weight * (c.T @ omega), rho, u
    if operator == "noble":
        omega = (f[OPPOSITE] - fe_u[OPPOSITE]) - (f - fe_v)
    else:
        omega = fe_v - f + (1.0 - 1.0 / tau) * (f - fe_u)
    return g - weight * (g - f) + weight * omega, -weight * (c.T @ omega), rho, u


def coupled_rows(cells, ny, nx):
    """The (row_start, run_x, run_length, run_slot) of coupled interior ``cells`` (no boundary cells), by the
    kernel streaming.index_coupled_cells that the solver uses (tested on its own in test_kernels)."""
    from hybrid2d_lbm_bgk import streaming

    m = cells.size
    row_start = np.empty(ny + 1, np.int64)
    run_x, run_length, run_slot = np.empty(m, np.int64), np.empty(m, np.int64), np.empty(m, np.int64)
    runs = streaming.index_coupled_cells(cells, np.full(ny * nx, -1, np.int32), nx, ny, np.empty(0, np.int64),
                                         row_start, run_x, run_length, run_slot, np.empty(m, np.int64))
    return row_start, run_x[:runs], run_length[:runs], run_slot[:runs]
