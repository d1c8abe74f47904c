"""Sharding the grid axis over devices: with 4 forced host devices, the sharded sweep equals the
single-device sweep. Runs in a subprocess, because the device count is fixed when JAX starts."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from jaxseat import ConfigError, load_config

SCRIPT = textwrap.dedent(
    """
    import json
    import jax
    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import numpy as np
    import jaxseat
    from jaxseat.foam_block import build_foam_blocks
    from jaxseat.engine import grid_sharding, shard_leading

    assert jax.device_count() == 4, jax.devices()
    base = {
        "model": "foam_block",
        "foam_block": {"mass": [1.0, 1.5, 1.83, 2.5, 2.2, 1.2], "damping": 12.0},
        "excitation": {"accel_g": 0.1},
        "sweep": {"freq_hz": [2.0, 3.0, 4.0], "direction": "up", "harmonics": 2},
        "steady_state": {"transient_cycles": 8.0, "transient_seconds": 1.0},
        "run": {"progress": False, "chunk_size": 6},
    }
    out = {}
    for devices in (1, 4, "all"):
        cfg = {**base, "run": {**base["run"], "devices": devices}}
        ds = jaxseat.run(cfg)
        out[str(devices)] = ds["amplitude"].values.tolist()
    # The compiled sweep really runs sharded: its output lives on 4 devices.
    sh = grid_sharding(4)
    masses = jnp.asarray([1.0, 1.5, 1.83, 2.5])
    vals = {"mass": masses, "damping": jnp.full(4, 12.0), "viscoelastic": jnp.zeros(4),
            "area": jnp.full(4, 0.0762**2), "height": jnp.full(4, 0.0762)}
    blocks = build_foam_blocks({k: np.asarray(v) for k, v in vals.items()}, jaxseat.table1())
    models = shard_leading(blocks, sh)
    res = jaxseat.sweep_grid(models, shard_leading(jnp.full(4, 0.981), sh), jnp.asarray([3.0]),
                             jaxseat.SteadyStateSettings(harmonics=1, transient_cycles=4.0), "independent")
    out["devices_of_result"] = len(res.coeffs.sharding.device_set)
    print(json.dumps(out))
    """
)


@pytest.mark.slow  # ~24 s on one core; run by .ci/run with the slow tests
def test_sharded_sweep_equals_single_device():
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=4", "JAX_PLATFORMS": "cpu"}
    proc = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["devices_of_result"] == 4
    ref = out["1"]
    import numpy as np

    for key in ("4", "all"):
        diff = np.max(np.abs(np.asarray(out[key]) - np.asarray(ref)))
        assert diff <= 1e-12 * np.max(np.abs(ref)), (key, diff)


@pytest.mark.parametrize("value", [0, -2, "some", 2.5, True])
def test_bad_devices_setting_is_named(value):
    with pytest.raises(ConfigError, match="run.devices"):
        load_config({"model": "foam_block", "sweep": {"freq_hz": [3.0]}, "run": {"devices": value}})


def test_more_devices_than_visible_is_an_error():
    import jaxseat

    cfg = {"model": "foam_block", "sweep": {"freq_hz": [3.0]}, "run": {"devices": 64, "progress": False}}
    with pytest.raises(ConfigError, match="run.devices = 64"):
        jaxseat.run(cfg)
