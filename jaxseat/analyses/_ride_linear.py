"""The spectral shortcut of a ride: the model linearized about its static equilibrium.

For small floor motion the model is ``ẏ = A y + B z̈``, an output ``o = C y``, and the absolute
acceleration at that output per unit floor acceleration is ``T(f) = s² C (sI − A)⁻¹ B + r`` with
``s = 2πif`` and ``r = 1`` for an output measured relative to the moving base along the excitation
(0 otherwise). With a floor PSD ``G(f)`` the weighted r.m.s. ratio (SEAT) is
``√(∫|W T|² G df / ∫|W|² G df)``; nothing is integrated in time.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Complex, Float

from ..comfort import weighting
from ..engine._model import SteadyStateModel


class ConstantDrive(eqx.Module):
    """A constant base acceleration (m/s²): the input through which a model is linearized."""

    accel: Float[Array, ""]

    def acceleration(self, t) -> Array:
        return self.accel + 0.0 * jnp.asarray(t)

    def acceleration_x(self, t) -> Array:
        return 0.0 * self.accel


def linearization(model: SteadyStateModel, picks: tuple[int, ...], aux=None):
    """(A, B, C) of ``model`` about its static equilibrium: state matrix, floor-acceleration input
    column (per m/s²) and the rows of the outputs ``picks`` (output units per state unit)."""
    aux = model.prepare() if aux is None else aux
    y0 = model.initial_state(aux)
    zero = jnp.zeros((), y0.dtype)

    def f(y, a):
        return model.vector_field(zero, y, ConstantDrive(a), aux)

    a_mat = jax.jacfwd(f, 0)(y0, zero)
    b_vec = jax.jacfwd(f, 1)(y0, zero)
    idx = jnp.asarray(picks)
    c_mat = jax.jacfwd(lambda y: model.outputs(zero, y, ConstantDrive(zero), aux)[idx])(y0)
    return a_mat, b_vec, c_mat


def transmissibility(
    model: SteadyStateModel,
    f_hz: Float[ArrayLike, " F"],
    picks: tuple[int, ...],
    relative: Float[ArrayLike, " k"],
    aux=None,
    method: str = "solve",
) -> Complex[Array, "k F"]:
    """Absolute-acceleration transmissibility ``T(f)`` (1) of the outputs ``picks`` from the floor's
    vertical acceleration, about the static equilibrium; ``relative`` adds 1 per output (0/1).

    ``method="solve"`` solves ``(sI − A) x = B`` at every frequency (differentiable in both modes);
    ``"modal"`` diagonalizes ``A`` once, ``T = s² Σⱼ (C vⱼ)(wⱼ B) / (s − λⱼ) + r``, and costs one
    eigendecomposition plus ``O(n)`` per frequency (its derivative needs distinct eigenvalues: use
    it to evaluate, not to differentiate)."""
    if method not in ("solve", "modal"):
        raise ValueError(f"transmissibility: method {method!r}, use 'solve' or 'modal'")
    a_mat, b_vec, c_mat = linearization(model, picks, aux)
    rel = jnp.asarray(relative, dtype=float)
    f = jnp.asarray(f_hz, dtype=float)
    s = 2j * jnp.pi * jnp.where(f > 0, f, 1.0)  # at 0 Hz (singular A: inert states) T = r
    if method == "modal":
        lam, vec = jnp.linalg.eig(a_mat)
        left = c_mat.astype(complex) @ vec  # (k, n)
        right = jnp.linalg.solve(vec, b_vec.astype(complex))  # (n,)
        t = (s**2)[None] * ((left * right[None]) @ (1.0 / (s[None] - lam[:, None])))
    else:
        eye = jnp.eye(a_mat.shape[0], dtype=complex)

        def one(sk):
            return sk**2 * (c_mat @ jnp.linalg.solve(sk * eye - a_mat, b_vec.astype(complex)))

        t = jax.vmap(one)(s).T
    return jnp.where(f[None] > 0, t + rel[:, None], rel[:, None] + 0j)


def linear_seat_value(
    model: SteadyStateModel,
    f_hz: Float[ArrayLike, " F"],
    psd: Float[ArrayLike, " F"],
    pick: int,
    relative: float = 1.0,
    name: str = "Wk",
    aux=None,
    method: str = "solve",
) -> Float[Array, ""]:
    """SEAT (1) of output ``pick`` under a floor PSD ``psd(f_hz)`` ((m/s²)²/Hz on a uniform grid),
    from the linearized transmissibility (``method``: see :func:`transmissibility`; ``"solve"`` is
    differentiable with respect to the model's fields)."""
    t = transmissibility(model, f_hz, (pick,), jnp.asarray([relative]), aux, method)[0]
    w2 = jnp.abs(weighting(name, f_hz)) ** 2 * jnp.asarray(psd, dtype=float)
    return jnp.sqrt(jnp.sum(w2 * jnp.abs(t) ** 2) / jnp.sum(w2))


def linear_response(
    model: SteadyStateModel, floor: Float[Array, " n"], fs: float, picks, relative, aux=None
) -> Float[Array, "k n"]:
    """Periodic steady response (absolute accelerations, m/s²) of the linearized model to the
    ``n``-sample floor record ``floor`` (m/s², taken as one period), bin by bin."""
    n = floor.shape[-1]
    f = jnp.arange(n // 2 + 1) * (fs / n)
    t = transmissibility(model, f, picks, relative, aux)
    if n % 2 == 0:
        t = t.at[:, -1].set(jnp.real(t[:, -1]))
    return jnp.fft.irfft(jnp.fft.rfft(floor)[None] * t, n=n)
