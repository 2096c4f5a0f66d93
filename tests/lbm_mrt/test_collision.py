"""The TRT and MRT collision functions against their numpy oracles, BGK as their special case, conservation, the
Smagorinsky tau_eff against its closed form, float32 populations (small sizes: also run with NUMBA_DISABLE_JIT=1)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid2d_lbm_bgk.lattice import VELOCITIES
from hybrid2d_lbm_mrt import kernels
from hybrid2d_lbm_mrt.operators import mrt_rates, odd_rate, trt_rates
from tests.lbm_bgk.conftest import oracle_collide

from .conftest import (collide_cells, oracle_mrt, oracle_smagorinsky_tau, oracle_trt, random_state,
                       velocity_and_force)

pytestmark = pytest.mark.kernel

CELLS = 12
# Populations are O(0.1-0.5): a handful of float64 operations on them leaves errors of a few 1e-17; 1e-15 allows
# for the different order of the operations in kernel and oracle.
ROUND_OFF = 1e-15


def sample(seed, forced):
    rng = np.random.default_rng(seed)
    f = random_state(rng, CELLS)
    return f, (rng.normal(scale=1e-3, size=(2, CELLS)) if forced else None)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("tau, magic", [(0.52, 3 / 16), (0.8, 1 / 4), (1.7, 1 / 12)])
def test_trt_matches_numpy(tau, magic, forced):
    f, force = sample(1, forced)
    post, rho, u = collide_cells(kernels.collide_trt, f, trt_rates(tau, magic), force)
    np.testing.assert_allclose(post, oracle_trt(f, 1 / tau, odd_rate(tau, magic), force), rtol=0, atol=ROUND_OFF)
    rho_oracle, u_oracle, _ = velocity_and_force(f, force)
    np.testing.assert_allclose(rho, rho_oracle, rtol=1e-15)
    np.testing.assert_allclose(u, u_oracle, rtol=0, atol=1e-16)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("tau", [0.51, 0.6, 1.0, 1.9])
def test_trt_is_bgk_when_omega_minus_equals_omega_plus(tau, forced):
    """Lambda = (tau - 1/2)^2 gives omega_minus = omega_plus = 1/tau: TRT is then BGK (Ginzburg et al. 2010)."""
    f, force = sample(2, forced)
    rates = trt_rates(tau, magic=(tau - 0.5) ** 2)
    assert rates.omega_minus == pytest.approx(rates.omega_plus, rel=1e-15)
    post, _, _ = collide_cells(kernels.collide_trt, f, rates, force)
    np.testing.assert_allclose(post, oracle_collide(f, tau, force), rtol=0, atol=ROUND_OFF)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("tau, s_q", [(0.52, None), (0.8, 1.9), (1.7, None)])
def test_mrt_matches_numpy(tau, s_q, forced):
    """Lallemand & Luo's rates (s_e = 1.64, s_eps = 1.54) and s_q given or from Lambda = 3/16."""
    f, force = sample(3, forced)
    rates = mrt_rates(tau, s_q=s_q)
    post, rho, u = collide_cells(kernels.collide_mrt, f, rates, force)
    expected = oracle_mrt(f, 1 / tau, 1.64, 1.54, odd_rate(tau, 3 / 16) if s_q is None else s_q, force)
    np.testing.assert_allclose(post, expected, rtol=0, atol=ROUND_OFF)
    rho_oracle, u_oracle, _ = velocity_and_force(f, force)
    np.testing.assert_allclose(u, u_oracle, rtol=0, atol=1e-16)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("tau", [0.51, 0.6, 1.0, 1.9])
def test_mrt_is_bgk_when_every_rate_is_one_over_tau(tau, forced):
    f, force = sample(4, forced)
    post, _, _ = collide_cells(kernels.collide_mrt, f, mrt_rates(tau, 1 / tau, 1 / tau, 1 / tau), force)
    np.testing.assert_allclose(post, oracle_collide(f, tau, force), rtol=0, atol=ROUND_OFF)


