"""The variables harmonic balance solves for: rates without jumps.

A foam element's Prony states obey ṡ = a·ε̇·[ε > 0] − α·s: the drive switches off at lift-off,
so ṡ jumps wherever ε crosses 0 with ε̇ ≠ 0. Sampled at N phases (the balance's alternating
frequency–time residual) the jump lands between samples, and the sampled contact intervals no
longer integrate ε̇ to zero. For a slow (creep) term that error is multiplied by a/α, so the
balance's mean Prony stress of an element that lifts off is wrong by orders of magnitude, and
it jumps whenever a sample changes side: Newton then cycles (in the original variables, the seat
at 0.1 g, 6–10 Hz, where the front cushion and the lower back lift off, does not converge).

Hence a change of variables. With ε⁺ = max(ε, 0), dε⁺/dt = ε̇·[ε > 0], so
w = s − a·ε⁺ obeys ẇ = −α·s: continuous through lift-off. A model says which part of its state
follows such a switched derivative through ``SteadyStateModel.rate_offset`` d(y) (a function
of the coordinates only, zero in their rows; a contact damper puts one in the velocities' rows);
harmonic balance solves for z = y − d(y), whose rate ż = f(y) − ∂d/∂y·f(y) (one JVP) has the
jumps cancelled (exactly for the Prony states; the seat's damper offset to first order in the
orbit's excursion), and maps every orbit back to y = z + d(z) for outputs, diagnostics and the
phase-0 state. Floquet multipliers are invariant under the change of variables.
"""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from ._model import Harmonic, SteadyStateModel


class BalanceForm(SteadyStateModel):
    """``model`` in the balance's variables z = y − d(y), d = ``model.rate_offset`` (final).

    Its ``aux`` is the pair (the model's aux, ``model.rate_offset_data(aux)``), built once per
    solve by ``balance_problem``.

    Attributes:
        model: the physical model; every method maps z to y = z + d(z) and delegates.
    """

    model: SteadyStateModel
    output_names: ClassVar[tuple[str, ...]] = ()
    output_units: ClassVar[tuple[str, ...]] = ()

    def _offset(self, x, aux) -> Float[Array, " n"]:
        return self.model.rate_offset(x, aux[0], aux[1])

    def to_state(self, z, aux) -> Float[Array, " n"]:
        """The physical state y = z + d(z) (d depends on the coordinates only, so d(z) = d(y))."""
        return z + self._offset(z, aux)

    def from_state(self, y, aux) -> Float[Array, " n"]:
        """The balance's variables z = y − d(y)."""
        return y - self._offset(y, aux)

    def prepare(self):
        aux = self.model.prepare()
        return (aux, self.model.rate_offset_data(aux))

    def initial_state(self, aux) -> Float[Array, " n"]:
        return self.from_state(self.model.initial_state(aux[0]), aux)

    def vector_field(self, t, z, drive: Harmonic, aux) -> Float[Array, " n"]:
        y = self.to_state(z, aux)
        f = self.model.vector_field(t, y, drive, aux[0])
        _, d_dot = jax.jvp(lambda x: self._offset(x, aux), (y,), (f,))
        return f - d_dot

    def outputs(self, t, z, drive: Harmonic, aux) -> Float[Array, " n_out"]:
        return self.model.outputs(t, self.to_state(z, aux), drive, aux[0])

    def diagnostics(self, zs: Float[Array, "M n"], aux) -> Float[Array, " n_diag"]:
        return self.model.diagnostics(jax.vmap(lambda z: self.to_state(z, aux))(zs), aux[0])

    def in_valid_range(self, z, aux) -> Bool[Array, ""]:
        return self.model.in_valid_range(self.to_state(z, aux), aux[0])

    def relaxation_time(self, aux=None) -> Float[Array, ""]:
        return self.model.relaxation_time(None if aux is None else aux[0])

    def internal_state_jacobian(self, t, z, drive: Harmonic, aux):
        # d depends on the coordinates only and dq/dt = q̇ does not depend on s, so
        # ∂ż/∂z_s = (I − ∂d/∂y)·∂f/∂s = ∂f/∂s at y = z + d(z).
        hook = getattr(self.model, "internal_state_jacobian", None)
        return None if hook is None else hook(t, self.to_state(z, aux), drive, aux[0])

    def state_structure(self) -> tuple[int, int]:
        # The offset is zero in the coordinates' rows, so dq/dt = q̇ + d_q̇(q) still lets the
        # elimination solve for the velocities, and ∂ż_s/∂z_s = ∂ṡ/∂s stays diagonal.
        return self.model.state_structure()


def has_rate_offset(model: SteadyStateModel) -> bool:
    """Whether ``model`` overrides ``SteadyStateModel.rate_offset``."""
    return type(model).rate_offset is not SteadyStateModel.rate_offset


def balance_problem(model: SteadyStateModel, aux=None):
    """(the model harmonic balance works on, its aux) from a physical model and its ``aux``
    (default ``model.prepare()``): a ``BalanceForm`` where the model has a rate offset, else
    the model itself; a ``BalanceForm`` is returned with the aux as given (idempotent)."""
    if isinstance(model, BalanceForm):
        return model, model.prepare() if aux is None else aux
    aux = model.prepare() if aux is None else aux
    if not has_rate_offset(model):
        return model, aux
    return BalanceForm(model), (aux, model.rate_offset_data(aux))


def physical_state(model: SteadyStateModel, z, aux) -> Array:
    """y of the balance's variables z of ``model`` (a ``balance_problem`` result)."""
    return model.to_state(z, aux) if isinstance(model, BalanceForm) else jnp.asarray(z)
