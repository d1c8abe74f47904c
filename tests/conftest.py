"""Test configuration: all tests run in float64 (enabled here, never by ``import jaxseat``).

Under pytest-xdist the workers share one XLA compilation cache for the run (a fresh temporary
directory, removed at the end): most of the suite's time is compiling, and many programs (the
seat's statics, the harmonic-balance solves) are compiled by tests on both workers. Results are
not cached, only compiled programs, whose key includes the flags (x64) and the computation.

The CLI tests' subprocesses use the same directory (``JAXSEAT_CACHE_DIR``; none outside xdist).
The tests themselves keep equinox's default runtime checks (an exception through a Python
callback), so the programs that hold one are not cached; the CLI runs them as NaN
(``jaxseat.enable_compile_cache``), so a test that calls ``jaxseat.cli.main`` in its own process passes
``--cache-dir off``, which leaves equinox as it is."""

import os
import shutil
import tempfile

import jax
import pytest

jax.config.update("jax_enable_x64", True)

_CACHE_ENV = "JAXSEAT_TEST_XLA_CACHE"
if os.environ.get(_CACHE_ENV) and os.environ.get("PYTEST_XDIST_WORKER"):
    jax.config.update("jax_compilation_cache_dir", os.environ[_CACHE_ENV])
    # CLI subprocesses share it too (each starts cold, and many compile the same programs)
    os.environ["JAXSEAT_CACHE_DIR"] = os.environ[_CACHE_ENV]
else:
    os.environ["JAXSEAT_CACHE_DIR"] = "off"


def _selects_slow_tests(config) -> bool:
    expr = config.option.markexpr or ""
    return "slow" in expr and "not slow" not in expr


def pytest_configure(config):
    """XLA optimizations mostly off for the default run, on for the slow tests; and on the xdist
    controller, a fresh cache directory for the workers of this run.

    The default run is mostly compiling, and XLA's optimizations cost more there than they save
    (measured: 468 -> 349 s on 2 cores). The programs compute the same thing: values differ from
    the optimized programs' by rounding (coefficients and states within 8e-12), and adaptive
    integrations within their tolerance, as a rounding change moves their steps (the seat's HB
    verification period: 1.5e-5 in a Floquet multiplier); every tolerance here is wider. The slow
    tests run the programs as users do, optimized, so both builds are tested; they must:
    unoptimized, the slow test of shooting's implicit derivative failed (reverse and forward mode
    4 % apart)."""
    if not _selects_slow_tests(config):
        jax.config.update("jax_disable_most_optimizations", True)
        # every program, not only those compiling > 1 s: a test's fresh jit of a program another
        # test (or the other worker) compiled reads it back (measured: 349 -> 313 s)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        os.environ["JAX_DISABLE_MOST_OPTIMIZATIONS"] = "1"  # the CLI tests' subprocesses too
    if not hasattr(config, "workerinput") and getattr(config.option, "numprocesses", None):
        os.environ[_CACHE_ENV] = config._jaxseat_xla_cache = tempfile.mkdtemp(prefix="jaxseat-xla-")


def pytest_collection_modifyitems(config, items):
    """Tests marked ``early`` (the default run's longest) first, in their order: the workers
    take the first items in turn, so each starts on a long one and the short tests fill in after,
    where a long test picked up last kept one worker busy while the other idled."""
    items.sort(key=lambda item: item.get_closest_marker("early") is None)


def pytest_unconfigure(config):
    cache = getattr(config, "_jaxseat_xla_cache", None)
    if cache:
        shutil.rmtree(cache, ignore_errors=True)
        os.environ.pop(_CACHE_ENV, None)


class SweepCalls:
    """Counts the chunks the one chunk loop solves (``jaxseat.analyses._chunks.solve_chunk``, sweeps
    and branches); ``interrupt_at(k)`` makes the k-th call raise KeyboardInterrupt (an interrupted
    run), ``count()`` only counts (``n`` calls so far)."""

    def __init__(self, monkeypatch):
        from jaxseat.analyses import _chunks

        self._api, self._real, self._mp, self.n = _chunks, _chunks.solve_chunk, monkeypatch, 0

    def _patch(self, stop_at):
        def wrapped(*args, **kwargs):
            self.n += 1
            if self.n == stop_at:
                raise KeyboardInterrupt
            return self._real(*args, **kwargs)

        self.n = 0
        self._mp.setattr(self._api, "solve_chunk", wrapped)

    def interrupt_at(self, k: int):
        self._patch(k)

    def count(self):
        self._patch(None)


@pytest.fixture
def sweep_calls(monkeypatch):
    return SweepCalls(monkeypatch)
