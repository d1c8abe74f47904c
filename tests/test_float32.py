"""float32 vs float64, and that ``import jaxseat`` leaves JAX's precision alone.

JAX's precision is process-global, and conftest.py switches this process to float64, so the float32
runs happen in fresh subprocesses with JAX_ENABLE_X64=0.
"""

import json
import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat as js

G = 9.81
MASSES = [1.0, 1.83, 2.5]
LEVEL_G = 0.05
FREQS = [2.0, 3.5, 5.0]
# shared settings; only the integrator tolerances differ between the two precisions
PLAN = dict(harmonics=3, transient_cycles=10, transient_seconds=8.0, window_cycles=4, samples_per_cycle=32)
F32 = dict(rtol=1e-5, atol=1e-8, tol=1e-3, atol_ss=1e-9)
F64 = dict(rtol=1e-10, atol=1e-13, tol=1e-6, atol_ss=1e-12)

SCRIPT = textwrap.dedent(
    """
    import json, sys
    import jax, jax.numpy as jnp, numpy as np
    import jaxseat as js
    cfg = json.loads(sys.argv[1])
    models = jax.vmap(lambda m: js.FoamBlock(m))(jnp.asarray(cfg["masses"]))
    st = js.SteadyStateSettings(**cfg["plan"], **cfg["tols"])
    levels = jnp.full(len(cfg["masses"]), cfg["level"])
    out = js.sweep_grid(models, levels, jnp.asarray(cfg["freqs"]), st, "independent")
    print(json.dumps(dict(
        x64=bool(jax.config.jax_enable_x64),
        dtype=str(out.coeffs.dtype),
        state_dtype=str(out.y0.dtype),
        status=np.asarray(out.status).tolist(),
        amp1=np.abs(np.asarray(out.coeffs)[:, 0, :, 0, 1]).tolist(),
    )))
    """
)


def _env(x64: str | None):
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    env["JAX_PLATFORMS"] = "cpu"
    if x64 is not None:
        env["JAX_ENABLE_X64"] = x64
    return env


def _run(code, *args, x64=None):
    res = subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=_env(x64), timeout=300
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_import_does_not_enable_x64():
    code = (
        "import json, jax; import jaxseat, jaxseat.models, jaxseat.engine; import jax.numpy as jnp; "
        "print(json.dumps(dict(x64=bool(jax.config.jax_enable_x64), "
        "dtype=str(jaxseat.table1().k.dtype))))"
    )
    out = _run(code)
    assert out == {"x64": False, "dtype": "float32"}


@pytest.fixture(scope="module")
def float32_result():
    cfg = dict(masses=MASSES, level=LEVEL_G * G, freqs=FREQS, plan=PLAN, tols=F32)
    return _run(SCRIPT, json.dumps(cfg), x64="0")


@pytest.mark.slow  # ~22 s (a subprocess sweep); float32 harmonic balance is in the default suite
def test_float32_sweep_close_to_float64(float32_result):
    """Harmonic-1 amplitudes in float32 (rtol 1e-5, atol 1e-8) vs float64 (rtol 1e-10).

    Measured (CPU, 9 points, amplitudes 0.26-5.3 mm): max relative error 4.5e-5, at 1.83 kg / 2 Hz
    near the hardening resonance; the others are 2e-6 to 4e-5. That is the float32 integrator
    tolerance (1e-5) times a resonance gain of a few, not rounding (float32 ε ≈ 6e-8). Bound 2e-4
    ≈ 4× the measurement: loose enough for platform-dependent step sequences, tight enough to catch
    a float32 cancellation problem (e.g. integrating absolute height instead of the deviation u,
    which loses 3-4 digits) or a silently dropped tolerance.
    """
    r32 = float32_result
    assert r32["x64"] is False
    assert r32["dtype"] == "complex64" and r32["state_dtype"] == "float32"
    assert np.all(np.asarray(r32["status"]) == 0)

    models = jax.vmap(lambda m: js.FoamBlock(m))(jnp.asarray(MASSES))
    st = js.SteadyStateSettings(**PLAN, **F64)
    out = js.sweep_grid(models, jnp.full(len(MASSES), LEVEL_G * G), jnp.asarray(FREQS), st, "independent")
    assert out.coeffs.dtype == jnp.complex128
    assert np.all(np.asarray(out.status) == 0)
    a64 = np.abs(np.asarray(out.coeffs)[:, 0, :, 0, 1])
    a32 = np.asarray(r32["amp1"])
    err = np.max(np.abs(a32 - a64) / a64)
    print(f"float32 vs float64: max relative error of harmonic-1 amplitude = {err:.3g}")
    assert err < 2e-4
