"""The spectral shortcut of a ride: the model linearized about its static equilibrium.

For small floor motion the model is ``ẏ = A y + B a`` with ``a`` the floor acceleration along one
axis (``"z"`` vertical, the column of z̈; ``"x"`` fore-aft, of ẍ_b, for models whose ``base_axes``
hold it), an output ``o = C y + D a``, and the absolute acceleration at a position output per unit
floor acceleration is ``T(f) = s² C (sI − A)⁻¹ B + r`` with ``s = 2πif`` and ``r = 1`` for an output
measured relative to the moving base along the excitation (0 otherwise). With a floor PSD ``G(f)``
the weighted r.m.s. ratio (SEAT) is ``√(∫|W T|² G df / ∫|W|² G df)``; nothing is integrated in
time. The apparent mass is the force output per unit base acceleration, ``C (sI − A)⁻¹ B + D``.

The solves are plain-JAX LU (``jaxseat.engine.solve_small``), not ``jnp.linalg.solve``: vmapped over
frequencies, that is a batched LAPACK call spread over XLA's thread pool, and two of them at once
(an apparent mass and a SEAT in one program) deadlocked a 2-core CPU.
"""

from __future__ import annotations

import functools
import inspect

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Complex, Float

from ..comfort import spectral_seat_value
from ..engine import SteadyStateModel, solve_small

AXES = ("z", "x")


class ConstantDrive(eqx.Module):
    """Constant base accelerations (m/s²): the input through which a model is linearized.

    Attributes:
        accel: vertical base acceleration z̈ (m/s²).
        accel_x: fore-aft base acceleration ẍ_b (m/s²); the Python number 0 (the default) is a
            known zero, which the seat skips (the vertical program stays the one it always was).
    """

    accel: Float[Array, ""]
    accel_x: Float[Array, ""] | float = 0.0

    def acceleration(self, t) -> Array:
        return self.accel + 0.0 * jnp.asarray(t)

    def acceleration_x(self, t) -> Array | float:
        if isinstance(self.accel_x, int | float):
            return self.accel_x
        return self.accel_x + 0.0 * jnp.asarray(t)


def compiled_at_equilibrium(fn):
    """``fn(model, ..., aux=None, ...)`` compiled (``eqx.filter_jit``), its ``aux`` resolved first
    by ``model.prepare()``: outside jit a model without a static equilibrium raises there (the
    seat's ``EquilibriumError``, in config keys) instead of the compiled program returning NaN;
    inside a user's jit or vmap, ``prepare`` gives NaN at such a point as it does everywhere."""
    jitted = eqx.filter_jit(fn)
    signature = inspect.signature(fn)

    @functools.wraps(fn)
    def run(*args, **kwargs):
        bound = signature.bind(*args, **kwargs)
        if bound.arguments.get("aux") is None:
            bound.arguments["aux"] = bound.arguments["model"].prepare()
        return jitted(*bound.args, **bound.kwargs)

    return run


def _check_axis(model: SteadyStateModel, axis: str) -> None:
    if axis not in AXES:
        raise ValueError(f"axis = {axis!r}; choose one of {AXES} (vertical, fore-aft)")
    if axis not in model.base_axes:
        raise ValueError(
            f"axis = {axis!r}: {type(model).__name__} has no response to a base acceleration along "
            f"{axis} (its base_axes are {model.base_axes}); use axis = 'z'"
        )


def _drive(axis: str, a) -> ConstantDrive:
    return ConstantDrive(a) if axis == "z" else ConstantDrive(jnp.zeros_like(a), a)


def linearization(model: SteadyStateModel, picks: tuple[int, ...], aux=None, axis: str = "z"):
    """(A, B, C) of ``model`` about its static equilibrium: state matrix, floor-acceleration input
    column along ``axis`` ("z" vertical, "x" fore-aft; per m/s²) and the rows of the outputs
    ``picks`` (output units per state unit)."""
    _check_axis(model, axis)
    aux = model.prepare() if aux is None else aux
    y0 = model.initial_state(aux)
    zero = jnp.zeros((), y0.dtype)

    def f(y, a):
        return model.vector_field(zero, y, ConstantDrive(a), aux)

    a_mat = jax.jacfwd(f, 0)(y0, zero)
    if axis == "z":
        b_vec = jax.jacfwd(f, 1)(y0, zero)
    else:
        b_vec = jax.jacfwd(lambda a: model.vector_field(zero, y0, _drive(axis, a), aux))(zero)
    idx = jnp.asarray(picks)
    c_mat = jax.jacfwd(lambda y: model.outputs(zero, y, ConstantDrive(zero), aux)[idx])(y0)
    return a_mat, b_vec, c_mat


