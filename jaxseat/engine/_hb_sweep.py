"""Harmonic-balance sweeps and grids (what ``HarmonicBalance.sweep`` and ``grid`` run).

Batches are multi-pass, because under ``vmap`` a while loop costs its slowest lane: a hard point
(retries, homotopies, more harmonics) would make every point of the batch pay for it.

1. Every point once, with at most ``hb.first_pass_iterations`` Newton iterations and no retries
   (``independent``), or as the warm-started chain with retries (``up`` / ``down``).
2. The points that failed are gathered, unconverged ones first, and re-solved in chunks in a
   while loop; a chunk costs its own slowest lane only, and a grid with no failures pays for none.
   Each stage is first quick (the first pass's iteration limit, no retries), then, only where
   that failed, with all retries and homotopies; both phases in chunks of 1/16 of the grid, at
   most 4 lanes on one CPU device and 64 elsewhere (``_stage_lanes``), through one compiled
   solve whose budget is a traced value:

   - stage 1 (``independent`` only), at H: the unconverged points, started from the converged
     point of the same row nearest in frequency (``neighbour_starts``), as a sweep would;
   - stage 2, with ``hb.refine`` at 2H harmonics and 2N samples: the points still not trusted
     (mostly converged orbits over ``hb.defect_tol`` in their period check, i.e. truncation),
     from their own coefficients, zero-padded.

   Up/down sweeps (``hb_continuation_grid``) use the quick stage 2 for the points that
   failed their period check, from their own orbit, and for those that did not converge in
   their chain, from their nearest converged neighbour (their full retries are part of the
   chain).

A second-pass result replaces the first unless it is worse (the first was converged and the
second is not). A grid (``hb_independent_grid``) is compacted as a whole, not per model.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp

from ._harmonic_balance import balance_solve, equilibrium_coeffs, masked_orbit
from ._hb_form import balance_problem
from ._hb_queue import queued_newton
from ._model import Harmonic, SteadyStateModel
from ._results import Status
from ._solution import Solution


def balance_equilibrium(model: SteadyStateModel, aux) -> jax.Array:
    """The static equilibrium in the balance's variables (``aux`` the model's own)."""
    form, aux_b = balance_problem(model, aux)
    return form.initial_state(aux_b)


def pad_harmonics(y: jax.Array, harmonics: int) -> jax.Array:
    """State coefficients (2h+1, n) zero-padded to ``harmonics`` ≥ h: (2·harmonics+1, n)."""
    h = (y.shape[0] - 1) // 2
    out = jnp.zeros((2 * harmonics + 1, y.shape[1]), y.dtype).at[: h + 1].set(y[: h + 1])
    return out.at[1 + harmonics : 1 + harmonics + h].set(y[1 + h :])


def pad_solutions(sol: Solution, harmonics: int) -> Solution:
    """A batch of ``Solution``s (one leading lane axis) with ``stats["state_coeffs"]``
    zero-padded to ``harmonics`` (the same orbits), to share a batch with re-solves at 2H."""
    padded = jax.vmap(lambda y: pad_harmonics(y, harmonics))(sol.stats["state_coeffs"])
    return dataclasses.replace(sol, stats=dict(sol.stats, state_coeffs=padded))


def second_pass_settings(hb):
    """The settings of the second pass (``hb`` with 2H, 2N if ``hb.refine``)."""
    if not hb.refine:
        return hb
    return dataclasses.replace(hb, harmonics=2 * hb.harmonics, samples=2 * hb.samples)


def _better(first: Solution, second: Solution) -> jax.Array:
    """Per point: keep the second-pass result (unless it lost a converged first result)."""
    return _converged(second.status) | ~_converged(first.status)


def _converged(status: jax.Array) -> jax.Array:
    """Newton converged (status OK, or converged but over ``defect_tol``)."""
    return (status == Status.OK) | (status == Status.HB_UNVERIFIED)


def redo_points(solve_one, args, starts, first, redo, chunk: int, phases=(True, False)):
    """Re-solve the lanes where ``redo(result)`` holds, in compacted chunks of ``chunk`` lanes, once
    per phase (module docstring): ``solve_one(*lane_args, start, quick)`` → Solution with
    ``quick`` a traced bool (``phases``: quick first, then the full retries where that failed;
    the solve is traced once for all phases), ``first`` the Solutions of every lane (their
    ``state_coeffs`` of the re-solve's shape: ``pad_solutions``), ``args`` arrays with a leading
    lane axis, ``starts`` each lane's start coefficients. Unconverged lanes go first, so the slow ones
    (homotopies) share chunks and the quick ones (converged at H, refined at 2H) too."""
    n = first.status.shape[0]
    k = chunk
    quick_of = jnp.asarray(phases)
    pad = jnp.zeros((-n) % k, jnp.int32)

    def phase(p, out):
        mask = redo(out)
        key = jnp.where(mask, jnp.where(_converged(out.status), 1, 0), 2)
        order = jnp.concatenate([jnp.argsort(key, stable=True).astype(jnp.int32), pad])
        count = jnp.sum(mask)

        def body(c):
            j, out = c
            pos = j * k + jnp.arange(k)
            sel = order[pos]
            quick = jnp.broadcast_to(quick_of[p], (k,))
            new = jax.vmap(solve_one)(*(a[sel] for a in args), starts[sel], quick)
            old = jax.tree.map(lambda x: x[sel], out)
            use = (pos < count) & _better(old, new)

            def put(o, nw, ol):
                m = use.reshape((k,) + (1,) * (nw.ndim - 1))
                return o.at[sel].set(jnp.where(m, nw, ol))

            return j + 1, jax.tree.map(put, out, new, old)

        return jax.lax.while_loop(lambda c: c[0] * k < count, body, (jnp.asarray(0), out))[1]

    return jax.lax.fori_loop(0, len(phases), phase, first)


def neighbour_starts(coeffs, status, freqs):
    """Per point of a (batch, freq) grid: the state coefficients of the converged point of the same
    row nearest in frequency (its own where it converged, or where no point of its row did). An
    independent point that failed from the linear response (e.g. in a fold's hysteresis range)
    is retried from there first: a warm start as in a sweep, at no extra solve."""
    conv = _converged(status)
    nf = freqs.shape[0]
    order = jnp.argsort(freqs)
    fs, cs = freqs[order], conv[:, order]
    pos = jnp.arange(nf)
    prev = jax.lax.cummax(jnp.where(cs, pos, -1), axis=1)
    nxt = jax.lax.cummin(jnp.where(cs, pos, nf), axis=1, reverse=True)
    d_prev = jnp.where(prev >= 0, fs[pos] - fs[jnp.clip(prev, 0)], jnp.inf)
    d_next = jnp.where(nxt < nf, fs[jnp.clip(nxt, None, nf - 1)] - fs[pos], jnp.inf)
    pick = jnp.where(d_prev <= d_next, prev, nxt)
    pick = jnp.where(jnp.isfinite(jnp.minimum(d_prev, d_next)), pick, pos)  # no converged point
    src = jnp.zeros_like(order).at[order].set(pos)  # grid position -> sorted position
    chosen = order[jnp.take_along_axis(pick, src[None, :].repeat(pick.shape[0], 0), axis=1)]
    return jnp.take_along_axis(coeffs, chosen[:, :, None, None], axis=1)


def _member(tree, k):
    """Member ``k`` (may be traced) of a batched pytree (models, auxes): every array leaf
    indexed along its leading axis, the rest (static fields) as they are."""
    return jax.tree.map(lambda x: x[k] if eqx.is_array(x) else x, tree)


def _lane_solver(solver, models, auxes, accels, per: int):
    """``solver`` (a ``_stage_solver``) as ``one(i, freq, start, quick)`` for lane i of a
    flattened grid whose rows hold ``per`` lanes each: row i // per's model, aux and level."""

    def one(i, f, y_s, quick):
        model, aux = _member((models, auxes), i // per)
        return solver(model, aux, accels[i // per], f, y_s, quick)

    return one


def _first_pass_settings(hb):
    it = min(hb.max_iterations, hb.first_pass_iterations)
    return dataclasses.replace(hb, retry=False, homotopy=0, max_iterations=it)


def _stage_solver(settings, hb, refine: bool = True):
    """solve_one(model, aux, accel, freq, start, quick) → Solution of a re-solve stage: at 2H
    and 2N where ``refine`` and ``hb.refine``; with ``quick`` (traced) one attempt of the first
    pass's iteration limit, else all retries and homotopies."""
    hb2 = second_pass_settings(hb) if refine else hb
    it1 = _first_pass_settings(hb2).max_iterations

    def one(model, aux, accel, f, y_s, quick):
        y_eq = equilibrium_coeffs(balance_equilibrium(model, aux), hb2.harmonics)
        y_s = pad_harmonics(y_s, hb2.harmonics)
        y_s = jnp.where(jnp.all(jnp.isfinite(y_s)), y_s, y_eq)
        o = balance_solve(
            model,
            Harmonic(f, accel),
            settings,
            hb2,
            aux=aux,
            start=y_s,
            iterations=jnp.where(quick, it1, hb2.max_iterations),
            attempts=jnp.where(quick, 1, 1 << 20),  # 1, or the whole schedule
        )
        return masked_orbit(o)

    return one


CACHE_LANES = 256  # lanes per first-pass batch on one CPU device (see _map_rows)


def _map_rows(fn, xs, rows: int, per_row: int):
    """``jax.vmap(fn)(*xs)`` over the rows of a grid; on a single CPU device in batches of about
    ``CACHE_LANES`` lanes (``lax.map``), whose Newton working set stays in cache: the vmap of
    all 10⁴ foam-block lanes at once streamed every elimination step through memory (1.9 s against
    1.1 s per Newton iteration). Accelerators and sharded runs keep the one wide vmap."""
    if not _batched(rows, per_row):
        return jax.vmap(fn)(*xs)
    batch = max(1, CACHE_LANES // per_row)
    return jax.lax.map(lambda x: fn(*x), xs, batch_size=batch)


def _single_cpu() -> bool:
    """Whether the computation runs on one CPU device (no accelerator, no sharding)."""
    return jax.default_backend() == "cpu" and jax.device_count() == 1


def _batched(rows: int, per_row: int) -> bool:
    """Whether a grid's rows are split into cache-sized batches: on one CPU device, where the grid
    has more rows than fit ``CACHE_LANES`` lanes."""
    return _single_cpu() and rows > max(1, CACHE_LANES // per_row)


def _stage_lanes(n: int) -> int:
    """Lanes per re-solve chunk for a grid of ``n`` points: 1/16 of it, at most 4 on one CPU
    device, 64 elsewhere. A chunk runs as long as its slowest lane (the full retries: up to 10
    attempts of ``max_iterations``; the quick phase: 2 to 12 iterations), and on a CPU the cost
    is per lane. On the foam-block 10⁴ grid the whole independent sweep took 21.5 s with chunks
    of 256 lanes (quick) and 8 (full), and with one width for both 18.2 s (8 lanes), 15.2 s (4),
    16.8 s (2), the same points in every status. One width for the two phases lets them share
    one compiled solve."""
    return max(1, min(4 if _single_cpu() else 64, n // 16))


def _first_pass(models, auxes, accels, freqs, settings, hb1):
    """Every point of the grid from the equilibrium with the first pass's settings: Solutions,
    leading dims (row, freq). On one CPU device with more points than a
    cache batch, Newton runs as a work queue (``queued_newton``)
    for all but the last iteration, and the solve from its iterates (``max_iterations`` 1)
    takes that iteration and everything after it: the same iterates, so the same results, as
    the solve from the equilibrium, without a batch waiting for its slowest point (a point whose
    iterate turned non-finite in the queue keeps Status.NONFINITE)."""
    b, nf = accels.shape[0], freqs.shape[0]
    queue = _batched(b, nf) and hb1.max_iterations >= 2
    forms, starts = models, None
    if queue:  # the solve from the queue's iterates takes the forms and auxes prepared for it
        forms, auxes = jax.vmap(balance_problem)(models, auxes)
        y_eqs = jax.vmap(lambda f, a: f.initial_state(a))(forms, auxes)
        hb_q = dataclasses.replace(hb1, max_iterations=hb1.max_iterations - 1)
        ys, its = queued_newton(forms, auxes, y_eqs, accels, freqs, settings, hb_q, CACHE_LANES)
        starts = ys.reshape((b, nf) + ys.shape[1:])
        hb1 = dataclasses.replace(hb1, max_iterations=1)

    def row(model, aux, accel, starts_row):
        def point(f, y_s):
            o = balance_solve(model, Harmonic(f, accel), settings, hb1, aux=aux, start=y_s)
            return masked_orbit(o)

        return jax.vmap(point)(freqs, starts_row)

    first = _map_rows(row, (forms, auxes, accels, starts), b, nf)
    if queue:
        # The solve replaces a non-finite start by the equilibrium: keep the queue's verdict.
        lost = ~jnp.all(jnp.isfinite(starts), axis=(-2, -1))
        status = jnp.where(lost, Status.NONFINITE, first.status)
        iterations = first.iterations + its.reshape(b, nf)
        first = dataclasses.replace(
            first, iterations=iterations, status=status, converged=first.converged & ~lost
        )
    return first


def hb_independent_grid(models, accels, freqs, settings, hb):
    """Independent multi-pass sweep (module docstring) over a batch of models and levels, the second
    pass compacted over the whole (batch × frequency) grid (``sweep`` uses it with a batch of
    one). Leaves have leading dims (batch, direction = 1, freq)."""
    hb1 = _first_pass_settings(hb)

    b, nf = accels.shape[0], freqs.shape[0]
    auxes = jax.vmap(lambda m: m.prepare())(models)  # once per model, not per re-solved lane
    first = _first_pass(models, auxes, accels, freqs, settings, hb1)
    starts = neighbour_starts(first.stats["state_coeffs"], first.status, freqs)

    def flat(x):
        return x.reshape((b * nf,) + x.shape[2:])

    first, starts = jax.tree.map(flat, (first, starts))

    def lane(solver):
        return _lane_solver(solver, models, auxes, accels, nf)

    args = (jnp.arange(b * nf), jnp.tile(freqs, b))
    lanes = _stage_lanes(b * nf)
    # Stage 1, at H: the unconverged points from their nearest converged neighbour, quickly, then
    # what still fails with all retries.
    stage1 = lane(_stage_solver(settings, hb, refine=False))
    out = redo_points(stage1, args, starts, first, lambda o: ~_converged(o.status), lanes)
    if hb.refine:
        # Stage 2, at 2H: whatever is not trusted from its own coefficients (those of stage 1),
        # quickly, then with all retries (some orbits need 2H to converge at all, not only to
        # pass the period check).
        stage2 = lane(_stage_solver(settings, hb))
        coeffs = out.stats["state_coeffs"]
        out = pad_solutions(out, second_pass_settings(hb).harmonics)
        out = redo_points(stage2, args, coeffs, out, lambda o: o.status != Status.OK, lanes)
    return jax.tree.map(lambda x: x.reshape((b, 1, nf) + x.shape[1:]), out)


def hb_chain(model, accel, freqs, settings, aux, hb, report=None):
    """The first pass of an up/down sweep: over ``freqs`` in the given order, each orbit started
    from the previous one's state coefficients (a failed point restarts the next from the
    equilibrium). With ``hb.retry`` a start that fails or lands on a saddle (past a fold) is
    retried from the equilibrium and then by the homotopies, which land on a stable orbit as the
    physical sweep does. ``report(i)``, if given, is called inside the trace at step i. Returns
    the stacked Solutions."""
    y_const = equilibrium_coeffs(balance_equilibrium(model, aux), hb.harmonics)

    def step(y_start, xs):
        f, i = xs
        if report is not None:
            report(i)
        orbit = balance_solve(model, Harmonic(f, accel), settings, hb, aux=aux, start=y_start)
        nxt = jnp.where(orbit.converged, orbit.stats["state_coeffs"], y_const)
        return nxt, masked_orbit(orbit)

    _, out = jax.lax.scan(step, y_const, (freqs, jnp.arange(freqs.shape[0])))
    return out


def hb_continuation_grid(models, accels, freqs, settings, labels, hb, report=None) -> Solution:
    """Up/down sweeps (``labels``, e.g. ("up", "down")) over a batch of models and levels: the
    chains (``hb_chain``) vmapped over the batch and the directions, then the points not
    trusted re-solved quickly at 2H (``hb.refine``): those that failed their period check from
    their own orbit, those that did not converge from their nearest converged neighbour. The
    re-solve is compacted over the whole (batch × direction × frequency) grid, so it is batched
    once, not once per chain. Leaves have leading dims (batch, direction, freq), the
    frequency axis in the order of ``freqs``."""
    b, nd, nf = accels.shape[0], len(labels), freqs.shape[0]
    flip = [d == "down" for d in labels]
    stacked = jnp.stack([freqs[::-1] if fl else freqs for fl in flip])
    auxes = jax.vmap(lambda m: m.prepare())(models)

    def chain(i):  # one vmap over batch × direction (a nested vmap would batch the chain twice)
        model, aux = _member((models, auxes), i // nd)
        return hb_chain(model, accels[i // nd], stacked[i % nd], settings, aux, hb, report)

    def in_freq_order(x):  # (b·nd, nf, ...) -> (b, nd, nf, ...), down sweeps flipped back
        x = x.reshape((b, nd) + x.shape[1:])
        return jnp.stack([x[:, i, ::-1] if flip[i] else x[:, i] for i in range(nd)], 1)

    out = jax.tree.map(in_freq_order, jax.vmap(chain)(jnp.arange(b * nd)))
    if not hb.refine:
        return out
    per = nd * nf

    def flat(x):
        return x.reshape((b * per,) + x.shape[3:])

    # A point that failed in its chain (e.g. at a resonance where the softening response folds)
    # starts from its nearest converged neighbour, a converged one from its own orbit; quickly.
    coeffs = out.stats["state_coeffs"]
    starts = neighbour_starts(
        coeffs.reshape((b * nd, nf) + coeffs.shape[3:]), out.status.reshape(b * nd, nf), freqs
    ).reshape((b * per,) + coeffs.shape[3:])
    out = pad_solutions(jax.tree.map(flat, out), second_pass_settings(hb).harmonics)
    out = redo_points(
        _lane_solver(_stage_solver(settings, hb), models, auxes, accels, per),
        (jnp.arange(b * per), jnp.tile(freqs, b * nd)),
        starts,
        out,
        lambda o: o.status != Status.OK,
        _stage_lanes(b * per),
        phases=(True,),  # quick only: the chains had their retries (full ones cost 26 s, gained 0)
    )
    return jax.tree.map(lambda x: x.reshape((b, nd, nf) + x.shape[1:]), out)
