"""Derivatives both ways through the public steady-state paths, checked against finite differences.

Path x mode (docs: gradients): transient ``steady_state`` -- forward mode; ``shooting`` -- forward
mode with the default ``adjoint="forward"``, reverse mode with ``adjoint="recursive"``;
``integrate`` -- both; ``harmonic_balance`` -- both with the default settings. Every other pairing
raises an error that names the setting to change.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import pytest

import jaxseat

C0 = 10.0  # N s/m
DRIVE = dict(freq_hz=3.0, accel=0.1 * 9.81)
FAST = dict(
    transient_seconds=1.0, transient_cycles=5.0, max_windows=8, tol=1e-9, harmonics=2, rtol=1e-10, atol=1e-12
)


def _drive():
    return jaxseat.Harmonic(jnp.asarray(DRIVE["freq_hz"]), jnp.asarray(DRIVE["accel"]))


def _ss_amp(c, adjoint="forward"):
    settings = jaxseat.SteadyStateSettings(adjoint=adjoint, **FAST)
    return jnp.abs(jaxseat.steady_state(jaxseat.FoamBlock(2.5, c), _drive(), settings=settings).coeffs[0, 1])


def _shoot_amp(c, adjoint="forward"):
    settings = jaxseat.SteadyStateSettings(adjoint=adjoint, **FAST)
    return jnp.abs(jaxseat.shooting(jaxseat.FoamBlock(2.5, c), _drive(), settings=settings).coeffs[0, 1])


def _integrate_end(c, adjoint="forward"):
    model = jaxseat.FoamBlock(2.5, c)
    settings = jaxseat.SteadyStateSettings(adjoint=adjoint, **FAST)
    y0 = model.initial_state(model.prepare())
    return jaxseat.integrate(model, _drive(), y0, 1.0, settings)[1][0]


def _fd(f, x, h=1e-3):
    return (float(f(x + h)) - float(f(x - h))) / (2 * h)


def test_integrate_grad_jacfwd_fd():
    fwd = float(jax.jit(jax.jacfwd(_integrate_end))(C0))
    rev = float(jax.jit(jax.grad(lambda c: _integrate_end(c, "recursive")))(C0))
    fd = _fd(jax.jit(_integrate_end), C0)
    assert fwd == pytest.approx(rev, rel=1e-8)
    assert fwd == pytest.approx(fd, rel=1e-5)


@pytest.mark.slow  # ~11 s; the default suite differentiates the transient steady state forward by
# tests/test_fit.py::test_jacobian_matches_central_differences[transient]
def test_steady_state_forward_mode_matches_fd():
    fwd = float(jax.jit(jax.jacfwd(_ss_amp))(C0))
    jvp = float(jax.jvp(jax.jit(_ss_amp), (C0,), (1.0,))[1])
    fd = _fd(jax.jit(_ss_amp), C0)
    assert fwd < 0  # more damping, smaller response above resonance
    assert fwd == pytest.approx(jvp, rel=1e-10)
    assert fwd == pytest.approx(fd, rel=1e-4)


@pytest.mark.parametrize("adjoint", ["forward", "recursive"])
def test_steady_state_reverse_mode_names_the_alternative(adjoint):
    with pytest.raises(
        ValueError, match="jaxseat.shooting with SteadyStateSettings\\(adjoint='recursive'\\)"
    ):
        jax.eval_shape(jax.grad(lambda c: _ss_amp(c, adjoint)), C0)  # tracing alone raises


def test_wrong_pairings_name_the_setting():
    with pytest.raises(TypeError, match="use adjoint='forward'"):
        jax.eval_shape(jax.jacfwd(lambda c: _ss_amp(c, "recursive")), C0)
    with pytest.raises(ValueError, match="set SteadyStateSettings\\(adjoint='recursive'\\)"):
        jax.eval_shape(jax.grad(_integrate_end), C0)
    with pytest.raises(ValueError, match="shooting needs SteadyStateSettings\\(adjoint='recursive'\\)"):
        jax.eval_shape(jax.grad(_shoot_amp), C0)


def test_settings_in_the_y0_slot():
    model = jaxseat.FoamBlock(2.5, C0)
    with pytest.raises(TypeError, match="pass the settings by keyword"):
        jaxseat.steady_state(model, _drive(), jaxseat.SteadyStateSettings())
    with pytest.raises(TypeError, match="shooting\\(model, drive, settings=...\\)"):
        jaxseat.shooting(model, _drive(), jaxseat.SteadyStateSettings())


@pytest.mark.slow
def test_shooting_grad_jacfwd_fd():
    fwd = float(jax.jit(jax.jacfwd(_shoot_amp))(C0))
    rev = float(jax.jit(jax.grad(lambda c: _shoot_amp(c, "recursive")))(C0))
    fd = _fd(jax.jit(_shoot_amp), C0)
    ss = float(jax.jit(jax.jacfwd(_ss_amp))(C0))
    assert fwd == pytest.approx(rev, rel=1e-6)
    assert fwd == pytest.approx(fd, rel=1e-4)
    assert fwd == pytest.approx(ss, rel=1e-4)  # the two paths agree on the same orbit


def _hb_amp(c, floquet="none"):
    """Harmonic-1 amplitude (m) by harmonic balance, 3 Hz, 0.05 g (``floquet`` as in the settings:
    the multipliers are diagnostics outside the derivative, so "none" only saves time)."""
    drive = jaxseat.Harmonic(jnp.asarray(3.0), jnp.asarray(0.05 * 9.81))
    settings = jaxseat.SteadyStateSettings(harmonics=2, rtol=1e-10, atol=1e-12)
    hb = jaxseat.HarmonicBalance(floquet=floquet)
    block = jaxseat.FoamBlock(2.5, c)
    return jnp.abs(jaxseat.harmonic_balance(block, drive, settings=settings, hb=hb).coeffs[0, 1])


@pytest.mark.parametrize(
    "floquet",
    # the default ("monodromy") adds a monodromy solve per call: ~5 s more, with the slow tests
    ["none", pytest.param("monodromy", marks=pytest.mark.slow)],
)
def test_harmonic_balance_grad_jacfwd_fd(floquet):
    """Harmonic balance: both modes (implicit function theorem at the balanced orbit) agree with
    each other and with a central difference; one compiled program serves all three."""

    def amp(c):
        return _hb_amp(c, floquet)

    both = jax.jit(lambda c: (amp(c), jax.jacfwd(amp)(c), jax.grad(amp)(c)))
    value, fwd, rev = (float(x) for x in both(C0))
    h = 1e-3
    fd = (float(both(C0 + h)[0]) - float(both(C0 - h)[0])) / (2 * h)
    assert 1e-3 < value < 1e-2  # a 3 mm orbit (lift-off free, nonlinear foam)
    assert fwd < 0  # more damping, smaller response
    assert fwd == pytest.approx(rev, rel=1e-10)
    assert fwd == pytest.approx(fd, rel=1e-6)


@pytest.mark.slow  # 40-75 s (a sweep and harmonic-balance derivatives); paths: the tests above
def test_readme_library_example_runs_as_written(capsys):
    """Issue 15: the README's library example (with its jax.grad) runs as written and prints the
    numbers its comments state."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = text.split("```python", 1)[1].split("```", 1)[0]
    exec(compile(block, "README.md", "exec"), {})
    lines = [ln for ln in capsys.readouterr().out.strip().splitlines() if ln.strip()]
    nums = [[float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?", ln)] for ln in lines[-4:]]
    hb_up = nums.pop(0)  # the up sweep by the HarmonicBalance solver, as the transient run's
    assert hb_up == pytest.approx([5.181e-04, 7.322e-04, 5.014e-04], rel=2e-4)
    assert nums[0][0] == pytest.approx(0.101, abs=5e-4)  # d eps0 / dm
    assert nums[1][0] == pytest.approx(1.756, abs=5e-4)  # d f_n / dm
    assert len(nums[2]) == 2 and nums[2][0] == pytest.approx(nums[2][1], rel=1e-10)  # grad = jacfwd
    assert nums[2][0] == pytest.approx(-4.745e-05, rel=1e-3)
