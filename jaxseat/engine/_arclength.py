"""Pseudo-arclength continuation in the excitation frequency: one predictor–corrector march over a
small corrector interface, which shooting (``_continuation``) and harmonic balance
(``_hb_continuation``) implement.

Each step predicts u_p = u_k + Δs·t_k along the unit tangent t_k, corrects (the method's Newton on
its residual plus the arclength condition ⟨t_k, u − u_p⟩ = 0 in its scaled metric), and accepts the
point if the corrector converged and the tangent turned by less than ``max_turn``; otherwise Δs is
halved and the step retried. Δs grows by 1.5 after quick convergence (at most three iterations) up
to ``ds_max``; the branch ends when it leaves the frequency range, fills its ``max_points``
buffers or Δs falls below ``ds_min`` (Status.STEP_COLLAPSE). One ``lax.while_loop`` with
fixed-size buffers, so a batch of branches vmaps.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int, PyTree

from ._results import Status


class Corrector(eqx.Module):
    """What a method gives the march. Unknowns u and tangents t are pytrees of one structure
    (shooting: the array (y₀, f); harmonic balance: (Y, f)); ``sig`` the per-state sizes of the
    scaled metric; ``lin`` whatever the corrector's last linearization leaves for the tangent."""

    @abc.abstractmethod
    def correct(self, u_pred: PyTree, t: PyTree, sig: Array) -> tuple[PyTree, PyTree, Array, Array]:
        """Newton from u_pred on the residual and ⟨t, u − u_pred⟩ = 0: (u, lin, iterations, ok)."""

    @abc.abstractmethod
    def tangent(self, lin: PyTree, t_prev: PyTree, sig: Array) -> PyTree:
        """Unit tangent (scaled metric) at the point ``lin`` linearizes, oriented like t_prev."""

    @abc.abstractmethod
    def inner(self, a: PyTree, b: PyTree, sig: Array) -> Array:
        """⟨a, b⟩ in the scaled metric."""

    @abc.abstractmethod
    def freq(self, u: PyTree) -> Array:
        """The frequency component (Hz) of an unknown or tangent."""

    @abc.abstractmethod
    def rescale(self, sig: Array, u: PyTree) -> Array:
        """The state sizes after accepting the point u (at least ``sig``)."""

    def record(self, lin: PyTree) -> dict:
        """Per-point numbers kept in the branch buffers (e.g. Floquet multipliers)."""
        return {}


class Points(eqx.Module):
    """The march's buffers, P = ``max_points`` entries, the first ``March.k`` of them filled."""

    u: PyTree
    s: Float[Array, " P"]
    dfds: Float[Array, " P"]
    iterations: Int[Array, " P"]
    record: dict


class March(eqx.Module):
    """Loop state of ``march`` (and its result)."""

    k: Int[Array, ""]
    u: PyTree
    t: PyTree
    ds: Float[Array, ""]
    s: Float[Array, ""]
    sig: Array
    done: Bool[Array, ""]
    status: Int[Array, ""]
    reached: Bool[Array, ""]
    points: Points


def march(
    corrector: Corrector,
    cont,
    u0: PyTree,
    t0: PyTree,
    sig0: Array,
    lin0: PyTree,
    iterations0,
    ok0,
    status0,
    f_start: float,
    f_end: float,
) -> March:
    """Trace the branch from the converged point u0 (tangent t0, Newton ``iterations0``) toward
    ``f_end`` (Hz) with the step control ``cont`` (``ContinuationSettings``); ``ok0`` False ends it
    at once with ``status0``. Returns the final loop state: ``k`` points in ``points``."""
    P = cont.max_points
    dt = sig0.dtype
    f_lo, f_hi = min(f_start, f_end), max(f_start, f_end)
    sense = 1.0 if f_end >= f_start else -1.0
    nan = jnp.asarray(jnp.nan, dt)

    def first(x):
        x = jnp.asarray(x)
        return jnp.full((P,) + x.shape, jnp.nan, x.dtype).at[0].set(x)

    points = Points(
        u=jax.tree.map(first, u0),
        s=jnp.full((P,), nan).at[0].set(0.0),
        dfds=jnp.full((P,), nan).at[0].set(corrector.freq(t0)),
        iterations=jnp.zeros((P,), jnp.int32).at[0].set(jnp.asarray(iterations0).astype(jnp.int32)),
        record=jax.tree.map(first, corrector.record(lin0)),
    )
    init = March(
        k=jnp.asarray(1),
        u=u0,
        t=t0,
        ds=jnp.asarray(cont.ds0, dt),
        s=jnp.asarray(0.0, dt),
        sig=sig0,
        done=~ok0,
        status=status0,
        reached=jnp.asarray(False),
        points=points,
    )

    def body(c: March) -> March:
        u_pred = jax.tree.map(lambda u, t: u + c.ds * t, c.u, c.t)
        u_new, lin, iters, ok = corrector.correct(u_pred, c.t, c.sig)
        t_new = corrector.tangent(lin, c.t, c.sig)
        ok = ok & (corrector.inner(t_new, c.t, c.sig) >= jnp.cos(cont.max_turn))
        grow = jnp.where(iters <= 3, 1.5, 1.0)
        ds_next = jnp.where(ok, jnp.minimum(grow * c.ds, cont.ds_max), 0.5 * c.ds)
        collapse = ~ok & (ds_next < cont.ds_min)
        f_new = corrector.freq(u_new)
        out = ok & ((f_new > f_hi) | (f_new < f_lo))
        s_new = c.s + c.ds

        def put(buf, val):
            return jnp.where(ok, buf.at[c.k].set(val), buf)

        def keep(new, old):
            return jnp.where(ok, new, old)

        b = c.points
        points = Points(
            u=jax.tree.map(put, b.u, u_new),
            s=put(b.s, s_new),
            dfds=put(b.dfds, corrector.freq(t_new)),
            iterations=put(b.iterations, iters.astype(jnp.int32)),
            record=jax.tree.map(put, b.record, corrector.record(lin)),
        )
        return March(
            k=keep(c.k + 1, c.k),
            u=jax.tree.map(keep, u_new, c.u),
            t=jax.tree.map(keep, t_new, c.t),
            ds=jnp.maximum(ds_next, cont.ds_min),
            s=keep(s_new, c.s),
            sig=keep(corrector.rescale(c.sig, u_new), c.sig),
            done=out | collapse,
            status=jnp.where(collapse, Status.STEP_COLLAPSE, c.status),
            reached=out & (sense * (f_new - f_start) > 0),
            points=points,
        )

    return jax.lax.while_loop(lambda c: ~c.done & (c.k < P), body, init)


def valid_mask(valid: Bool[Array, " P"]):
    """x ↦ x where the point is valid, else ``fill`` (broadcast over trailing axes)."""

    def mask(x, fill):
        return jnp.where(valid.reshape(valid.shape + (1,) * (x.ndim - 1)), x, fill)

    return mask
