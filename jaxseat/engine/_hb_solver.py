"""The harmonic-balance solver object: its fields are the settings of the balance (the solve, its
sweeps and its continuation read them), its methods the engine's solver interface."""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp

from ._harmonic_balance import BalanceSettings, harmonic_balance, masked_orbit
from ._hb_continuation import hb_continuation
from ._hb_sweep import hb_chain, hb_continuation_grid, hb_independent_grid
from ._progress import report_step
from ._solution import Solution
from ._solvers import SteadyStateSolver, direction_labels


class HarmonicBalance(BalanceSettings, SteadyStateSolver):
    """Harmonic balance as a steady-state solver: Newton on the Fourier coefficients of the orbit
    (``harmonic_balance``). Its fields are its settings (static: changing one recompiles).
    Batches (``sweep``, ``grid``) are multi-pass: every point once with a short Newton budget,
    then only the failed or unverified points re-solved in compacted chunks. Its ``Solution.stats``
    are those of ``harmonic_balance``; in a batch with ``refine`` every point's ``state_coeffs``
    are zero-padded to 2H (``harmonics_used`` tells each point's H).

    Attributes:
        harmonics: H, harmonics of the state kept (1..H plus the mean); ≥ the output harmonics.
        samples: N, time samples per period of the AFT evaluation; > 2H (more reduces aliasing of
            the nonlinear forces, e.g. at foam lift-off).
        tol: Newton stops when, for every state, |R| or the Newton correction is at most
            tol·|Y − Y_eq| + atol (atol of the steady-state settings, state units), with tol
            raised to 100·ε of the float type if below.
        max_iterations: Newton iterations at most (each one Jacobian, N·n tangents).
        verify: integrate one period from the orbit's phase-0 state for ``period_defect``.
        floquet: "monodromy" (one forward-mode period with n tangents, the shooting code; exact),
            "hill" (eigenvalues of the balance's Jacobian, the n with the smallest imaginary part;
            no integration, but an eigenproblem of size n(2H+1)) or "none" (NaN).
        line_search: most step halvings of the backtracking line search per iteration.
        retry: a start from a neighbour's orbit (sweeps) that fails or lands on an unstable orbit
            is retried from the static equilibrium (the linear response).
        homotopy: if the solve still fails or lands on a saddle (sign det J < 0, the middle
            branch between two folds), it is repeated as an amplitude homotopy over this many
            levels (accel·j/L, each started from the last), then as a frequency homotopy
            (f/2 → f); 0 disables both.
        defect_tol: a converged orbit whose ``period_defect`` exceeds this (or whose verification
            period fails) gets Status.HB_UNVERIFIED: too few harmonics for it (raise harmonics).
        verify_max_steps: step limit of the one verification / monodromy period (a truncation
            artefact deep in the stiff foam range that needs more is flagged, instead of holding
            up a vmapped batch).
        first_pass_iterations: batch sweeps (``independent``) first solve every point with this
            many Newton iterations and no retries, then re-solve only the failed or unverified
            points, in compacted chunks, with all of the above (see ``refine``).
        refine: in that second pass use 2H harmonics and 2N samples (adaptive truncation).
    """

    name: ClassVar[str] = "harmonic_balance"
    stats: ClassVar[tuple[str, ...]] = (
        "state_coeffs",
        "hb_residual",
        "top_harmonic",
        "harmonics_used",
        "period_defect",
        "multipliers",
        "floquet_max",
        "stable",
    )

    def point(self, model, drive, y0, settings, aux, continuing=False) -> Solution:
        """``harmonic_balance`` from the static equilibrium (``y0`` and ``continuing`` are not
        used: the balance starts from the linear response)."""
        del y0, continuing
        return masked_orbit(harmonic_balance(model, drive, settings, self, aux=aux))

    def chain(self, model, accel, freqs, settings, aux, report=None) -> Solution:
        """Over ``freqs`` in order, each orbit started from the last one's coefficients (with
        ``retry``, a failed or unstable start is retried from the equilibrium, then by the
        homotopies)."""
        return hb_chain(model, accel, freqs, settings, aux, self, report)

    def sweep(self, model, accel, freqs, settings, direction, progress=None) -> Solution:
        """The batch of one model (``grid``): the same multi-pass solve."""
        one = jax.tree.map(lambda x: x[None] if eqx.is_array(x) else x, model)
        out = self.grid(one, jnp.asarray(accel)[None], freqs, settings, direction, progress)
        return jax.tree.map(lambda x: x[0], out)

    def grid(self, models, accels, freqs, settings, direction, progress=None) -> Solution:
        """The multi-pass batch (first pass, then the failed points in compacted chunks, at 2H
        with ``refine``), compacted over the whole grid."""
        if direction == "independent":
            return hb_independent_grid(models, accels, freqs, settings, self)
        labels = direction_labels(direction)
        report = lambda i: report_step(progress, i)  # noqa: E731
        return hb_continuation_grid(models, accels, freqs, settings, labels, self, report)

    def branch(self, model, accel, f_start, f_end, settings, cont):
        return hb_continuation(model, accel, f_start, f_end, settings, cont, self)
