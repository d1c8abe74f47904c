"""Seat design by gradient: forward-mode design Jacobians against central differences, the penalty's
gradient, the road input PSD against a synthesized road record, the seed interval against scipy."""

import sys
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from jaxseat.analyses import linear_seat_value
from jaxseat.comfort import input_spectrum, road_floor_acceleration
from jaxseat.foam import FoamParams, table1
from jaxseat.foam_block import FoamBlock

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
sys.path.insert(0, str(EXPERIMENTS))  # the paper's experiments: experiments/paper

from paper.seat_design import (  # noqa: E402
    H_TOLERANCE,
    PENALTY_MARGIN,
    STABILITY_MARGIN,
    STRAIN_LIMIT,
    central_differences,
    input_psd,
    penalized,
    t_interval,
    value_and_jacobian,
)

F = np.arange(1, 401) * 0.05  # 0.05-20 Hz


def _block_quantities(theta):
    """The tiny design problem: a 2.5 kg foam block, θ = (free height m, stress-law scale, damper
    N s/m) -> (SEAT under EM6, compressed height m), through its equilibrium (differentiable)."""
    b = FoamBlock(mass=2.5)
    b = eqx.tree_at(
        lambda m: (m.height, m.foam.k, m.foam.a, m.damping),
        b,
        (theta[0], b.foam.k * theta[1], b.foam.a * theta[1], theta[2]),
    )
    eps = b.prepare()
    seat = linear_seat_value(b, F, input_spectrum("EM6", F), 0, 1.0, aux=eps)
    return jnp.stack([seat, b.height * (1.0 - eps)])


def test_design_jacobian_of_a_foam_block_matches_central_differences():
    theta = np.array([0.1, 1.2, 12.0])
    vj = jax.jit(lambda t: value_and_jacobian(_block_quantities, t))  # one compiled kernel
    y, jac = vj(jnp.asarray(theta))
    law = table1()
    block = FoamBlock(
        mass=2.5, damping=12.0, height=0.1, foam=FoamParams(law.k * 1.2, law.a * 1.2, law.alpha)
    )
    np.testing.assert_allclose(y[1], 0.1 * (1 - float(block.equilibrium_strain())), rtol=1e-12)
    fd = central_differences(lambda t: np.asarray(vj(jnp.asarray(t))[0]), theta, rel_step=1e-5)
    np.testing.assert_allclose(np.asarray(jac), fd, rtol=1e-6, atol=1e-9)
    # the design acts: a stiffer law lowers the compressed block less (height rises), SEAT moves
    assert jac[1, 1] > 0 and abs(jac[0, 1]) > 1e-3


@pytest.mark.parametrize("dz_mm", [0.0, 9.0, 9.8, -12.0])
@pytest.mark.parametrize("strain", [0.5, 0.7])
@pytest.mark.parametrize("alpha", [-0.1, -0.01, 6.96])
def test_penalty_gradient_is_its_derivative(dz_mm, strain, alpha):
    zeta0 = 0.12
    # rows of seat_quantities: SEAT, zeta, strain, residual (no gradient), largest Re eigenvalue
    jac = np.array(
        [[0.3, -1.0, 2.0], [1e-3, 2e-3, -5e-4], [0.01, 0.02, 0.03], [0.0, 0.0, 0.0], [0.05, -0.2, 0.01]]
    )
    y0 = np.array([2.0, zeta0 + 1e-3 * dz_mm, strain, 1e-9, alpha])

    def value(theta):  # a linear map theta -> the rows, with Jacobian jac
        y = y0 + jac @ (theta - 1.0)
        return float(penalized(jnp.asarray(y), jnp.asarray(jac), zeta0)[0])

    v, g = penalized(jnp.asarray(y0), jnp.asarray(jac), zeta0)
    fd = central_differences(value, np.ones(3), rel_step=1e-7)
    np.testing.assert_allclose(np.asarray(g), fd, rtol=1e-5, atol=1e-8)
    inside = abs(dz_mm) * 1e-3 <= PENALTY_MARGIN and strain <= STRAIN_LIMIT and alpha <= -STABILITY_MARGIN
    assert (float(v) == 2.0) == inside
    assert PENALTY_MARGIN < H_TOLERANCE
    if alpha > 0:  # an unstable equilibrium costs more than any SEAT the shortcut can give
        assert float(v) > 1e4


def test_road_input_psd_integrates_to_the_synthesized_road_variance():
    fs, duration = 100.0, 40.0
    rec = road_floor_acceleration("C", 60.0, duration, fs, jax.random.PRNGKey(3))
    f = np.arange(1, int(duration * fs) // 2 + 1) / duration
    psd = np.asarray(input_psd("road_C_60", f))
    expected = np.sum(psd[:-1]) / duration + 0.5 * psd[-1] / duration  # Nyquist bin: half
    np.testing.assert_allclose(np.mean(np.asarray(rec) ** 2), expected, rtol=1e-9)
    with pytest.raises(ValueError, match="road_<class>_<speed_kmh>"):
        input_psd("bumpy", f)


def test_seed_interval_is_the_student_t_interval():
    x = np.array([1.02, 0.98, 1.05, 0.97, 1.01, 1.00, 0.99, 1.03])
    lo, hi = stats.t.interval(0.95, x.size - 1, loc=x.mean(), scale=stats.sem(x))
    got = t_interval(x)
    np.testing.assert_allclose(got["ci95"], [lo, hi], rtol=1e-12)
    assert got["n"] == 8


@pytest.mark.slow  # ~1-3 min: compiles the seat's linearization under forward mode; the default
# test_design_jacobian_of_a_foam_block_matches_central_differences covers the same machinery
def test_seat_design_jacobian_matches_central_differences():
    from paper.seat_design import default_seat, gradient_check, theta_default

    base, q0 = default_seat()
    f = np.arange(1, 301) * 0.1
    gc = gradient_check(base, theta_default(), q0, input_psd("EM6", f), f_hz=f)
    assert gc["rel_error_seat"] < 1e-5 and gc["rel_error_zeta"] < 1e-5
    # the stability constraint's derivative (here that of the Prony relaxation −α₂: zero)
    assert gc["abs_error_max_real_eigenvalue"] < 1e-6
    assert gc["grad_zeta"][0] > 0  # thicker cushion foam: the H-point rides higher