def feedthrough(model: SteadyStateModel, picks: tuple[int, ...], aux=None, axis: str = "z") -> Array:
    """D: the direct dependence of the outputs ``picks`` on the base acceleration along ``axis``
    at equilibrium (output units per m/s²; nonzero for forces, zero for positions)."""
    _check_axis(model, axis)
    aux = model.prepare() if aux is None else aux
    y0 = model.initial_state(aux)
    zero = jnp.zeros((), y0.dtype)
    idx = jnp.asarray(picks)
    return jax.jacfwd(lambda a: model.outputs(zero, y0, _drive(axis, a), aux)[idx])(zero)


def response_rows(model: SteadyStateModel, s, picks: tuple[int, ...], aux, axis: str = "z") -> Array:
    """``C (sI − A)⁻¹ B`` of the outputs ``picks`` at the complex frequencies ``s`` (rad/s), (k, F):
    each output per unit base acceleration along ``axis``, without the feedthrough ``D``; one
    linearization and one solve per frequency serve every pick."""
    a_mat, b_vec, c_mat = linearization(model, picks, aux, axis)
    eye = jnp.eye(a_mat.shape[0], dtype=complex)

    def one(sk):
        return c_mat @ solve_small(sk * eye - a_mat, b_vec.astype(complex))

    return jax.vmap(one)(s).T


@compiled_at_equilibrium
def apparent_mass(
    model: SteadyStateModel, f_hz: Float[ArrayLike, " F"], axis: str = "z", aux=None
) -> Complex[Array, " F"]:
    """Linear apparent mass (kg) along ``axis`` about the static equilibrium: the force of the
    supports on the body per unit base acceleration, ``C (sI − A)⁻¹ B + D`` of the output
    ``force_z`` (vertical) or ``force_x`` (fore-aft), complex, phase relative to the base
    acceleration. At 0 Hz everything moves with the base and it is the supported mass.

    Args:
        model: any model with a ``force_z`` (or ``force_x``) output, e.g. ``SeatOccupant()``.
        f_hz: frequencies (Hz).
        axis: "z" (vertical) or "x" (fore-aft, for models whose ``base_axes`` hold it).
        aux: the model's ``prepare()`` (its static equilibrium); computed when left out.
    """
    name = f"force_{axis}"
    _check_axis(model, axis)
    if name not in model.output_names:
        raise ValueError(f"apparent_mass: {type(model).__name__} has no output {name!r}")
    pick = (model.output_names.index(name),)
    d = feedthrough(model, pick, aux, axis)[0]
    f = jnp.asarray(f_hz, dtype=float)
    return response_rows(model, 2j * jnp.pi * f, pick, aux, axis)[0] + d


