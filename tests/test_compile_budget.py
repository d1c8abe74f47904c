"""Compile budgets: jaxpr equation counts (deterministic, unlike compile times) of the programs of
``benchmarks/compile.py``, against hard budgets for the seat's vector field and its Jacobian and
against the counts recorded in ``benchmarks/compile_counts.json`` (regenerate them with
``python benchmarks/compile.py --record`` after a deliberate change, and say why in the commit)."""

import importlib.util
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("compile_report", ROOT / "benchmarks" / "compile.py")
report = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(report)
RECORDED = json.loads(report.COUNTS.read_text())
GROWTH = 1.20  # a counted program fails when it grows by more than 20 % over its record
BUDGETS = {("seat", "vector_field"): 500, ("seat", "jacobian"): 1500}
# The seats' solver programs take 5-10 s each to trace and a fit kernel 6-20 s; the default run
# counts the default method's (harmonic balance at H), the slow run the rest.
HEAVY = {"transient_sweep", "shooting", "hb_2H"}


def _cases():
    for model, progs in sorted(RECORDED.items()):
        for prog in sorted(progs):
            slow = (model != "foam_block" and prog in HEAVY) or prog == "fit_kernel"
            yield pytest.param(model, prog, id=f"{model}-{prog}", marks=[pytest.mark.slow] if slow else [])


@pytest.fixture(scope="module")
def programs():
    return {name: report.programs(model) for name, model in report.models().items()}


@pytest.mark.parametrize("model,prog", list(_cases()))
def test_program_within_its_recorded_count(programs, model, prog):
    fn, args = programs[model][prog]
    n = report.count_equations(report.trace(fn, args).jaxpr)
    recorded = RECORDED[model][prog]
    assert n <= GROWTH * recorded, (
        f"{model} {prog}: {n} jaxpr equations, {n / recorded - 1:+.0%} over the recorded {recorded}"
    )
    budget = BUDGETS.get((model, prog))
    if budget is not None:
        assert n <= budget, f"{model} {prog}: {n} jaxpr equations over the budget of {budget}"


def test_every_program_is_recorded(programs):
    have = {(m, p) for m, progs in programs.items() for p in progs}
    recorded = {(m, p) for m, progs in RECORDED.items() for p in progs}
    assert have == recorded, f"record these with benchmarks/compile.py --record: {sorted(have ^ recorded)}"
    assert set(BUDGETS) <= recorded


def test_counter_sees_loop_bodies():
    """The count includes sub-jaxprs: a fori_loop's body counts, so a loop cannot hide a program."""
    jax, jnp = report.jax, report.jnp

    def looped(x):
        return jax.lax.fori_loop(0, 3, lambda i, v: jnp.sin(v) * 2.0 + v, x)

    flat = report.count_equations(jax.make_jaxpr(looped)(1.0))
    body = report.count_equations(jax.make_jaxpr(lambda v: jnp.sin(v) * 2.0 + v)(1.0))
    assert flat > body >= 3
