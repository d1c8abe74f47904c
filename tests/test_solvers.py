"""Solver objects: one steady-state entry point, three methods that must agree, and the numbers
each reports (``stats``, the keys of its ``Solution.stats``). Sweeps by each solver object are
checked against each other in tests/test_harmonic_balance.py and tests/test_shooting.py."""

import jax
import numpy as np
import pytest

import jaxseat
from jaxseat.engine import SOLVERS

BLOCK = jaxseat.FoamBlock(mass=2.5, damping=15.0)
SOLVER_OBJECTS = (jaxseat.Transient(), jaxseat.Shooting(), jaxseat.HarmonicBalance(harmonics=3, samples=16))


def test_the_three_solvers_give_the_same_steady_state():
    """Transient integration, shooting and harmonic balance are independent methods: at 3.5 Hz,
    0.01 g (near the block's resonance) their harmonic-1 displacements agree to 1e-6 relative (the
    transient method's window test is 1e-4, its integrator's rtol 1e-8). Jitted: an eager call
    compiles each of its loops apart (7-12 s against 3-8 s)."""
    drive = jaxseat.Harmonic(3.5, 0.01 * jaxseat.G)
    settings = jaxseat.SteadyStateSettings(harmonics=1)
    amps, fmax = {}, {}
    for solver in SOLVER_OBJECTS:
        ss = jax.jit(lambda s=solver: jaxseat.steady_state(BLOCK, drive, settings=settings, solver=s))()
        assert int(ss.status) == jaxseat.Status.OK, solver
        amps[solver.name] = complex(ss.coeffs[0, 1])
        fmax[solver.name] = ss.stats.get("floquet_max")
        assert isinstance(ss, jaxseat.Solution)
        assert set(ss.stats) == set(solver.stats), solver.name  # exactly the keys it names
        assert all(np.all(np.isfinite(np.asarray(v))) for k, v in ss.stats.items()), solver.name
    assert not SOLVER_OBJECTS[0].stats  # the transient method has no stats of its own
    ref = amps["shooting"]
    for name, a in amps.items():
        assert abs(a - ref) <= 1e-6 * abs(ref), (name, a, ref)
    # Both periodic-orbit solvers report the same (stable) orbit's largest Floquet multiplier.
    assert 0.0 < float(fmax["shooting"]) <= 1.0 + 1e-9
    assert abs(float(fmax["harmonic_balance"]) - float(fmax["shooting"])) <= 1e-6


@pytest.mark.parametrize("direction", ["independent", "both"])
def test_sweeps_return_solutions_with_the_solvers_stats(direction):
    """Every solver's sweep is one ``Solution`` batched along (direction, freq), its ``stats``
    exactly the keys the solver names (traced only: ``jax.eval_shape``)."""
    freqs = jax.numpy.asarray([3.0, 3.5])
    settings = jaxseat.SteadyStateSettings(harmonics=1)
    nd = 2 if direction == "both" else 1
    for solver in SOLVER_OBJECTS:
        out = jax.eval_shape(lambda s=solver: jaxseat.sweep(BLOCK, 0.1, freqs, settings, direction, solver=s))
        assert isinstance(out, jaxseat.Solution) and set(out.stats) == set(solver.stats), solver.name
        assert out.coeffs.shape[:2] == out.status.shape == (nd, 2), solver.name
        assert all(v.shape[:2] == (nd, 2) for v in out.stats.values()), solver.name


def test_solver_names_are_the_config_methods_and_settings_are_checked():
    assert set(SOLVERS) == {"transient", "shooting", "harmonic_balance"}
    assert all(SOLVERS[s.name] is type(s) for s in SOLVER_OBJECTS)
    with pytest.raises(ValueError, match=r"shooting\.update = 'secant' must be one of"):
        jaxseat.Shooting(update="secant")
    with pytest.raises(ValueError, match=r"harmonic_balance\.floquet = 'eig' must be one of"):
        jaxseat.HarmonicBalance(floquet="eig")
    with pytest.raises(TypeError, match="not a solver object: pass e.g. jaxseat.Shooting"):
        jaxseat.sweep_grid(BLOCK, 0.1, None, jaxseat.SteadyStateSettings(), "up", None, "shooting")
    with pytest.raises(ValueError, match="cannot trace a branch"):
        jaxseat.Transient().branch(BLOCK, 0.1, 2.0, 4.0, jaxseat.SteadyStateSettings(), None)
    with pytest.raises(ValueError, match="Transient cannot trace a branch: pass solver=Shooting()"):
        jaxseat.continuation(BLOCK, 0.1, 2.0, 4.0, solver=jaxseat.Transient())
    with pytest.raises(TypeError, match="not a solver object"):
        jaxseat.continuation(BLOCK, 0.1, 2.0, 4.0, solver="harmonic_balance")
