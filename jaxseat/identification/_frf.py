"""Model predictions and residuals for fitting frequency-response data (any model of the engine).

A data row is one harmonic amplitude (and optionally phase) of one model output at one frequency,
excitation level, sweep direction and condition (e.g. the foam block's mass). The rows are grouped
into conditions, each a base model (a batched pytree, one entry per condition); the fitted
parameters are shared by all conditions and applied to each base model through their
``Address``.

- ``independent`` sweeps solve only the (condition, frequency) pairs the data needs, all vmapped.
- ``up``/``down``/``both`` sweeps run the continuation sweep of each condition over the frequency
  grid (the grid may be finer than the data, as the branch followed depends on the steps).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Complex, Float

from ..engine import (
    Harmonic,
    Status,
    SteadyStateModel,
    SteadyStateSettings,
    SteadyStateSolver,
    Transient,
    sweep,
)
from ._address import Address, apply

LOSSES = ("log", "linear")


class FrfIndex(eqx.Module):
    """Integer indices of the data rows into the model's solves (all arrays of length N rows).

    ``pair``/``pair_cond``/``pair_freq`` are used by independent sweeps: row -> pair, pair ->
    condition and frequency (Hz). Continuation sweeps use ``cond``, ``direction`` and ``freq``
    (indices into the frequency grid and the sweep's direction labels).
    """

    cond: Array
    direction: Array
    freq: Array
    pair: Array
    pair_cond: Array
    pair_freq: Array
    output: Array
    harmonic: Array


class FrfProblem(eqx.Module):
    """Everything the residual needs; a pytree, so it passes through ``jit``.

    Attributes:
        models: base models, leading axis = condition.
        accel: peak base acceleration per condition (m/s²).
        freqs: the frequency grid (Hz) of continuation sweeps.
        index: row indices (``FrfIndex``).
        log_amp, amp, amp_scale, amp_weight: amplitude terms per row.
        phase_row, phase, phase_weight: the rows with a fitted phase, their phase (rad) and weight.
        settings, direction, addresses, loss, penalty: static configuration.
        solver: the steady-state solver (``Transient``, ``Shooting``, ``HarmonicBalance``; the
            periodic-orbit solvers differentiate by the implicit function theorem).
    """

    models: SteadyStateModel
    accel: Float[Array, " C"]
    freqs: Float[Array, " F"]
    index: FrfIndex
    log_amp: Float[Array, " N"]
    amp: Float[Array, " N"]
    amp_scale: Float[Array, " N"]
    amp_weight: Float[Array, " N"]
    phase_row: Array
    phase: Float[Array, " Q"]
    phase_weight: Float[Array, " Q"]
    settings: SteadyStateSettings = eqx.field(static=True)
    direction: str = eqx.field(static=True)
    addresses: tuple[Address, ...] = eqx.field(static=True)
    loss: str = eqx.field(static=True, default="log")
    penalty: float = eqx.field(static=True, default=5.0)
    solver: SteadyStateSolver = Transient()

    def coefficients(self, theta: Float[Array, " P"]) -> tuple[Complex[Array, " N"], Array]:
        """Complex harmonic coefficient and solver status of every data row at parameters θ."""
        ix = self.index
        if self.direction == "independent":

            def one(c, f):
                model = apply(jax.tree.map(lambda x: x[c], self.models), self.addresses, theta)
                aux = model.prepare()
                ss = self.solver.point(model, Harmonic(f, self.accel[c]), None, self.settings, aux)
                return ss.coeffs, ss.status

            coeffs, status = jax.vmap(one)(ix.pair_cond, ix.pair_freq)
            x = coeffs[ix.pair, ix.output, ix.harmonic]
            return x, status[ix.pair]

        def per_condition(model, accel):
            model = apply(model, self.addresses, theta)
            ss = sweep(model, accel, self.freqs, self.settings, self.direction, solver=self.solver)
            return ss.coeffs, ss.status

        coeffs, status = jax.vmap(per_condition)(self.models, self.accel)  # (C, D, F, out, H+1)
        x = coeffs[ix.cond, ix.direction, ix.freq, ix.output, ix.harmonic]
        return x, status[ix.cond, ix.direction, ix.freq]

    def residuals(self, theta: Float[Array, " P"]) -> Float[Array, " M"]:
        """Weighted residuals: amplitudes (log or scaled linear), then phases (rad, wrapped).

        A row whose solve failed gets the constant ``penalty`` (no gradient) instead of NaN.
        """
        return self.residuals_and_coefficients(theta)[0]

    def residuals_and_coefficients(self, theta: Float[Array, " P"]) -> tuple[Array, tuple[Array, Array]]:
        """(``residuals``, (``coefficients``)): the fit's kernel returns the model's
        coefficients with the residuals, so its curves need no second compiled program."""
        x, status = self.coefficients(theta)
        amp = jnp.abs(x)
        if self.loss == "log":
            r_amp = jnp.log(amp) - self.log_amp
        else:
            r_amp = (amp - self.amp) / self.amp_scale
        r_amp = jnp.sqrt(self.amp_weight) * r_amp
        dphi = jnp.angle(x[self.phase_row] * jnp.exp(-1j * self.phase))
        r_ph = jnp.sqrt(self.phase_weight) * dphi
        r = jnp.concatenate([r_amp, r_ph])
        bad = status != Status.OK
        failed = jnp.concatenate([bad, bad[self.phase_row]]) | ~jnp.isfinite(r)
        return jnp.where(failed, jax.lax.stop_gradient(self.penalty), r), (x, status)


@eqx.filter_jit
def predict(problem: FrfProblem, thetas: Float[Array, "B P"]) -> tuple[Complex[Array, "B N"], Array]:
    """Coefficients and statuses of every data row for a batch of parameter vectors.

    Compiled once per problem structure (shapes and static settings). The primal solves only:
    ``jaxseat.simulate`` and ``jaxseat.fit`` take the coefficients from the fit's kernel instead
    (``FrfProblem.residuals_and_coefficients``), so that the two share one compiled program.
    """
    return jax.vmap(problem.coefficients)(thetas)
