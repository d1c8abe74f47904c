"""No batched LAPACK custom call in the public programs that run beside one another.

On a 2-core CPU, jaxlib 0.10 runs a batched LAPACK call (a vmapped solve or factorization) as
tasks on XLA's intra-op thread pool; two such calls at once in one program each hold a pool thread
and wait for tasks queued behind the other: the program freezes with no CPU used (seen with the
linear apparent mass and three SEAT evaluations in one compiled call, 2 of 3 fresh processes). The
default test scans the lowered HLO; the slow one runs that program in fresh processes under a
deadline."""

import re
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat.analyses import apparent_mass, linear_seat_value
from jaxseat.comfort import input_spectrum

Q_PAPER = (0.1153, 0.1210, 1.92702, 0.136136, -0.556760)
_CALL = re.compile(r"custom_call @(\w*lapack\w*)\(.*?num_batch_dims = \"(\d+)\"")


def batched_lapack_calls(hlo: str) -> list[str]:
    """The LAPACK custom calls of a lowered module that run over a batch of matrices."""
    return [f"{target} ({n} batch dims)" for target, n in _CALL.findall(hlo) if int(n) > 0]


def _comfort_program(model, f, psd):
    """The linear apparent mass and three SEAT values (EM-style spectra) in one program."""
    pick = model.output_names.index("hip_z")
    am = apparent_mass(model, f)
    seats = [linear_seat_value(model, f, p, pick, method="solve") for p in psd]
    return am, jnp.stack(seats)


@pytest.fixture(scope="module")
def seat():
    return jaxseat.SeatOccupant(q_guess=jnp.asarray(Q_PAPER))


def test_scanner_finds_a_batched_solve():
    a = jnp.eye(3)[None].repeat(4, 0) * 2.0
    hlo = jax.jit(jax.vmap(jnp.linalg.solve)).lower(a, jnp.ones((4, 3))).as_text()
    assert batched_lapack_calls(hlo), "the scanner must see a vmapped jnp.linalg.solve"


def test_comfort_program_has_no_batched_lapack(seat):
    f = jnp.linspace(0.5, 20.0, 40)
    psd = jnp.stack([input_spectrum(n, f) for n in ("EM1", "EM6", "EM9")])
    hlo = jax.jit(_comfort_program).lower(seat, f, psd).as_text()
    assert batched_lapack_calls(hlo) == []


def test_seat_statics_and_dynamics_have_no_lapack_call(seat):
    """The equations of motion, their Jacobian and the static Newton solve call no LAPACK at all
    (they run inside every vmapped solver and grid)."""
    aux = seat.prepare()
    y = seat.initial_state(aux)
    drive = jaxseat.Harmonic(5.0, 0.2)
    grid = jax.vmap(lambda q: jaxseat.SeatOccupant(q_guess=q))(jnp.asarray([Q_PAPER, Q_PAPER]))
    programs = [
        jax.jit(lambda m: jax.jacfwd(lambda yy: m.vector_field(0.0, yy, drive, aux))(y)).lower(seat),
        jax.jit(jax.vmap(lambda m: m.prepare())).lower(grid),
    ]
    for lowered in programs:
        assert "lapack" not in lowered.as_text()


@pytest.mark.slow
def test_comfort_program_finishes_in_fresh_processes(tmp_path):
    """The program that froze, run in 3 fresh processes under a deadline (a frozen one fails)."""
    script = tmp_path / "comfort.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import jax
            jax.config.update("jax_enable_x64", True)
            import jax.numpy as jnp, jaxseat
            from jaxseat.analyses import apparent_mass, linear_seat_value
            from jaxseat.comfort import input_spectrum
            m = jaxseat.SeatOccupant(q_guess=jnp.asarray({Q_PAPER!r}))
            f = jnp.linspace(0.5, 20.0, 40)
            psd = jnp.stack([input_spectrum(n, f) for n in ("EM1", "EM6", "EM9")])
            pick = m.output_names.index("hip_z")
            def prog(m):
                return apparent_mass(m, f), jnp.stack(
                    [linear_seat_value(m, f, p, pick, method="solve") for p in psd])
            for _ in range(3):
                am, s = jax.jit(prog)(m)
                jax.block_until_ready(s)
            print(float(s[1]))
            """
        )
    )
    for _ in range(3):
        out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=240)
        assert out.returncode == 0, out.stderr[-2000:]
        assert np.isfinite(float(out.stdout.strip().splitlines()[-1]))
