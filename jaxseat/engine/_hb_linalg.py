"""Linear algebra of harmonic balance: DFT matrices, the Jacobian from per-sample state Jacobians,
and its factorization (dense, or by block elimination for states y = (q, q̇, s)).

Jacobian. With A_j = ∂f/∂y at the N samples, the balance's Jacobian in phase time is
J = D ⊗ I − C/ω, C[k, l] = Σ_j P[k, j] E[j, l] A_j. Products of two harmonics k, l are harmonics
k ± l, so every block of C is a sum of two entries of the DFT of A_j up to harmonic 2H (exactly the
same sums as the dense contraction, at (4H + 2)·N instead of (2H + 1)²·N multiplications per
entry of A): C is gathered from Â_c[h] = Σ_j A_j cos(hτ_j)/N and Â_s[h] = Σ_j A_j sin(hτ_j)/N.

Block elimination. For y = (q, q̇, s) with dq/dt = q̇ (plus, in the balance's variables, a
function of q: ``jaxseat.engine._hb_form``) and a diagonal ∂ṡ/∂s (the model's
``state_structure``), the Newton system J Δ = −R is solved by eliminating the internal states per
state (n_s dense M × M blocks, M = 2H + 1) and the velocities through the kinematic rows
J_qq Δq − Δv/ω = −R_q (J_qq = D ⊗ I + C_qq), leaving one dense system of size M·n_q. Rows of J
that are identically zero (the mean of a state nothing drives) are pinned: that unknown gets no
step.

Saddle test (Hill). Each Floquet exponent ρ of the orbit gives the eigenvalues −(ρ/ω + ik),
k = −H..H, of J; complex ρ come in conjugate pairs and a real ρ contributes sign(−ρ) to det J.
So sign det J < 0 means an odd number of real positive exponents: the orbit is a saddle (the
middle branch between two folds). The sign comes free with the factorization: for the block
elimination det J = Π det(J_ss,i) · det(K_red) · ω^(−M·n_q) (scaling and the symmetric
reordering do not change it).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, Int

from ._dense import lu_factor, lu_solve


class Basis(eqx.Module):
    """Real DFT matrices for H harmonics and N samples; M = 2H + 1, coefficient order
    (mean, cos 1..H, sin 1..H).

    Attributes:
        E: (N, M) synthesis, y_j = E Y. P: (M, N) projection, P E = I for N > 2H.
        D: (M, M) phase-time derivative. tau: (N,) sample phases 2πj/N.
        F: (2(2H+1), N) DFT up to harmonic 2H (cos rows, then sin rows), divided by N.
        idx, coef: (2, M, M) the two DFT entries and their signs making each block of C.
    """

    E: Float[Array, "N M"]
    P: Float[Array, "M N"]
    D: Float[Array, "M M"]
    tau: Float[Array, " N"]
    F: Float[Array, "K N"]
    idx: Int[Array, "2 M M"]
    coef: Float[Array, "2 M M"]


def _gather_tables(h: int):
    """For C[k, l] = c₁ Â[i₁] + c₂ Â[i₂]: Â stacked as (Â_c[0..2H], Â_s[0..2H])."""
    m, n_c = 2 * h + 1, 2 * h + 1
    idx = np.zeros((2, m, m), np.int32)
    coef = np.zeros((2, m, m))

    def kind(r):  # (type, harmonic): 0 mean, 1 cos, 2 sin
        return (0, 0) if r == 0 else ((1, r) if r <= h else (2, r - h))

    def cos_(x):
        return abs(x), 1.0

    def sin_(x):
        return n_c + abs(x), float(np.sign(x))

    for r in range(m):
        for c in range(m):
            (tr, k), (tc, l) = kind(r), kind(c)
            w = 1.0 if tr == 0 else 2.0  # P rows carry 2/N for harmonics
            terms = {
                (0, 0): [(cos_(0), 1.0)],
                (0, 1): [(cos_(l), 1.0)],
                (0, 2): [(sin_(l), 1.0)],
                (1, 0): [(cos_(k), 1.0)],
                (2, 0): [(sin_(k), 1.0)],
                (1, 1): [(cos_(k - l), 0.5), (cos_(k + l), 0.5)],
                (1, 2): [(sin_(k + l), 0.5), (sin_(k - l), -0.5)],
                (2, 1): [(sin_(k + l), 0.5), (sin_(k - l), 0.5)],
                (2, 2): [(cos_(k - l), 0.5), (cos_(k + l), -0.5)],
            }[(tr, tc)]
            for t, ((i, sg), wt) in enumerate(terms):
                idx[t, r, c] = i
                coef[t, r, c] = w * wt * sg
    return idx, coef


def basis(harmonics: int, samples: int, dtype) -> Basis:
    """The DFT matrices (built in numpy: H and N are static)."""
    h, n = harmonics, samples
    tau = 2 * np.pi * np.arange(n) / n
    k = np.arange(1, h + 1)
    c, s = np.cos(np.outer(tau, k)), np.sin(np.outer(tau, k))
    e = np.concatenate([np.ones((n, 1)), c, s], axis=1)
    p = np.concatenate([np.ones((1, n)) / n, 2 * c.T / n, 2 * s.T / n], axis=0)
    d = np.zeros((2 * h + 1, 2 * h + 1))
    d[1 + np.arange(h), 1 + h + np.arange(h)] = k  # d/dτ (b_k sin kτ) = k b_k cos kτ
    d[1 + h + np.arange(h), 1 + np.arange(h)] = -k  # d/dτ (a_k cos kτ) = −k a_k sin kτ
    hh = np.arange(2 * h + 1)
    f = np.concatenate([np.cos(np.outer(hh, tau)), np.sin(np.outer(hh, tau))], axis=0) / n
    idx, coef = _gather_tables(h)
    arrs = [jnp.asarray(x, dtype) for x in (e, p, d, tau, f)]
    return Basis(*arrs, jnp.asarray(idx), jnp.asarray(coef, dtype))


def coupling(jac_s: Float[Array, "N n n"], b: Basis) -> Float[Array, "M M n n"]:
    """C[k, l] = Σ_j P[k, j] E[j, l] A_j from the DFT of the per-sample Jacobians."""
    n_s, n, _ = jac_s.shape
    ahat = (b.F @ jac_s.reshape(n_s, n * n)).reshape(-1, n, n)
    return b.coef[0][..., None, None] * ahat[b.idx[0]] + b.coef[1][..., None, None] * ahat[b.idx[1]]


def dense_jacobian(cpl: Float[Array, "M M n n"], b: Basis, omega) -> Float[Array, "Mn Mn"]:
    """The full J = D ⊗ I − C/ω over Y's row-major (M·n) layout."""
    m, _, n, _ = cpl.shape
    eye = jnp.eye(n, dtype=cpl.dtype)
    jac = b.D[:, :, None, None] * eye - cpl / omega
    return jac.transpose(0, 2, 1, 3).reshape(m * n, m * n)


