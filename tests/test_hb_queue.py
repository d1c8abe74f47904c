"""The work-queue Newton of the harmonic-balance first pass against plain Newton per point."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.engine import HarmonicBalance, Status, _hb_sweep
from jaxseat.engine._harmonic_balance import balance_newton, equilibrium_coeffs, structure_of
from jaxseat.engine._hb_form import balance_problem
from jaxseat.engine._hb_linalg import basis
from jaxseat.engine._hb_queue import queued_newton

G = 9.81


def test_queue_gives_the_iterates_and_iteration_counts_of_plain_newton():
    """Two rows (elastic 1.5 kg at 0.15 g, viscoelastic 2.5 kg at 0.1 g) × 5 frequencies over
    2–4 Hz, on 3 lanes: every lane is refilled several times, and points converge after different
    numbers of iterations (3 and 4) or reach the limit (6, the whole first row). Each point's last
    iterate and count must be those of the plain Newton loop from the equilibrium (the same
    arithmetic, so to roundoff)."""
    models = jax.vmap(lambda m, v: jaxseat.FoamBlock(m, 10.0, viscoelastic=v))(
        jnp.asarray([1.5, 2.5]), jnp.asarray([0.0, 1.0])
    )
    accels = jnp.asarray([0.15, 0.1]) * G
    freqs = jnp.linspace(2.0, 4.0, 5)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    hb = HarmonicBalance(harmonics=4, samples=16, max_iterations=6, floquet="none")

    def prep(model):
        form, aux_b = balance_problem(model, model.prepare())
        return form, aux_b, form.initial_state(aux_b)

    @jax.jit
    def both(models, accels, freqs):
        forms, auxes, y_eqs = jax.vmap(prep)(models)
        ys, its = queued_newton(forms, auxes, y_eqs, accels, freqs, st, hb, lanes=3)

        def ref(model, accel):
            form, aux_b, y_eq = prep(model)
            bas = basis(hb.harmonics, hb.samples, y_eq.dtype)
            structure = structure_of(form, y_eq.shape[0])

            def point(f):
                y_s = equilibrium_coeffs(y_eq, hb.harmonics)
                c = balance_newton(
                    form, jaxseat.Harmonic(f, accel), aux_b, y_s, y_eq, bas, hb, st.atol, structure
                )
                return c.x, c.i

            return jax.vmap(point)(freqs)

        y_ref, i_ref = jax.vmap(ref)(models, accels)
        return ys, its, y_ref.reshape(ys.shape), i_ref.ravel()

    ys, its, y_ref, i_ref = (np.asarray(x) for x in both(models, accels, freqs))
    assert its.tolist() == i_ref.tolist()
    assert len(set(its.tolist())) >= 3 and its.max() == hb.max_iterations  # varied, some at the limit
    scale = np.max(np.abs(y_ref), axis=(0, 1)) + 1e-12
    np.testing.assert_allclose(ys / scale, y_ref / scale, rtol=0, atol=1e-10)


@pytest.mark.slow  # two compiles of the whole independent grid (~1 min); run by .ci/run
def test_queued_first_pass_gives_the_grid_of_the_batched_one(monkeypatch):
    """The independent HB grid with the first pass as a work queue (forced by a cache batch of 3
    lanes) returns the same statuses, iterations and coefficients as with batched rows; a row
    without an equilibrium (500 kg) is flagged non-finite in both, and the other rows return."""
    models = jax.vmap(lambda m: jaxseat.FoamBlock(m, 10.0))(jnp.asarray([1.5, 2.5, 500.0]))
    accels = jnp.asarray([0.15, 0.1, 0.05]) * G
    freqs = jnp.linspace(2.0, 4.0, 5)
    st = jaxseat.SteadyStateSettings(harmonics=2)
    hb = HarmonicBalance(harmonics=4, samples=16, floquet="none", first_pass_iterations=6)

    def grid():
        return jax.jit(lambda m, a: jaxseat.sweep_grid(m, a, freqs, st, "independent", solver=hb))(
            models, accels
        )

    assert not _hb_sweep._batched(3, 5)
    plain = grid()
    monkeypatch.setattr(_hb_sweep, "CACHE_LANES", 3)
    assert _hb_sweep._batched(3, 5)
    queued = grid()
    status = np.asarray(queued.status).reshape(3, 5)
    assert status.tolist() == np.asarray(plain.status).reshape(3, 5).tolist()
    assert (status[2] == Status.NONFINITE).all() and (status[:2] == Status.OK).sum() >= 5
    assert np.asarray(queued.iterations).tolist() == np.asarray(plain.iterations).tolist()
    np.testing.assert_allclose(np.asarray(queued.coeffs), np.asarray(plain.coeffs), rtol=1e-10, atol=1e-14)
