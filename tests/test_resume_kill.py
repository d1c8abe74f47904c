"""A run killed with SIGKILL mid-grid resumes from its finished chunks and gives the same dataset."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

import jaxseat

CONFIG = """
model = "foam_block"
[foam_block]
mass = [1.0, 1.3, 1.6, 1.9, 2.2, 2.5]
damping = 15.0
[excitation]
accel_g = 0.05
[sweep]
freq_hz = { start = 2.0, stop = 6.0, step = 0.4 }
harmonics = 2
[steady_state]
transient_seconds = 4.0
[run]
chunk_size = 1
bucket = "none"
"""


def _cli(*args):
    return [sys.executable, "-m", "jaxseat", *args]


@pytest.mark.slow  # ~30 s (two CLI processes and an in-process run); default:
# test_api's test_interrupted_run_keeps_finished_chunks_and_resumes covers resuming from chunks
def test_sigkill_then_resume_equals_uninterrupted_run(tmp_path):
    cfg = tmp_path / "grid.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "grid.nc"
    parts = tmp_path / "grid.nc.parts"
    proc = subprocess.Popen(_cli("run", str(cfg), "--out", str(out), "--quiet"), cwd=tmp_path)
    deadline = time.monotonic() + 240
    try:
        while not (parts / "chunk_00000.nc").exists():
            assert proc.poll() is None, "the run ended before its first chunk was stored"
            assert time.monotonic() < deadline, "no chunk after 240 s"
            time.sleep(0.005)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not out.exists(), "the run finished before the kill; the test needs more chunks"
    done = sorted(p.name for p in parts.glob("chunk_*.nc"))
    assert 1 <= len(done) < 6

    again = subprocess.run(_cli("run", str(cfg), "--out", str(out), "--quiet"), cwd=tmp_path, check=True)
    assert again.returncode == 0
    assert out.exists() and not parts.exists()
    resumed = xr.open_dataset(out).load()
    whole = jaxseat.run(str(cfg), progress=False)
    for k in whole.data_vars:
        a, b = resumed[k].values, whole[k].values
        if np.issubdtype(b.dtype, np.floating):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0, equal_nan=True, err_msg=k)
        else:
            np.testing.assert_array_equal(a.astype(b.dtype), b, err_msg=k)


@pytest.mark.parametrize("bad", ["not a dataset", ""])
def test_final_netcdf_is_written_atomically(tmp_path, bad):
    """to_netcdf writes beside the target and renames: an old file is replaced whole, and a failed
    write leaves the previous file and no temporary behind."""
    from jaxseat.io import to_netcdf

    path = tmp_path / "r.nc"
    to_netcdf(xr.Dataset({"x": ("a", np.arange(3.0))}), path)
    with pytest.raises(Exception):  # noqa: B017 - any failure of the writer
        to_netcdf(bad, path)
    assert xr.open_dataset(path)["x"].values.tolist() == [0.0, 1.0, 2.0]
    assert [p.name for p in tmp_path.iterdir()] == ["r.nc"]
