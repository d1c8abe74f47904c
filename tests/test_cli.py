"""The command line as a user runs it: subprocesses of ``python -m jaxseat``, checked by output and files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import jax
import numpy as np
import pytest
import xarray as xr

import jaxseat
from jaxseat.cli import format_keys, format_summary, summarize
from jaxseat.io import read_frf_csv
from jaxseat.plots import plot_result

ROOT = Path(__file__).resolve().parents[1]
EQ_CONFIG = """model = "foam_block"
[foam_block]
mass = [1.0, 2.5]
[analysis]
kind = "equilibrium"
"""
FRF_CONFIG = """model = "foam_block"
[foam_block]
mass = 2.5
damping = 15.0
[excitation]
accel_g = 0.1
[sweep]
freq_hz = [2.0, 3.0, 4.0]
harmonics = 2
[steady_state]
transient_seconds = 2.0
transient_cycles = 5.0
max_windows = 8
tol = 1e-6
"""


def _cli(*args, cwd=None, env=None) -> subprocess.CompletedProcess:
    env = {**(os.environ if env is None else env), "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "jaxseat", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def eq_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("eq")
    cfg = d / "eq.toml"
    cfg.write_text(EQ_CONFIG)
    return d, cfg, _cli("run", str(cfg), "--plot")


def test_run_prints_summary_and_plots(eq_run):
    d, _, r = eq_run
    assert r.returncode == 0, r.stderr
    assert "foam_block equilibrium: mass=2" in r.stdout
    assert "compression" in r.stdout and "(fraction)" in r.stdout
    assert (d / "eq.nc").exists() and (d / "eq.png").stat().st_size > 10_000
    ds = xr.open_dataset(d / "eq.nc")
    # the printed compression is the stored one
    first = float(ds["compression"].values[0])
    assert f"{first:.6g}"[:6] in r.stdout


def test_run_json_and_quiet(eq_run, tmp_path):
    _, cfg, _ = eq_run
    r = _cli("run", str(cfg), "--json", "--out", str(tmp_path / "a.nc"))
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["analysis"] == "equilibrium" and s["sizes"] == {"mass": 2}
    ds = xr.open_dataset(tmp_path / "a.nc")
    np.testing.assert_allclose(s["values"]["compression"]["values"], ds["compression"].values, rtol=1e-5)
    q = _cli("run", str(cfg), "--quiet", "--out", str(tmp_path / "b.nc"))
    assert q.returncode == 0 and q.stdout == ""


def test_plot_command(eq_run, tmp_path):
    d, _, _ = eq_run
    r = _cli("plot", str(d / "eq.nc"), "--out", str(tmp_path / "f.png"))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    bad = _cli("plot", str(tmp_path / "missing.nc"))
    assert bad.returncode == 2 and "no such result file" in bad.stderr


def test_keys_command_and_reference_page():
    r = _cli("keys", "foam_block", "foam_block")
    assert r.returncode == 0, r.stderr
    assert "damping" in r.stdout and "[N s/m]" in r.stdout and ">= 0" in r.stdout
    assert r.stdout == format_keys("foam_block", "foam_block") + "\n"
    bad = _cli("keys", "foam_block", "nope")
    assert bad.returncode == 2 and "steady_state" in bad.stderr
    page = (ROOT / "docs" / "reference" / "config.md").read_text()
    # A fresh process: other tests register models of their own in this one.
    code = "from jaxseat.cli import config_reference_markdown as m; print(m(), end='')"
    fresh = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert page == fresh, "regenerate docs/reference/config.md with jaxseat.cli.config_reference_markdown()"


def test_keys_cover_every_section():
    text = format_keys()
    for secs in jaxseat.setups.schema_tables().values():
        for sec, rows in secs.items():
            assert f"[{sec}]" in text
            for row in rows:
                assert row["key"] in text


@pytest.mark.slow
def test_simulate_command_roundtrip(tmp_path):
    cfg = tmp_path / "truth.toml"
    cfg.write_text(FRF_CONFIG)
    r = _cli("simulate", str(cfg), "--out", str(tmp_path / "d.csv"), "--quiet")
    assert r.returncode == 0, r.stderr
    table = read_frf_csv(tmp_path / "d.csv")
    assert len(table["amplitude"]) == 6  # 3 frequencies x 2 harmonics
    ds = jaxseat.run(_dict(cfg))
    h1 = ds["amplitude"].sel(harmonic=1, direction="independent").squeeze().values
    np.testing.assert_allclose(np.sort(table["amplitude"][table["harmonic"] == 1]), np.sort(h1), rtol=1e-9)
    noisy = _cli(
        "simulate", str(cfg), "--out", str(tmp_path / "n.csv"), "--noise", "0.05", "--seed", "3", "--quiet"
    )
    assert noisy.returncode == 0, noisy.stderr
    tn = read_frf_csv(tmp_path / "n.csv")
    ratio = np.log(tn["amplitude"] / table["amplitude"])
    assert 0.005 < np.std(ratio) < 0.2 and "noise 0.05 (seed 3)" in noisy.stdout


def _dict(path):
    import tomllib

    raw = tomllib.loads(Path(path).read_text())
    raw["run"] = {"progress": False}
    return raw


def test_simulate_needs_no_amplitude_column():
    cfg = ROOT / "configs" / "examples" / "foam_block_fit.toml"
    rows = {"freq_hz": [3.0, 3.5], "accel_g": [0.01, 0.01], "harmonic": [1, 1]}
    out = jaxseat.simulate(cfg, rows)
    assert out["amplitude"].shape == (2,) and np.all(out["amplitude"] > 0) and out["failed"] == 0


def _continuation_like() -> xr.Dataset:
    n = 5
    f = np.array([[1.0, 2.0, 3.0, 2.5, 4.0]])
    amp = np.array([[1.0, 2.0, 5.0, 4.0, 1.0]]) * 1e-3
    return xr.Dataset(
        {
            "freq_hz": (("accel_g", "point"), f),
            "amplitude": (("accel_g", "point", "output", "harmonic"), amp[..., None, None], {"units": "m"}),
            "stable": (("accel_g", "point"), np.array([[1, 1, 1, 0, 1]], dtype=bool)),
            "n_points": (("accel_g",), [n]),
            "fold_freq_hz": (("accel_g", "fold"), [[3.0, 2.5]]),
            "fold_amplitude": (("accel_g", "fold"), [[5e-3, 4e-3]]),
            "period_doubling_freq_hz": (("accel_g", "period_doubling"), [[np.nan]]),
            "hysteresis_low_hz": (("accel_g",), [2.5]),
            "hysteresis_high_hz": (("accel_g",), [3.0]),
            "reached_end": (("accel_g",), [True]),
        },
        coords={"accel_g": [0.2], "output": ["displacement"], "harmonic": [1]},
        attrs={"model": "foam_block", "analysis": "frequency_response"},
    )


def test_summary_of_a_branch_names_folds_and_hysteresis(tmp_path):
    ds = _continuation_like()
    s = summarize(ds)
    (row,) = s["branches"]["levels"]
    assert row["folds_hz"] == [2.5, 3.0] and row["hysteresis_hz"] == [2.5, 3.0]
    assert row["max_amplitude"] == {"freq_hz": 3.0, "value": 0.005} and row["stable_fraction"] == 0.8
    text = format_summary(s)
    assert "folds at 2.5, 3 Hz" in text and "hysteresis 2.5-3 Hz" in text
    assert plot_result(ds, tmp_path / "b.png").stat().st_size > 10_000


def test_summary_gives_advice_for_unconverged_points():
    ds = xr.Dataset(
        {
            "amplitude": (("freq_hz", "harmonic"), np.ones((3, 1)), {"units": "m"}),
            "converged": (("freq_hz",), [True, False, False]),
            "status": (
                ("freq_hz",),
                np.array([0, 0, 2], dtype=np.int32),
                {"flag_meanings": "0=ok 2=max_steps_reached"},
            ),
        },
        coords={"freq_hz": [1.0, 2.0, 3.0], "harmonic": [1]},
        attrs={"model": "m", "analysis": "frequency_response"},
    )
    text = format_summary(summarize(ds))
    assert "converged: 1/3" in text
    assert "max_windows" in text and "max_steps" in text


def test_fit_problems_of_the_same_shapes_share_one_compiled_kernel():
    """jit caches on the pytree structure (static fields included): equal structures, one compile."""
    from jaxseat.identification._fit import _table_of, build_problem
    from jaxseat.setups import load_config

    cfg = ROOT / "configs" / "examples" / "foam_block_fit.toml"
    spec = load_config(cfg)
    table = _table_of(spec, None, cfg.parent)
    p1 = build_problem(spec, table)[0]
    other = {**table, "amplitude": table["amplitude"] * 1.1}  # other data values, same shapes
    p2 = build_problem(load_config(cfg), other)[0]
    assert jax.tree.structure(p1) == jax.tree.structure(p2)
    assert hash(jax.tree.structure(p1)) == hash(jax.tree.structure(p2))


def _figure_of(monkeypatch, module, ds):
    figs = []
    monkeypatch.setattr(module, "save_png", lambda fig, path, dpi=130: figs.append(fig) or path)
    plot_result(ds, "unused.png")
    (fig,) = figs
    return fig


def test_ride_and_transient_figures_have_no_empty_panel(monkeypatch):
    """plot_result on a ride and on a seat transient: every panel draws data, with units."""
    from jaxseat.plots import _ride_result, _transient

    t = np.linspace(0.0, 2.0, 401)
    rng = np.random.default_rng(0)
    ride = xr.Dataset(
        {
            "floor_accel_z": (("seed", "time"), rng.standard_normal((2, t.size)), {"units": "m/s^2"}),
            "seat_accel_z": (("seed", "time"), rng.standard_normal((2, t.size)), {"units": "m/s^2"}),
            "weighted_rms": (("seed", "signal"), [[0.5, 0.4], [0.6, 0.45]], {"units": "m/s^2"}),
            "SEAT": (("seed",), [0.8, 0.75], {"units": "1"}),
            "SEAT_linear": (("seed",), [0.78, 0.78], {"units": "1"}),
        },
        coords={"seed": [0, 1], "time": t, "signal": ["floor_accel_z", "seat_accel_z"]},
        attrs={"analysis": "ride", "model": "foam_block"},
    )
    fig = _figure_of(monkeypatch, _ride_result, ride)
    assert len(fig.get_axes()) == 3 and all(ax.lines for ax in fig.get_axes())
    assert "m/s^2" in fig.get_axes()[0].get_ylabel()
    wiggle = 1e-3 * np.sin(2 * np.pi * 5 * t)
    points = np.zeros((t.size, 7, 2)) + wiggle[:, None, None]
    seat = xr.Dataset(
        {
            "points": (("time", "point", "axis"), points, {"units": "m"}),
            "segment_angle": (("time", "segment"), np.stack([wiggle] * 3, -1), {"units": "deg"}),
            "floor_force": (("time",), 88 + wiggle, {"units": "N"}),
            "kinetic_energy": (("time",), wiggle**2, {"units": "J"}),
            "total_energy": (("time",), 0 * t, {"units": "J"}),
        },
        coords={
            "time": t,
            "point": ["neck", "hip", "knee", "foot", "torso_com", "femur_com", "shin_com"],
            "point_label": ("point", ["A", "B", "C", "D", "G1", "G2", "G3"]),
            "segment": ["torso", "femur", "shin"],
            "axis": ["x", "z"],
        },
        attrs={"analysis": "transient", "model": "seat_occupant", "solver_ok": 1},
    )
    fig = _figure_of(monkeypatch, _transient, seat)
    axes = fig.get_axes()
    assert len(axes) == 4 and all(ax.lines for ax in axes)
    assert "(mm)" in axes[0].get_ylabel() and "(deg)" in axes[1].get_ylabel()
    assert {ln.get_label() for ln in axes[0].lines} >= {"hip z", "neck x", "knee z", "foot x"}


def test_summary_of_seat_equilibria_and_modes_reads_as_text():
    """A seat equilibrium grid with a failed point says why and what to change; a coordinate
    vector prints entry by entry with its units; modes print with their dominant motion."""
    eq = xr.Dataset(
        {
            "q": (("coordinate",), [0.115, 0.121, 1.93, 0.136, -0.557], {"units": "m, m, rad, rad, rad"}),
            "converged": (("t",), [True, False, True]),
            "stable": (("t",), [True, False, False]),
            "plausible": (("t",), [True, False, True]),
        },
        coords={
            "t": [0.04, 0.05, 0.06],
            "coordinate": ["xi", "zeta", "theta1", "theta2", "theta3"],
            "coordinate_units": ("coordinate", ["m", "m", "rad", "rad", "rad"]),
        },
        attrs={"model": "seat_occupant", "analysis": "equilibrium"},
    )
    text = format_summary(summarize(eq))
    assert "converged: 2/3" in text
    assert "1 equilibrium not found: no stable, plausible equilibrium" in text and "narrow" in text
    assert "1 not stable: the equilibrium is a saddle" in text
    assert "xi 0.115 m, zeta 0.121 m, theta1 1.93 rad" in text
    modes = xr.Dataset(
        {
            "natural_frequency": (("variant", "mode"), [[1.72, 3.79], [2.69, 6.07]], {"units": "Hz"}),
            "mode_label": (("variant", "mode"), [["pitch", "knee/leg"], ["pitch", "knee/leg"]]),
        },
        coords={"variant": ["elastic", "viscoelastic"], "mode": [1, 2]},
        attrs={"model": "seat_occupant", "analysis": "modes"},
    )
    s = summarize(modes)
    assert s["modes"]["viscoelastic"][1] == {"mode": 2, "freq_hz": 6.07, "motion": "knee/leg"}
    assert "modes (viscoelastic): 1 2.69 Hz pitch; 2 6.07 Hz knee/leg" in format_summary(s)


@pytest.mark.parametrize("harmonics", [(1,), (1, 2), (1, 2, 3)])
def test_fit_diagnostics_figure_has_no_empty_panel(monkeypatch, harmonics):
    """Issue 15, item 8: every axes of the fit diagnostics PNG draws something (data panels, loss
    history, Fisher eigenvalues), whatever the number of data panels."""
    from types import SimpleNamespace

    from jaxseat.plots import _fit, plot_fit

    f = np.tile([2.0, 3.0, 4.0], len(harmonics))
    h = np.repeat(harmonics, 3)
    data = {
        "output": np.array(["displacement"] * f.size),
        "harmonic": h,
        "freq_hz": f,
        "accel_g": np.full(f.size, 0.1),
        "direction": np.array(["independent"] * f.size),
        "amplitude": 1e-3 / h,
    }
    result = SimpleNamespace(
        data=data,
        fitted={"amplitude": data["amplitude"] * 1.01},
        initial={"amplitude": data["amplitude"] * 2.0},
        optimum=SimpleNamespace(
            history_starts=np.geomspace(1.0, 1e-4, 12)[:, None] * [1.0, 2.0],
            loss_starts=np.array([1e-4, 2e-4]),
            iterations=np.array([5, 7]),
            eigenvalues=np.array([3.0, 300.0]),
        ),
        params={"foam_block.damping": 15.0},
        stderr={"foam_block.damping": 0.04},
        identifiable={"foam_block.damping": True},
    )
    figs = []
    monkeypatch.setattr(_fit, "save_png", lambda fig, path, dpi=110: figs.append(fig) or path)
    plot_fit(result, "unused.png")
    visible = [ax for ax in figs[0].get_axes() if ax.get_visible()]
    assert len(visible) == len(harmonics) + 2
    assert all(ax.lines or ax.patches for ax in visible)
    assert len(figs[0].get_axes()) - len(visible) <= 1  # at most one hidden cell, never a row


def test_summary_lists_response_ratios_with_their_peaks():
    """Ratios that come with a phase (the seat's transmissibility, apparent mass) get peaks like
    the amplitudes; per-point shapes (point_motion) do not clutter the summary."""
    f = np.array([2.0, 3.0, 4.0, 5.0, 6.0])
    bump = np.array([1.0, 3.0, 1.5, 4.0, 1.0])
    ds = xr.Dataset(
        {
            "hip_z": (("freq_hz", "harmonic"), bump[:, None] * 1e-4, {"units": "m"}),
            "sth_vertical": (("freq_hz",), bump, {"units": "1"}),
            "sth_vertical_phase": (("freq_hz",), 0 * f, {"units": "rad"}),
            "point_motion": (("freq_hz", "point"), np.ones((5, 2)), {"units": "m"}),
            "point_motion_phase": (("freq_hz", "point"), np.zeros((5, 2)), {"units": "rad"}),
        },
        coords={"freq_hz": f, "harmonic": [1], "point": ["neck", "hip"]},
        attrs={"model": "seat_occupant", "analysis": "frequency_response"},
    )
    s = summarize(ds)
    assert set(s["peaks"]) == {"hip_z", "sth_vertical"}
    (row,) = s["peaks"]["sth_vertical"]["levels"]
    assert sorted(p["freq_hz"] for p in row["peaks"]) == [3.0, 5.0]
    assert "sth_vertical peaks [Hz: 1]" in format_summary(s)


@pytest.mark.slow
def test_run_keeps_its_sweep_program_in_the_compile_cache(tmp_path):
    """The CLI's compile cache (``--cache-dir``) gets the sweep program: with equinox's runtime
    checks as NaN it holds no Python callback, which JAX would refuse to cache. ``off``: no cache."""
    cfg = tmp_path / "frf.toml"
    cfg.write_text(FRF_CONFIG)
    env = {k: v for k, v in os.environ.items() if k not in ("EQX_ON_ERROR", "JAXSEAT_CACHE_DIR")}
    cache = tmp_path / "xla"
    r = _cli("--cache-dir", str(cache), "run", str(cfg), "--quiet", env=env)
    assert r.returncode == 0, r.stderr
    names = [p.name for p in cache.iterdir()]
    assert any(n.startswith("jit__sweep_grid") for n in names), names
    r = _cli("--cache-dir", "off", "run", str(cfg), "--quiet", "--out", str(tmp_path / "b.nc"), env=env)
    assert r.returncode == 0, r.stderr
    with xr.open_dataset(tmp_path / "frf.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        np.testing.assert_array_equal(a["amplitude"].values, b["amplitude"].values)


def test_reproduce_refuses_fewer_than_one_job(tmp_path):
    from jaxseat.reproduce import reproduce

    with pytest.raises(ValueError, match="jobs must be >= 1"):
        reproduce(tmp_path, progress=False, jobs=0)
    r = _cli("reproduce", "--out", str(tmp_path), "--jobs", "0")
    assert r.returncode == 2 and "--jobs: must be >= 1" in r.stderr


def test_cache_dir_off_and_unwritable(tmp_path):
    """``off`` keeps no cache; a directory that cannot be made is an error naming it and the fix."""
    from jaxseat import enable_compile_cache

    assert enable_compile_cache("off") is None
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OSError, match="JAXSEAT_CACHE_DIR"):
        enable_compile_cache(str(blocker / "xla"))


def test_a_two_dimensional_summary_table_labels_its_columns():
    ds = xr.Dataset(
        {"SEAT": (("occupant", "input"), np.array([[1.1641, 3.2954], [1.1915, 0.7553]]), {"units": "1"})},
        coords={"occupant": ["mannequin", "person"], "input": ["EM1", "ISO 8608 C, 80 km/h"]},
        attrs={"model": "seat_occupant", "analysis": "seated_person"},
    )
    lines = format_summary(summarize(ds)).splitlines()
    header = next(i for i, line in enumerate(lines) if "EM1" in line)
    assert "ISO 8608 C, 80 km/h" in lines[header]
    assert lines[header + 1].split() == ["mannequin", "1.1641", "3.2954"]
