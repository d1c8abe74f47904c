"""Newton for many independent balances on a fixed pool of lanes (a work queue).

Under ``vmap`` a Newton while loop runs until its slowest lane has converged: most points need a
few iterations, but a batch that holds one point that never converges from the equilibrium runs to
the iteration limit, and most batches of a grid hold one. Here a
pool of K lanes takes one Newton iteration per loop step, and a lane whose point has converged
(or failed, or reached the limit) writes its iterate out and takes the next point of the queue.
The loop ends when the queue is empty and every lane has finished, so the work is the sum of the
points' iterations over K, plus one tail of at most ``max_iterations`` steps.

Only the iterates come out: ``queued_newton`` is followed by the ordinary solve started from
them (one more Jacobian at a converged point, then the implicit-function step, outputs,
verification and Floquet), so results and their derivatives are exactly those of a solve from
the equilibrium.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ._harmonic_balance import equilibrium_coeffs, newton_step, structure_of
from ._hb_linalg import basis
from ._model import Harmonic
from ._steady_state import SteadyStateSettings


def _row(tree, r):
    return jax.tree.map(lambda x: x[r] if eqx.is_array(x) else x, tree)


class _Queue(eqx.Module):
    """Loop state of ``queued_newton``: per lane the point it holds (``idx``), its iterate and
    iterations, whether it is live; the next point to load; per point the final iterate and
    its iterations."""

    idx: Int[Array, " k"]
    y: Float[Array, "k M n"]
    i: Int[Array, " k"]
    live: Bool[Array, " k"]
    nxt: Int[Array, ""]
    out: Float[Array, "P M n"]
    its: Int[Array, " P"]


def queued_newton(
    forms,
    auxes,
    y_eqs: Float[Array, "b n"],
    accels,
    freqs,
    settings: SteadyStateSettings,
    hb,
    lanes: int,
) -> tuple[Float[Array, "P M n"], Int[Array, " P"]]:
    """Newton from the equilibrium for every (row, frequency) point of a grid on ``lanes`` lanes.

    Args:
        forms, auxes: per row (leading axis b) the model and aux harmonic balance works on
            (``balance_problem``); y_eqs: their equilibria.
        accels: (b,) base accelerations (m/s²); freqs: (nf,) Hz; hb: the Newton settings
            (``max_iterations``, ``tol``, ``line_search``).

    Returns:
        The last iterate of each point, (b·nf, 2H+1, n) in row-major point order, and its Newton
        iterations (steps taken).
    """
    b_rows, nf = accels.shape[0], freqs.shape[0]
    n_pts = b_rows * nf
    k = min(lanes, n_pts)
    dt = y_eqs.dtype
    bas = basis(hb.harmonics, hb.samples, dt)
    structure = structure_of(_row(forms, 0), y_eqs.shape[-1])

    def start(idx):
        return equilibrium_coeffs(y_eqs[idx // nf], hb.harmonics)

    def step(idx, y):
        r = idx // nf
        drive = Harmonic(freqs[idx % nf], accels[r])
        y_new, done, finite, _ = newton_step(
            _row(forms, r), drive, _row(auxes, r), y, y_eqs[r], bas, hb, settings.atol, structure
        )
        return y_new, done, finite

    idx0 = jnp.arange(k)
    y0 = jax.vmap(start)(idx0)
    init = _Queue(
        idx=idx0,
        y=y0,
        i=jnp.zeros(k, jnp.int32),
        live=jnp.ones(k, bool),
        nxt=jnp.asarray(k),
        out=jnp.zeros((n_pts,) + y0.shape[1:], dt),
        its=jnp.zeros(n_pts, jnp.int32),
    )

    def body(c: _Queue) -> _Queue:
        y_new, done, finite = jax.vmap(step)(c.idx, c.y)
        i = c.i + (~done).astype(jnp.int32)
        fin = c.live & (done | ~finite | (i >= hb.max_iterations))
        dst = jnp.where(fin, c.idx, n_pts)  # out of bounds: dropped
        new = c.nxt + jnp.cumsum(fin) - 1
        load = fin & (new < n_pts)
        y = jnp.where(load[:, None, None], jax.vmap(start)(jnp.clip(new, 0, n_pts - 1)), y_new)
        return _Queue(
            idx=jnp.where(load, new, c.idx),
            y=y,
            i=jnp.where(fin, 0, i),
            live=jnp.where(fin, load, c.live),
            nxt=c.nxt + jnp.sum(fin),
            out=c.out.at[dst].set(y_new, mode="drop"),
            its=c.its.at[dst].set(i, mode="drop"),
        )

    res = jax.lax.while_loop(lambda c: jnp.any(c.live), body, init)
    return res.out, res.its
