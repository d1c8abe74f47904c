"""The harmonic-balance solver object and the public ``harmonic_balance``: the solver's fields
are the settings of the balance (the solve, its sweeps and its continuation read them by
attribute), its methods the engine's solver interface. A new setting is one field here."""

from __future__ import annotations

from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float, Int

from ._fields import at_least, check_settings, setting
from ._harmonic_balance import FLOQUET_METHODS, balance_solve, masked_orbit
from ._hb_continuation import hb_continuation
from ._hb_sweep import hb_chain, hb_continuation_grid, hb_independent_grid
from ._model import Harmonic, SteadyStateModel
from ._progress import report_step
from ._solution import Solution
from ._solvers import SteadyStateSolver, direction_labels
from ._steady_state import SteadyStateSettings


class HarmonicBalance(SteadyStateSolver):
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

    harmonics: int = setting(8, "", ">= 1", at_least(1), "harmonics H of the state's Fourier series")
    samples: int = setting(64, "per period", ">= 4", at_least(4), "time samples N per period (N > 2H)")
    tol: float = setting(1e-9, "relative", "> 0", lambda x: x > 0, "Newton tolerance on the balance residual")
    max_iterations: int = setting(30, "", ">= 1", at_least(1), "Newton iterations per attempt")
    verify: bool = setting(True, "", doc="integrate one period from each orbit (period_defect)")
    floquet: str = setting(
        "monodromy",
        "",
        f"one of {FLOQUET_METHODS}",
        lambda s: s in FLOQUET_METHODS,
        "Floquet multipliers: one monodromy period, Hill's eigenvalues, or none",
    )
    line_search: int = setting(
        8, "halvings", ">= 0", at_least(0), "step halvings of the line search per iteration"
    )
    retry: bool = setting(True, "", doc="sweeps: retry a failed or unstable warm start from equilibrium")
    homotopy: int = setting(4, "levels", ">= 0", at_least(0), "levels of each fallback homotopy (0: none)")
    defect_tol: float = setting(
        1e-3, "relative", "> 0", lambda x: x > 0, "largest period_defect of a trusted orbit (else status 6)"
    )
    verify_max_steps: int = setting(
        4096, "steps", ">= 1", at_least(1), "step limit of the verification / monodromy period"
    )
    first_pass_iterations: int = setting(
        12, "", ">= 1", at_least(1), "Newton iterations of a batch's first pass (no retries)"
    )
    refine: bool = setting(True, "", doc="second pass of a batch at 2H harmonics and 2N samples")

    def __check_init__(self):
        check_settings(self, "harmonic_balance")
        if self.samples <= 2 * self.harmonics:
            raise ValueError(
                f"harmonic_balance.samples = {self.samples} must exceed 2*harmonics = "
                f"{2 * self.harmonics} (Nyquist); raise samples or lower harmonics"
            )

    def point(self, model, drive, y0, settings, aux, continuing=False) -> Solution:
        """``harmonic_balance`` from the static equilibrium (``y0`` and ``continuing`` are not
        used: the balance starts from the linear response)."""
        del y0, continuing
        return masked_orbit(balance_solve(model, drive, settings, self, aux=aux))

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


def harmonic_balance(
    model: SteadyStateModel,
    drive: Harmonic,
    settings: SteadyStateSettings | None = None,
    hb: "HarmonicBalance | None" = None,
    *,
    aux=None,
    start: Float[Array, "M n"] | None = None,
    iterations: Int[ArrayLike, ""] | None = None,
    attempts: Int[ArrayLike, ""] | None = None,
) -> Solution:
    """Periodic orbit of ``model`` under ``drive`` by harmonic balance (pure JAX, vmappable).

    Args:
        settings: output harmonics (``settings.harmonics`` ≤ ``hb.harmonics``), the integrator's
            tolerances for the Floquet / verification solves, and ``atol``, the absolute floor of
            the state sizes in the residual measure (state units).
        hb: the balance's settings, a ``HarmonicBalance`` solver (default ``HarmonicBalance()``).
        start: state coefficients (2H+1, n) to start Newton from (e.g. a neighbour's
            ``state_coeffs``); default the static equilibrium, whose first Newton step is the
            linear response. With ``hb.retry`` a failed or unstable result from ``start`` is
            retried from the equilibrium.
        iterations: Newton iterations per attempt at most, in place of ``hb.max_iterations``;
            a traced value, so one compiled program serves several budgets (the sweeps' quick
            and full re-solves).
        attempts: attempts of the retry schedule (start, equilibrium, homotopy levels) at
            most, in place of the whole schedule; traced, as ``iterations``.

    Returns a ``Solution`` (``y0`` the orbit's state at excitation phase 0, ``iterations`` the
    Newton iterations of all attempts, ``converged`` the test of ``hb.tol``, ``status``
    Status.OK, HB_NOT_CONVERGED, HB_UNVERIFIED or NONFINITE, ``steps`` the integrator steps of
    the verification / Floquet period, ``diagnostics`` over the orbit's samples) with ``stats``:

    - ``state_coeffs``: real Fourier coefficients (2H+1, n) of the balance's variables (the
      state less the model's ``rate_offset``): mean, cos 1..H, sin 1..H in phase time ωt (a warm
      start for the next frequency);
    - ``hb_residual``: relative residual of the balance (module docstring);
    - ``top_harmonic``: |harmonic H| / |orbit| of the state, largest over states (truncation);
    - ``harmonics_used``: H;
    - ``period_defect``: max over states of |Φ_T(y₀) − y₀| / (range of the state on the orbit +
      atol), NaN without ``hb.verify``;
    - ``multipliers``, ``floquet_max``, ``stable``: Floquet multipliers (n,), the largest modulus
      and whether it is ≤ 1 + 1e-9 (NaN / False with ``floquet = "none"``).

    Differentiable in the model and drive (implicit function theorem, module docstring).
    """
    settings = SteadyStateSettings() if settings is None else settings
    hb = HarmonicBalance() if hb is None else hb
    return balance_solve(
        model, drive, settings, hb, aux=aux, start=start, iterations=iterations, attempts=attempts
    )
