"""Fit the seated human's softening law to the level dependence of its apparent-mass resonance.

Fairley & Griffin (1989, J. Biomech. 22, 81-94) measured the normalized apparent-mass resonance of
seated people falling from about 6 Hz at 0.25 m/s^2 r.m.s. to about 4 Hz at 2.0 m/s^2. The targets
are that trend, log-linear in the level between its two ends (the source gives the ends; we do not
have its per-level table): f(a) = 6 (4/6)^(log(a/0.25)/log 8) Hz, i.e. 6, 5.241, 4.579, 4.000 Hz at
0.25, 0.5, 1 and 2 m/s^2 r.m.s.

Each evaluation is one harmonic-balance up sweep of the four levels (peak = r.m.s. x sqrt 2),
2.5-8 Hz in 0.05 Hz steps, H = 4, N = 16 (the orbits are nearly sinusoidal: H = 8, N = 64 gives the
same harmonic-1 force to 1e-10); the resonance is the peak of |F_1| / (a M) refined by a parabola
through the three highest points. Fitted: the softening gain (log) and the exponent, by
scipy.optimize.least_squares on the four resonance residuals (Hz); the softening length (20 um)
and the averaging time (0.5 s) stay fixed (the length is not identified by the four levels: above
it only gain x length^p matters). Run from the repository root:
``python experiments/fit_human_softening.py [--free-length]``.
"""

import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from scipy.optimize import least_squares

from jaxseat.engine import HarmonicBalance, SteadyStateSettings, sweep_grid
from jaxseat.models.human import SOFTENING_PRESET, SeatedHuman

jax.config.update("jax_enable_x64", True)

RMS = np.array([0.25, 0.5, 1.0, 2.0])  # m/s^2
TARGET_HZ = 6.0 * (4.0 / 6.0) ** (np.log(RMS / 0.25) / np.log(8.0))
FREQS = np.round(np.arange(2.5, 8.0001, 0.05), 10)
HB = HarmonicBalance(harmonics=4, samples=16, floquet="none", refine=False)


@jax.jit
def normalized_apparent_mass(gain, length, exponent):
    """|F_1| / (a M) of the fitted person at the four levels (level, freq) and the statuses."""
    h = SeatedHuman.preset(
        softening=True, softening_gain=gain, softening_length=length, softening_exponent=exponent
    )
    models = jax.tree.map(lambda x: jnp.broadcast_to(x, (4, *x.shape)) if eqx.is_array(x) else x, h)
    accel = jnp.asarray(RMS * np.sqrt(2.0))
    ss = sweep_grid(models, accel, jnp.asarray(FREQS), SteadyStateSettings(harmonics=1), "up",
                    solver=HB)  # fmt: skip
    return jnp.abs(ss.coeffs[:, 0, :, 0, 1]) / accel[:, None] / h.total_mass, ss.status


def peak(f, a):
    """(frequency, value) of the parabola through the highest sample and its neighbours."""
    i = int(np.clip(np.argmax(a), 1, len(a) - 2))
    y0, y1, y2 = a[i - 1 : i + 2]
    off = 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2)
    return f[i] + off * (f[1] - f[0]), y1 - 0.25 * (y0 - y2) * off


def resonances(gain, length, exponent):
    am, status = normalized_apparent_mass(gain, length, exponent)
    if np.any(np.asarray(status) != 0):
        raise RuntimeError(f"harmonic balance status {np.unique(np.asarray(status))}")
    return np.array([peak(FREQS, row) for row in np.asarray(am)])


def main(free_length: bool = False):
    length0 = SOFTENING_PRESET["softening_length"]
    t0 = time.perf_counter()
    resonances(2.0, length0, 0.3)
    print(f"compile + first sweep {time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    calls = 0

    def unpack(q):
        return np.exp(q[0]), (np.exp(q[2]) * 1e-6 if free_length else length0), q[1]

    def residual(q):
        nonlocal calls
        calls += 1
        return resonances(*unpack(q))[:, 0] - TARGET_HZ

    x0 = [np.log(3.0), 0.3] + ([np.log(20.0)] if free_length else [])
    sol = least_squares(residual, x0, diff_step=1e-4, x_scale=1.0)
    fit_s = time.perf_counter() - t0
    gain, length, exponent = unpack(sol.x)
    r = resonances(gain, length, exponent)
    jac = sol.jac
    what = f"gain {gain:.4f}, length {length * 1e6:.2f} um, exponent {exponent:.4f}"
    print(f"fit: {calls} sweeps, {fit_s:.1f} s; {what}")
    cov = np.linalg.inv(jac.T @ jac) * (sol.fun @ sol.fun) / max(len(sol.fun) - len(sol.x), 1)
    print("standard errors (log gain, exponent[, log length]):", np.sqrt(np.diag(cov)))
    print("singular values of the Jacobian:", np.linalg.svd(jac, compute_uv=False))
    print("| r.m.s. (m/s^2) | target (Hz) | model (Hz) | residual (Hz) | peak |")
    for a, t, (f, m) in zip(RMS, TARGET_HZ, r, strict=True):
        print(f"| {a:g} | {t:.3f} | {f:.3f} | {f - t:+.3f} | {m:.3f} |")
    print(f"r.m.s. residual {np.sqrt(np.mean((r[:, 0] - TARGET_HZ) ** 2)):.4f} Hz")


if __name__ == "__main__":
    main("--free-length" in sys.argv)
