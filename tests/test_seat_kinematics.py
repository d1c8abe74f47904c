"""The seat's closed-form kinematics (the point table, the element strains, the floor constraint)
against forward- and reverse-mode autodiff of the position-level functions, for every model
structure (headless and rigid; head, pivoting back and a curved back together), and the closed-form
∇U against autodiff of the potential energy."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxseat.seat import Occupant, Seat, SeatOccupant

# The paper's structure, and one with every extension (head, pivoting back, a curved back profile,
# unequal element counts); each structure compiles its own checks.
MODELS = {
    "plain": SeatOccupant(q_guess=jnp.zeros(5)),
    "both": SeatOccupant(
        Occupant(head=True),
        Seat(back_pivot=True, profile_back=(0.1, 0.02, -0.05), n_bottom=6, n_back=5),
        q_guess=jnp.zeros(7),
    ),
}
BASE = np.array([0.115, 0.121, 1.93, 0.136, -0.557, 1.93, 1.93])  # near the seated posture


def _autodiff(m, q, qd):
    """Positions, Jacobians and curvatures q̇ᵀ∇²f q̇ of the position-level functions by autodiff."""

    def curv(f):
        return jax.jvp(lambda x: jax.jvp(f, (x,), (qd,))[1], (q,), (qd,))[1]

    return dict(
        G=(m.com_positions(q), jax.jacfwd(m.com_positions)(q), curv(m.com_positions)),
        P=(m.body_points(q), jax.jacfwd(m.body_points)(q), None),
        eps=(m.element_strains(q), jax.jacrev(m.element_strains)(q), None),
        phi=(m.constraint(q), jax.grad(m.constraint)(q), curv(m.constraint)),
        grad_u=jax.grad(m.potential_energy)(q),
    )


@eqx.filter_jit
def _both(m, q, qd):
    return m.kinematics(q, qd), _autodiff(m, q, qd), m.potential_gradient(q)


@settings(max_examples=20, deadline=None)
@given(
    st.sampled_from(sorted(MODELS)),
    st.lists(st.floats(-0.05, 0.05), min_size=7, max_size=7),
    st.lists(st.floats(-3, 3), min_size=7, max_size=7),
)
def test_closed_form_kinematics_equal_autodiff(name, dq, qd):
    m = MODELS[name]
    n = m.n_q
    q = jnp.asarray(BASE[:n] + np.asarray(dq[:n]))
    if m.has_back_pivot:
        q = q.at[-1].set(BASE[6] + dq[6])
    qd = jnp.asarray(qd[:n])
    kin, ad, grad_u = _both(m, q, qd)
    for key, (val, jac, cv) in (("G", ad["G"]), ("P", ad["P"]), ("eps", ad["eps"]), ("phi", ad["phi"])):
        np.testing.assert_allclose(getattr(kin, key), val, rtol=0, atol=1e-13, err_msg=key)
        np.testing.assert_allclose(getattr(kin, "J" + key), jac, rtol=0, atol=1e-12, err_msg="J" + key)
        if cv is not None:
            np.testing.assert_allclose(getattr(kin, "c" + key), cv, rtol=0, atol=1e-11, err_msg="c" + key)
    np.testing.assert_allclose(kin.eps_dot, ad["eps"][1] @ qd, rtol=0, atol=1e-11)
    np.testing.assert_allclose(kin.D, m.points(q)[3], rtol=0, atol=1e-15)
    np.testing.assert_allclose(kin.JD, jax.jacfwd(lambda x: m.points(x)[3])(q), rtol=0, atol=1e-13)
    scale = np.max(np.abs(np.asarray(ad["grad_u"])))
    np.testing.assert_allclose(grad_u, ad["grad_u"], rtol=0, atol=1e-11 * scale)


def test_named_points_keep_their_order():
    """points() rows are A, B, C, D, G1, G2, G3[, E, G4] whatever the table's internal order."""
    m = MODELS["both"]
    q = jnp.asarray(BASE)
    pts = np.asarray(m.points(q))
    o, h = m.occupant, m.occupant.head
    e = lambda t: np.array([np.cos(t), np.sin(t)])  # noqa: E731
    b = BASE[:2]
    L, f = np.asarray(o.length), np.asarray(o.com_fraction)
    a = b + L[0] * e(BASE[2])
    c = b + L[1] * e(BASE[3])
    want = [
        a,
        b,
        c,
        c + L[2] * e(BASE[4]),
        b + f[0] * L[0] * e(BASE[2]),
        b + f[1] * L[1] * e(BASE[3]),
        c + f[2] * L[2] * e(BASE[4]),
        a + float(h.length) * e(BASE[5]),
        a + float(h.com_fraction * h.length) * e(BASE[5]),
    ]
    np.testing.assert_allclose(pts, np.asarray(want), rtol=0, atol=1e-15)
    com = np.asarray(m.com_positions(q))
    np.testing.assert_allclose(com[:4], np.asarray(want)[[4, 5, 6, 8]], rtol=0, atol=1e-15)
    np.testing.assert_allclose(com[4], float(m.seat.back_pivot.com_distance) * e(BASE[6]), atol=1e-15)
