"""What models resting on foam elements share: the foam diagnostics reported by the engine."""

from __future__ import annotations

import abc
from typing import ClassVar

import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from ..engine import SteadyStateModel
from ..foam import prony_offset


class FoamContactModel(SteadyStateModel):
    """A ``SteadyStateModel`` on foam elements (strain ε, no tension).

    Its diagnostics over an analysis window: the largest strain, the fraction of the window in
    which an element that carries load at equilibrium is out of contact (ε ≤ 0, lift-off), and the
    fraction with some strain beyond the foam's valid range ``strain_max``.
    """

    diagnostic_names: ClassVar[tuple[str, ...]] = ("max_strain", "liftoff_fraction", "out_of_range_fraction")
    diagnostic_units: ClassVar[tuple[str, ...]] = ("1", "1", "1")
    diagnostic_descriptions: ClassVar[tuple[str, ...]] = (
        "largest foam strain",
        "fraction of the period with a foam element that is loaded at rest out of contact",
        "fraction of the period with a foam strain beyond strain_max",
    )

    @abc.abstractmethod
    def strains(self, y, aux) -> Float[Array, " n_el"]:
        """Foam strains of the state (compression positive)."""

    def rate_offset(self, y, aux, data=None) -> Float[Array, " n"]:
        """viscoelastic·a_i·ε⁺ of each element in its Prony states' rows, zero elsewhere (see
        ``SteadyStateModel.rate_offset``; the strains depend on the coordinates only)."""
        return self.prony_offset_rows(y, self.strains(y, aux))

    def prony_offset_rows(self, y, eps) -> Float[Array, " n"]:
        """viscoelastic·a_i·ε⁺ of the strains ``eps`` in the Prony states' rows (the last
        n_el·n_prony states, element by element), zero elsewhere."""
        d = (self.viscoelastic * prony_offset(self.foam, eps)).reshape(-1)
        return jnp.concatenate([jnp.zeros(y.shape[0] - d.shape[0], y.dtype), d.astype(y.dtype)])

    @abc.abstractmethod
    def strain_max(self) -> Float[Array, ""]:
        """Upper end of the foam's valid strain range."""

    def in_valid_range(self, y, aux) -> Bool[Array, ""]:
        """No foam strain beyond ``strain_max`` (past it the stress polynomial is extrapolated)."""
        return jnp.all(self.strains(y, aux) <= self.strain_max())

    def diagnostics(self, ys: Float[Array, "M n"], aux) -> Float[Array, " 3"]:
        strains = jax.vmap(lambda yy: self.strains(yy, aux))(ys)
        contact_eq = self.strains(self.initial_state(aux), aux) > 0
        dt = ys.dtype
        peak = jnp.max(strains)
        lift = jnp.mean(jnp.any((strains <= 0) & contact_eq[None, :], axis=1).astype(dt))
        over = jnp.mean(jnp.any(strains > self.strain_max(), axis=1).astype(dt))
        return jnp.stack([peak, lift, over])