@compiled_at_equilibrium
def transmissibility(
    model: SteadyStateModel,
    f_hz: Float[ArrayLike, " F"],
    picks: tuple[int, ...],
    relative: Float[ArrayLike, " k"],
    aux=None,
    method: str = "solve",
    axis: str = "z",
) -> Complex[Array, "k F"]:
    """Absolute-acceleration transmissibility ``T(f)`` (1) of the outputs ``picks`` from the floor's
    acceleration along ``axis`` ("z" vertical, "x" fore-aft), about the static equilibrium;
    ``relative`` adds 1 per output (0/1: the output is measured relative to the base along it).

    ``method="solve"`` solves ``(sI − A) x = B`` at every frequency (differentiable in both modes);
    ``"modal"`` diagonalizes ``A`` once, ``T = s² Σⱼ (C vⱼ)(wⱼ B) / (s − λⱼ) + r``, and costs one
    eigendecomposition plus ``O(n)`` per frequency (its derivative needs distinct eigenvalues: use
    it to evaluate, not to differentiate).

    Args:
        model: any model (e.g. ``SeatOccupant()``); its outputs are ``model.output_names``.
        f_hz: frequencies (Hz); at 0 Hz the result is ``relative``.
        picks: indices into ``model.output_names`` of the position outputs to transmit to (e.g.
            ``(model.output_names.index("hip_z"),)``).
        relative: one value per pick, 1 where that output is measured relative to the moving base
            along ``axis`` (the seat's ``hip_z``, ``neck_z``), 0 where it is absolute.
        aux: the model's ``prepare()`` (its static equilibrium); computed when left out.
        method: "solve" or "modal" (above).
        axis: "z" (vertical) or "x" (fore-aft).

    Returns:
        (k, F) complex, absolute acceleration of each picked output per unit floor acceleration.
    """
    if method not in ("solve", "modal"):
        raise ValueError(f"transmissibility: method {method!r}, use 'solve' or 'modal'")
    rel = jnp.asarray(relative, dtype=float)
    f = jnp.asarray(f_hz, dtype=float)
    s = 2j * jnp.pi * jnp.where(f > 0, f, 1.0)  # at 0 Hz (singular A: inert states) T = r
    if method == "modal":
        a_mat, b_vec, c_mat = linearization(model, picks, aux, axis)
        lam, vec = jnp.linalg.eig(a_mat)
        left = c_mat.astype(complex) @ vec  # (k, n)
        right = solve_small(vec, b_vec.astype(complex))  # (n,)
        t = (s**2)[None] * ((left * right[None]) @ (1.0 / (s[None] - lam[:, None])))
    else:
        t = s**2 * response_rows(model, s, picks, aux, axis)
    return jnp.where(f[None] > 0, t + rel[:, None], rel[:, None] + 0j)


@compiled_at_equilibrium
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
    from the linearized transmissibility (``method``: see ``transmissibility``; ``"solve"`` is
    differentiable with respect to the model's fields).

    Args:
        model: as in ``transmissibility``.
        f_hz: uniform frequencies (Hz): the sums stand for the integrals.
        psd: the floor's acceleration PSD on ``f_hz`` ((m/s²)²/Hz), e.g.
            ``jaxseat.comfort.input_spectrum("EM6", f_hz)``.
        pick: index into ``model.output_names`` of the seat-surface output (the seat's ``hip_z``).
        relative: 1 when that output is measured relative to the base (0: absolute).
        name: the frequency weighting (``jaxseat.comfort.WEIGHTINGS``; Wk for vertical seat motion).
        aux: the model's ``prepare()`` (its static equilibrium); computed when left out.
        method: "solve" (differentiable) or "modal".
    """
    t = transmissibility(model, f_hz, (pick,), jnp.asarray([relative]), aux, method)[0]
    return spectral_seat_value(t, f_hz, psd, name)


def linear_ride_response(
    model: SteadyStateModel,
    floor: Float[Array, " n"],
    fs: float,
    picks,
    relative,
    aux=None,
    floor_x: Float[Array, " n"] | None = None,
    relative_x=None,
) -> Float[Array, "k n"]:
    """Periodic steady response (absolute accelerations, m/s²) of the linearized model to the
    ``n``-sample floor record ``floor`` (vertical, m/s², taken as one period), bin by bin; with
    ``floor_x`` the fore-aft record adds its response (``relative_x``: 1 per output measured
    relative to the base fore-aft). The transmissibility is the modal form (one eigendecomposition:
    memory O(n·k); a solve per bin would hold an n_state² system per bin, 72 GB for 32 seat records of
    60 s at 1 kHz)."""
    n = floor.shape[-1]
    f = jnp.arange(n // 2 + 1) * (fs / n)

    def part(rec, rel, axis):
        t = transmissibility(model, f, picks, rel, aux, method="modal", axis=axis)
        if n % 2 == 0:
            t = t.at[:, -1].set(jnp.real(t[:, -1]))
        return jnp.fft.rfft(rec)[None] * t

    spec = part(floor, relative, "z")
    if floor_x is not None:
        rel_x = jnp.zeros(len(picks)) if relative_x is None else relative_x
        spec = spec + part(floor_x, rel_x, "x")
    return jnp.fft.irfft(spec, n=n)
