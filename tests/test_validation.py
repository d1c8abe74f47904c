"""The library validates like the config: constructors reject bad concrete values, traced values pass."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxseat
from jaxseat.io import ConfigError


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"mass": -2.0}, "FoamBlock.mass must be > 0 kg, got -2.0 (config key foam_block.mass)"),
        ({"mass": 2.5, "damping": -1.0}, "FoamBlock.damping must be >= 0 N s/m"),
        ({"mass": 2.5, "area": 0.0}, "FoamBlock.area must be > 0 m^2"),
        ({"mass": 2.5, "height": float("nan")}, "FoamBlock.height must be > 0 m"),
        ({"mass": 2.5, "viscoelastic": 2.0}, "FoamBlock.viscoelastic must be in [0, 1]"),
        ({"mass": [1.0, -1.0]}, "got -1.0"),
    ],
)
def test_foam_block_rejects(kwargs, message):
    with pytest.raises(ValueError) as info:
        jaxseat.FoamBlock(**kwargs)
    assert message in str(info.value)


def test_same_rule_as_the_config():
    """The config's message and the constructor's name the same key and rule."""
    with pytest.raises(ConfigError) as cfg:
        jaxseat.load_config({"model": "foam_block", "foam_block": {"mass": -2.0}})
    with pytest.raises(ValueError) as lib:
        jaxseat.FoamBlock(mass=-2.0)
    assert "foam_block.mass" in str(cfg.value) and "foam_block.mass" in str(lib.value)
    assert "> 0 kg" in str(cfg.value) and "> 0 kg" in str(lib.value)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"freq_hz": 0, "accel": 1.0}, "Harmonic.freq_hz must be finite and > 0 Hz, got 0.0"),
        ({"freq_hz": -3.0, "accel": 1.0}, "Harmonic.freq_hz"),
        ({"freq_hz": 3.0, "accel": float("inf")}, "Harmonic.accel must be finite"),
        ({"freq_hz": 3.0, "accel": 1.0, "phase": float("nan")}, "Harmonic.phase must be finite"),
    ],
)
def test_harmonic_rejects(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        jaxseat.Harmonic(**kwargs)


def test_traced_values_are_left_alone():
    # under jit / vmap / grad the fields are tracers: no check, no error (NaN propagates instead)
    strain = jax.jit(lambda m: jaxseat.FoamBlock(m).equilibrium_strain())(-1.0)
    assert np.isnan(float(strain))
    masses = jax.vmap(lambda m: jaxseat.FoamBlock(m).mass)(jnp.asarray([1.0, 2.0]))
    np.testing.assert_allclose(masses, [1.0, 2.0])
    d = jax.grad(lambda f: jaxseat.Harmonic(f, 1.0).velocity(0.1))(2.0)
    assert np.isfinite(float(d))


@settings(max_examples=30, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True, width=64))
def test_foam_block_mass_property(m):
    ok = np.isfinite(m) and m > 0
    if ok:
        assert float(jaxseat.FoamBlock(m).mass) == m
    else:
        with pytest.raises(ValueError, match="FoamBlock.mass"):
            jaxseat.FoamBlock(m)


def _slips():
    block = jaxseat.FoamBlock(mass=2.5)
    drive = jaxseat.Harmonic(3.0, 0.98)
    s = jaxseat.SteadyStateSettings()
    freqs = jnp.asarray([2.0, 3.0])
    return [
        # the method in the progress slot, the direction's neighbours by position
        ("sweep", lambda: jaxseat.sweep(block, 0.98, freqs, s, "up", None, "shooting")),
        # warm-up cycles and iteration counts (same-typed ints) by position
        ("shooting", lambda: jaxseat.shooting(block, drive, None, s, None, 5, 20)),
        ("steady_state", lambda: jaxseat.steady_state(block, drive, None, s, None, True)),
        ("run", lambda: jaxseat.run({"model": "foam_block"}, None, False)),
        # the model's prepared aux and a start by position after the two settings
        ("harmonic_balance", lambda: jaxseat.harmonic_balance(block, drive, s, None, None, None)),
        # the progress flag by position after the data
        ("fit", lambda: jaxseat.fit({"model": "foam_block"}, None, True)),
    ]


@pytest.mark.parametrize("name, call", _slips(), ids=[n for n, _ in _slips()])
def test_positional_slips_raise_type_error(name, call):
    """Parameters where a positional slip is likely are keyword-only: the slip fails at once,
    naming the function and the positional count, before anything is computed."""
    with pytest.raises(TypeError, match=rf"{name}\(\) takes from \d to \d positional arguments"):
        call()


def test_defaults_agree_with_the_documentation():
    """Issue 15, item 9: the foam block's damping default is one number in the constructor, the
    config schema and the docs, and the compression says it is a fraction."""
    import inspect
    from pathlib import Path

    from jaxseat.foam_block._setup import FOAM_BLOCK_KEYS

    root = Path(__file__).resolve().parents[1]
    default = inspect.signature(jaxseat.FoamBlock).parameters["damping"].default
    assert default == FOAM_BLOCK_KEYS["damping"].default == 10.0
    assert "damping = 10.0" in (root / "docs" / "configuration.md").read_text()
    assert (
        "| `damping` | grid_float | N s/m | `10.0` |"
        in (root / "docs" / "reference" / "config.md").read_text()
    )
    eq = jaxseat.run(
        {"model": "foam_block", "foam_block": {"mass": 2.5}, "analysis": {"kind": "equilibrium"}}
    )
    assert eq["compression"].attrs["units"] == "1" and "fraction" in eq["compression"].attrs["long_name"]
    assert 0 < float(eq["compression"]) < 1
