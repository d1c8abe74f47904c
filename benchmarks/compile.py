#!/usr/bin/env python
"""Compile report: what each of jaxseat's programs costs to build, per model.

For the foam block, the seat (the paper's mannequin at its settled equilibrium) and the seat with
a head and a pivoting back (100° back), and for each program a user meets (the vector field, its
Jacobian, the static equilibrium ``prepare``, a transient sweep, shooting, harmonic balance at H
and 2H harmonics, the linear apparent mass, a ride's time-domain solve (1 s of a 1 kHz floor
record) and a fit's kernel (harmonic-balance amplitudes at three frequencies with their
forward-mode derivative in the foam damper)), it prints:

- ``eqns``: jaxpr equations, counted recursively into sub-jaxprs (loop bodies, nested ``jit``s,
  ``custom_jvp`` rules): deterministic, and what the default tests hold budgets on
  (``tests/test_compile_budget.py``);
- ``hlo``: operations of the lowered StableHLO module (deterministic too);
- ``trace``, ``lower``, ``compile``: seconds (wall time, this machine, this process).

``--record`` writes the equation counts to ``benchmarks/compile_counts.json``, the recorded
counts the budget test compares with (a counted program fails when it grows by more than 20 %).
``--only`` picks models or programs (comma lists), ``--no-compile`` skips the XLA compile
(counts and trace times only). Run ``python benchmarks/compile.py``.
"""

from __future__ import annotations

import jax

jax.config.update("jax_enable_x64", True)

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import re  # noqa: E402
import time  # noqa: E402

import diffrax  # noqa: E402
import equinox as eqx  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxseat  # noqa: E402
from jaxseat.analyses import apparent_mass  # noqa: E402
from jaxseat.engine import Harmonic, HarmonicBalance, SampledSignal, SteadyStateSettings  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
COUNTS = HERE / "compile_counts.json"
DEG = np.pi / 180.0
# Settled equilibria (the tests polish them with Newton): the paper's seat, and head + pivot on a
# 100 deg back (the 110 deg back tips a headed torso).
Q_PAPER = (0.1153, 0.1210, 110.41 * DEG, 7.80 * DEG, -31.90 * DEG)
Q_BOTH = (0.1271, 0.1206, 101.14 * DEG, 7.85 * DEG, -29.21 * DEG, 103.15 * DEG, 101.12 * DEG)
ACCEL = 0.02 * jaxseat.G  # m/s², the paper's lowest seat level
FREQS = (4.0, 5.0, 6.0)  # Hz, a short sweep: the program does not depend on the length


def models() -> dict:
    """The three models of the report, each with a start at its equilibrium."""
    seat = jaxseat.SeatOccupant(q_guess=jnp.asarray(Q_PAPER))
    both = jaxseat.SeatOccupant(
        jaxseat.Occupant(head=True),
        jaxseat.Seat(seat_back_angle=100 * DEG, back_pivot=True),
        q_guess=jnp.asarray(Q_BOTH),
    )
    return {
        "foam_block": jaxseat.FoamBlock(2.5, 15.0, viscoelastic=True),
        "seat": seat,
        "seat_head_pivot": both,
    }


def count_equations(jaxpr) -> int:
    """Equations of a (closed) jaxpr and of every sub-jaxpr its equations carry."""
    jaxpr = getattr(jaxpr, "jaxpr", jaxpr)
    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for value in eqn.params.values():
            for sub in value if isinstance(value, list | tuple) else (value,):
                if hasattr(sub, "eqns") or (hasattr(sub, "jaxpr") and hasattr(sub, "consts")):
                    n += count_equations(sub)
    return n


_HLO_OP = re.compile(r"^\s*(?:[%\w#:, ]+=\s*)?\"?(?:stablehlo|chlo|mhlo|sdy)\.\w+", re.M)


def count_hlo(text: str) -> int:
    return len(_HLO_OP.findall(text))


def programs(model) -> dict:
    """name → (function, arguments) of each program of ``model``; the model travels as an argument
    (its arrays are inputs of the program, as in a user's jit), built after ``prepare``."""
    aux = model.prepare()
    y = model.initial_state(aux)
    drive = Harmonic(jnp.asarray(5.0), jnp.asarray(ACCEL))
    settings = SteadyStateSettings(harmonics=3)
    hb = HarmonicBalance()
    hb2 = HarmonicBalance(harmonics=2 * hb.harmonics, samples=2 * hb.samples)
    freqs = jnp.asarray(FREQS)
    out = {
        "vector_field": (lambda m, a, y: m.vector_field(0.1, y, drive, a), (model, aux, y)),
        "jacobian": (
            lambda m, a, y: jax.jacfwd(lambda yy: m.vector_field(0.1, yy, drive, a))(y),
            (model, aux, y),
        ),
        "prepare": (lambda m: m.prepare(), (model,)),
        "transient_sweep": (
            lambda m, f: jaxseat.sweep(m, ACCEL, f, settings, "up"),
            (model, freqs),
        ),
        "shooting": (lambda m, a: jaxseat.shooting(m, drive, settings=settings, aux=a), (model, aux)),
        "hb_H": (lambda m, a: jaxseat.harmonic_balance(m, drive, settings, hb, aux=a), (model, aux)),
        "hb_2H": (lambda m, a: jaxseat.harmonic_balance(m, drive, settings, hb2, aux=a), (model, aux)),
    }
    if "force_z" in model.output_names:
        out["apparent_mass"] = (lambda m, a, f: apparent_mass(m, f, aux=a), (model, aux, freqs))
    # A ride: 1 s of a 1 kHz floor record through the integrator (the vector field under a sampled
    # drive, the program a ride's time-domain solve runs).
    floor = 0.5 * jnp.sin(2 * jnp.pi * 5.0 * jnp.arange(1001) * 1e-3)
    out["ride_step"] = (lambda m, a, fl: _ride(m, a, y, fl), (model, aux, floor))
    # A fit's kernel: harmonic-1 amplitudes at three frequencies by harmonic balance and their
    # forward-mode derivative with respect to the foam damper (what a Gauss-Newton step needs).
    out["fit_kernel"] = (
        lambda m, f: jax.jvp(lambda c: _amplitudes(m, c, f, settings, hb), (1.0,), (1.0,)),
        (model, freqs),
    )
    return out