OPERATORS = {
    "trt": lambda tau, c_s: trt_rates(tau, 3 / 16, c_s),
    "mrt": lambda tau, c_s: mrt_rates(tau, smagorinsky=c_s),
}
COLLIDE = {kernels.TRTRates: kernels.collide_trt, kernels.TRTSmagorinskyRates: kernels.collide_trt_smagorinsky,
           kernels.MRTRates: kernels.collide_mrt, kernels.MRTSmagorinskyRates: kernels.collide_mrt_smagorinsky}


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), tau=st.floats(0.501, 2.0), operator=st.sampled_from(sorted(OPERATORS)),
       c_s=st.sampled_from([0.0, 0.1, 0.3]), ax=st.floats(-1e-3, 1e-3), ay=st.floats(-1e-3, 1e-3),
       forced=st.booleans())
def test_collision_conserves_mass_and_gives_momentum_f(seed, tau, operator, c_s, ax, ay, forced):
    """Mass is conserved and the momentum changes by exactly F = rho a + F_cell (Guo et al. 2002), whatever the
    rates, for TRT and MRT with and without the subgrid model."""
    rng = np.random.default_rng(seed)
    f = random_state(rng, 1, noise=0.2)[:, 0]
    cell_force = 1e-3 * rng.normal(size=2)
    rates = OPERATORS[operator](tau, c_s)
    g, rho, _, _ = COLLIDE[type(rates)](*f, rates, (ax, ay, *cell_force) if forced else None)
    g = np.array(g)
    assert g.sum() == pytest.approx(f.sum(), rel=1e-14, abs=0)
    force = rho * np.array([ax, ay]) + cell_force if forced else np.zeros(2)
    np.testing.assert_allclose(VELOCITIES.T @ g, VELOCITIES.T @ f + force, rtol=0, atol=2e-15)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("constant", [0.1, 0.17, 0.5])
def test_smagorinsky_tau_against_its_closed_form_and_definition(constant, forced):
    """The kernel's tau_eff equals the numpy closed form, and the closed form solves its definition
    tau_eff = tau0 + 3 (C_s dx)^2 |S|, |S| = sqrt(2 S:S), S = -Pi / (2 rho cs^2 tau_eff) (Hou et al. 1996)."""
    f, force = sample(5, forced)
    tau0 = 0.51
    rates = trt_rates(tau0, smagorinsky=constant)
    expected, flux, rho = oracle_smagorinsky_tau(f, tau0, constant, force)
    rho_k, u, F = velocity_and_force(f, force)
    got = [kernels.smagorinsky_tau(*f[:, k], rho_k[k], u[0, k], u[1, k], F[0, k], F[1, k], rates.tau0,
                                     rates.smagorinsky) for k in range(CELLS)]
    np.testing.assert_allclose(got, expected, rtol=1e-14)
    strain = -flux / (2 * rho / 3 * expected)
    np.testing.assert_allclose(expected, tau0 + 3 * constant**2 * np.sqrt(2 * (strain**2).sum(axis=(0, 1))),
                               rtol=1e-13)
    assert np.all(expected - tau0 > 1e-4)  # the states are far enough from equilibrium to test something


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("operator", ["trt", "mrt"])
def test_smagorinsky_collision_is_the_base_one_at_tau_eff(operator, forced):
    """With C_s > 0 the collision is the base operator with omega_plus (s_nu) = 1/tau_eff and the odd rate that keeps
    Lambda = 3/16 at tau_eff (MRT's s_e, s_eps unchanged)."""
    f, force = sample(6, forced)
    tau0, constant = 0.505, 0.3
    rates = OPERATORS[operator](tau0, constant)
    post, _, _ = collide_cells(COLLIDE[type(rates)], f, rates, force)
    tau = oracle_smagorinsky_tau(f, tau0, constant, force)[0]
    odd = 1 / (0.5 + (3 / 16) / (tau - 0.5))
    if operator == "trt":
        expected = oracle_trt(f, 1 / tau, odd, force)
    else:
        expected = oracle_mrt(f, 1 / tau, 1.64, 1.54, odd, force)
    np.testing.assert_allclose(post, expected, rtol=0, atol=ROUND_OFF)