def _pin(mat):
    """Identity on the diagonal of identically zero rows (square matrix)."""
    pin = jnp.all(mat == 0, axis=-1)
    return mat + jnp.eye(mat.shape[-1], dtype=mat.dtype) * pin[..., None, :].astype(mat.dtype), pin


def _flat(x):  # (M, M, a, b) -> (M·a, M·b) with (k, a), (l, b) order
    m, _, na, nb = x.shape
    return x.transpose(0, 2, 1, 3).reshape(m * na, m * nb)


def _lu_sign(lu) -> Array:
    """Sign of det of the matrix factorized by ``lu_factor``."""
    mat, _, sign = lu
    return sign * jnp.prod(jnp.sign(jnp.diagonal(mat)))


class Factorization(eqx.Module):
    """The Newton system's factorization from ``factor``: ``sign`` = sign det J and the LU
    factors of the path taken (the others None). Dense path: ``lu`` of S⁻¹ J S, ``sig`` = S.
    Structured path: ``lu_s`` per internal state, the elimination blocks ``x``, ``jvs``, ``kv``,
    ``jqq``, ``lu`` of the reduced kinematic system, and ``omega`` (rad/s)."""

    sign: Array
    lu: tuple
    sig: Array | None = None
    lu_s: tuple | None = None
    x: Array | None = None
    jvs: Array | None = None
    kv: Array | None = None
    jqq: Array | None = None
    omega: Array | None = None