def _ride(model, aux, y0, floor, dt=1e-3):
    """The time-domain part of a ride: the vector field under the sampled floor, saved at every
    sample, steps clipped to the samples (as ``jaxseat ride`` runs it)."""
    drive = SampledSignal(floor, dt)
    ts = jnp.arange(floor.shape[0]) * dt
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, yy, _: model.vector_field(t, yy, drive, aux)),
        diffrax.Tsit5(),
        0.0,
        ts[-1],
        0.25 * dt,
        y0,
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.ClipStepSizeController(
            diffrax.PIDController(rtol=1e-7, atol=1e-9), step_ts=ts
        ),
        max_steps=100_000,
        throw=False,
    )
    return sol.ys


def _damper(model, scale):
    """The model with its foam damper scaled by ``scale`` (the block's damping, the seat's c)."""
    if isinstance(model, jaxseat.FoamBlock):
        return eqx.tree_at(lambda m: m.damping, model, model.damping * scale)
    return eqx.tree_at(lambda m: m.seat.damping, model, model.seat.damping * scale)


def _amplitudes(model, scale, freqs, settings, hb):
    model = _damper(model, scale)
    aux = model.prepare()

    def one(f):
        orbit = jaxseat.harmonic_balance(model, Harmonic(f, ACCEL), settings, hb, aux=aux)
        return jnp.abs(orbit.coeffs[:, 1])

    return jax.vmap(one)(freqs)


def trace(fn, args):
    """``fn(*args)`` traced as one jitted program with the arrays of ``args`` as its inputs."""
    dyn, static = eqx.partition(args, eqx.is_array)
    return jax.jit(lambda d: fn(*eqx.combine(d, static))).trace(dyn)


def measure(fn, args, compile_: bool = True) -> dict:
    """Equations, HLO operations and the trace / lower / compile seconds of ``fn(*args)``."""
    t0 = time.perf_counter()
    traced = trace(fn, args)
    t1 = time.perf_counter()
    lowered = traced.lower()
    t2 = time.perf_counter()
    row = dict(
        eqns=count_equations(traced.jaxpr),
        hlo=count_hlo(lowered.as_text()),
        trace_s=t1 - t0,
        lower_s=t2 - t1,
    )
    if compile_:
        t3 = time.perf_counter()
        lowered.compile()
        row["compile_s"] = time.perf_counter() - t3
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", default="", help="comma list of models and/or programs to run")
    ap.add_argument("--no-compile", action="store_true", help="counts and trace times only")
    ap.add_argument("--record", action="store_true", help=f"write the equation counts to {COUNTS.name}")
    ap.add_argument("--json", help="also write the table as JSON to this path")
    args = ap.parse_args()
    only = {s for s in args.only.split(",") if s}
    table = {}
    print(f"jax {jax.__version__}, {jax.devices()[0].platform}, float64")
    print(
        f"{'model':<16} {'program':<16} {'eqns':>7} {'hlo':>7} {'trace s':>8} {'lower s':>8} {'compile s':>9}"
    )
    for name, model in models().items():
        progs = programs(model)
        for p, (fn, fargs) in progs.items():
            if only and not ({name, p} & only):
                continue
            row = measure(fn, fargs, not args.no_compile)
            table.setdefault(name, {})[p] = row
            comp = f"{row['compile_s']:9.2f}" if "compile_s" in row else f"{'-':>9}"
            print(
                f"{name:<16} {p:<16} {row['eqns']:>7} {row['hlo']:>7} {row['trace_s']:8.2f} "
                f"{row['lower_s']:8.2f} {comp}",
                flush=True,
            )
    if args.record:
        counts = {m: {p: r["eqns"] for p, r in progs.items()} for m, progs in table.items()}
        old = json.loads(COUNTS.read_text()) if COUNTS.exists() else {}
        for m, progs in counts.items():
            old.setdefault(m, {}).update(progs)
        COUNTS.write_text(json.dumps(old, indent=2, sort_keys=True) + "\n")
        print(f"recorded {COUNTS}")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(table, indent=2))


if __name__ == "__main__":
    main()