@pytest.mark.parametrize("forced", [False, True])
@pytest.mark.parametrize("operator", ["trt", "mrt"])
def test_smagorinsky_with_zero_constant_is_the_base_operator(operator, forced):
    """C_s = 0: tau_eff = (tau0 + sqrt(tau0^2))/2 = tau0, so the subgrid variant gives the base collision."""
    f, force = sample(7, forced)
    tau = 0.6
    base = OPERATORS[operator](tau, 0.0)
    if operator == "trt":
        subgrid = kernels.TRTSmagorinskyRates(tau, 3 / 16, 0.0)
    else:
        subgrid = kernels.MRTSmagorinskyRates(tau, base.s_e, base.s_eps, 3 / 16, 0.0)
    expected, _, _ = collide_cells(COLLIDE[type(base)], f, base, force)
    post, _, _ = collide_cells(COLLIDE[type(subgrid)], f, subgrid, force)
    np.testing.assert_allclose(post, expected, rtol=0, atol=ROUND_OFF)


@pytest.mark.parametrize("c_s", [0.0, 0.2])
@pytest.mark.parametrize("operator", ["trt", "mrt"])
def test_float32_populations_compute_in_float32(operator, c_s):
    """float32 populations and rates give float32 results within float32 round-off of the float64 ones."""
    f, _ = sample(8, False)
    rates64 = OPERATORS[operator](0.7, c_s)
    rates32 = type(rates64)(*(np.float32(v) for v in rates64))
    collide = COLLIDE[type(rates64)]
    post32, rho32, u32 = collide_cells(collide, f.astype(np.float32), rates32)
    post64, _, _ = collide_cells(collide, f, rates64)
    if hasattr(collide, "nopython_signatures"):  # compiled: the returned scalars are boxed, ask numba's types
        returned = [str(s.return_type) for s in collide.nopython_signatures if str(s.args[0]) == "float32"]
        assert returned and "float64" not in returned[0]
    else:
        assert all(type(v) is np.float32 for v in collide(*f[:, 0].astype(np.float32), rates32, None)[0])
    np.testing.assert_allclose(post32, post64, rtol=0, atol=1e-6)


@pytest.mark.parametrize("operator", ["odd_bounce", "odd_bounce_reset", "noble", "superposition"])
@pytest.mark.parametrize("variant", ["stream_collide_coupled", "stream_collide_coupled_serial"])
def test_mrt_dense_pass_with_coupled_cells_applies_the_solid_term(operator, variant):
    """The shared coupled-cell loop bound to MRT (with a force field): the dense pass everywhere, and on the coupled
    cells the MRT collision of the periodic pull weighted by 1 - B plus B Omega^S (oracle_solid_term of lbm_bgk)."""
    from hybrid2d_lbm_bgk import streaming
    from tests.lbm_bgk.conftest import coupled_rows, oracle_solid_term, oracle_stream

    rng = np.random.default_rng(21)
    ny, nx, tau = 4, 5, 0.8
    f = random_state(rng, ny * nx).reshape(9, ny, nx)
    field = rng.normal(scale=1e-4, size=(2, ny, nx))
    both = streaming.allocate_populations(ny, nx, np.float64)
    streaming.cell_view(both[0], ny, nx)[...] = f
    cells = np.array([19, 0, 6, 7])
    n = cells.size
    weight = rng.uniform(0.1, 1.0, n)
    coupling = streaming.coupling_arrays(weight, rng.uniform(-0.03, 0.03, (2, n)), np.zeros((2, n)), operator, tau,
                                         np.minimum(1.0, weight + 0.2))
    getattr(kernels, variant)(both[0], both[1], ny, nx, mrt_rates(tau), (0.0, 0.0), field,
                              coupled_rows(cells, ny, nx), coupling)
    out = streaming.cell_view(both[1], ny, nx).reshape(9, -1)
    pre = oracle_stream(f).reshape(9, -1)
    force = field.reshape(2, -1)
    post = oracle_mrt(pre, 1 / tau, 1.64, 1.54, odd_rate(tau, 3 / 16), force)
    want, exchange, _, _ = oracle_solid_term(pre[:, cells], post[:, cells], coupling[0], coupling[1], operator, tau,
                                             force[:, cells], coupling[5])
    np.testing.assert_allclose(out[:, cells], want, rtol=0, atol=ROUND_OFF)
    np.testing.assert_allclose(coupling[2], exchange, rtol=0, atol=1e-16)
    others = np.setdiff1d(np.arange(ny * nx), cells)
    np.testing.assert_allclose(out[:, others], post[:, others], rtol=0, atol=ROUND_OFF)