def factor(cpl, b: Basis, omega, structure: tuple[int, int], sig) -> Factorization:
    """Factorize the Newton system. Dense path (structure (0, 0)): LU of S⁻¹ J S with S the state
    sizes ``sig`` (rows and columns on the same footing). Structured path: see module docstring.
    ``sign`` is sign det J (saddle test, module docstring)."""
    m, _, n, _ = cpl.shape
    nq, ns = structure
    if nq == 0:
        s = jnp.tile(sig, m)
        js, _ = _pin(dense_jacobian(cpl, b, omega) * s[None, :] / s[:, None])
        lu = lu_factor(js)
        return Factorization(sign=_lu_sign(lu), lu=lu, sig=sig)
    q, v, sl = slice(0, nq), slice(nq, 2 * nq), slice(2 * nq, n)
    c = -cpl / omega
    eye_m = jnp.eye(m, dtype=cpl.dtype)
    jvq, jvs = _flat(c[:, :, v, q]), _flat(c[:, :, v, sl])
    jvv = _flat(c[:, :, v, v]) + jnp.kron(b.D, jnp.eye(nq, dtype=cpl.dtype))
    # Kinematic rows: dq/dt = q̇ + d_q̇(q) (a velocity offset of the balance's variables, zero
    # for the physical state), so J_qq = D ⊗ I + C_qq and Δq̇ = ω (J_qq Δq + R_q).
    jqq = jnp.kron(b.D, jnp.eye(nq, dtype=cpl.dtype)) + _flat(c[:, :, q, q])
    # Internal states: one M × M block each (their mutual coupling is zero by the structure).
    diag = jnp.arange(ns)
    jss = b.D[None] + jnp.moveaxis(c[:, :, sl, sl][:, :, diag, diag], -1, 0)  # (ns, M, M)
    jsqv = jnp.moveaxis(c[:, :, sl, : 2 * nq], 2, 0).reshape(ns, m, m * 2 * nq)  # cols (l, b)
    rows = jnp.concatenate([jss, jsqv], axis=-1)
    pin = jnp.all(rows == 0, axis=-1)  # (ns, M)
    jss = jss + eye_m * pin[:, None, :].astype(jss.dtype)
    lu_s = jax.vmap(lu_factor)(jss)
    sign_s = jnp.prod(jax.vmap(_lu_sign)(lu_s))
    x = jax.vmap(lu_solve)(lu_s, jsqv).reshape(ns, m, m, 2 * nq)  # (i, k, l, b)
    # Jvs X: Jvs columns in (l', i) order; sum over the internal state i and its harmonic l'.
    jvs4 = jvs.reshape(m * nq, m, ns)
    jx = jnp.einsum("rki,iklb->rlb", jvs4, x)  # (M·nq, M, 2nq)
    kq = jvq - jx[:, :, :nq].reshape(m * nq, m * nq)
    kv = jvv - jx[:, :, nq:].reshape(m * nq, m * nq)
    kred = kq + omega * kv @ jqq
    lu = lu_factor(kred)
    sign = sign_s * _lu_sign(lu)
    return Factorization(sign=sign, lu=lu, lu_s=lu_s, x=x, jvs=jvs4, kv=kv, jqq=jqq, omega=omega)


def solve(
    fac: Factorization, r: Float[Array, "M n"], b: Basis, structure: tuple[int, int]
) -> Float[Array, "M n"]:
    """Newton step Δ with J Δ = −R, from ``factor``'s factorization."""
    m, n = r.shape
    nq, ns = structure
    if nq == 0:
        sig = fac.sig
        return lu_solve(fac.lu, -(r / sig).ravel()).reshape(m, n) * sig
    omega = fac.omega
    rq, rv, rs = r[:, :nq], r[:, nq : 2 * nq], r[:, 2 * nq :]
    zs = jax.vmap(lu_solve)(fac.lu_s, rs.T)  # (ns, M)
    rv_hat = rv.ravel() - jnp.einsum("rki,ik->r", fac.jvs, zs)
    rhs = -rv_hat - omega * fac.kv @ rq.ravel()
    dq = lu_solve(fac.lu, rhs).reshape(m, nq)
    dv = omega * ((fac.jqq @ dq.ravel()).reshape(m, nq) + rq)
    dqv = jnp.concatenate([dq, dv], axis=1)  # (M, 2nq) as (l, b)
    ds = -(zs + jnp.einsum("iklb,lb->ik", fac.x, dqv))  # (ns, M)
    return jnp.concatenate([dq, dv, ds.T], axis=1)


def hill_multipliers(jac: Float[Array, "Mn Mn"], n: int):
    """Floquet multipliers by Hill's method: of the eigenvalues μ of −J (phase time), the n with
    the smallest |Im μ| are the Floquet exponents per radian of phase; multipliers e^{2πμ}."""
    mu = jnp.linalg.eigvals(-jac)
    sel = jnp.argsort(jnp.abs(mu.imag))[:n]
    return jnp.exp(2 * jnp.pi * mu[sel])
