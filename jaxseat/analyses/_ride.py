"""``analysis.kind = "ride"`` for any model: the nonlinear model under a floor signal, with ISO metrics.

Each grid point (model parameters × excitation grid) starts at the model's static equilibrium
(``initial_state``) and is integrated with diffrax under a ``SampledSignal``
(after the lead-in of a periodic record), saving at the signal's rate. A ride that leaves the
model's valid range (``in_valid_range``, e.g. a foam strain
beyond ``strain_max``) stops there with status ``OUT_OF_RANGE`` (NaN metrics), the time it left in
``out_of_range_time``. The absolute accelerations of
the setup's ride outputs (``ride_signals``) are the second time
derivatives of the model's outputs along its vector field (nested ``jax.jvp``), plus the floor
acceleration for outputs relative to the base (vertically, or fore-aft for a signal whose third
entry is ``"x"``). A fore-aft floor record (``accel_x`` of a measured signal) drives the models
that have a fore-aft freedom (``base_axes`` holds "x", the seat); a vertical-only model (the foam
block) is not driven by it, which the Dataset's ``fore_aft_input`` attribute says. Per point and
signal: Wk (vertical) / Wd (fore-aft)
weighted r.m.s., MTVV, VDV and crest factor; SEAT (r.m.s. and VDV forms, ISO 10326-1) and the
spectral shortcut ``SEAT_linear`` of the model linearized about equilibrium.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..comfort import crest_factor, mtvv, rms, vdv, weighted
from ..engine import (
    RIDE_STATUSES,
    SampledSignal,
    Status,
    SteadyStateModel,
    SteadyStateSettings,
    flag_meanings,
)
from ..io import RunSpec, coords_for, unflatten, variable
from ..setups import Setup, model_parameters, point_values
from ._chunks import run_chunks
from ._ride_linear import linear_ride_response
from ._ride_signals import EXCITATION_UNITS, FloorSignals, floor_signals
from ._settings import steady_settings

_SOLVERS = {"tsit5": diffrax.Tsit5, "dopri5": diffrax.Dopri5, "dopri8": diffrax.Dopri8}
WEIGHTING = {"z": "Wk", "x": "Wd"}
ACCEL_BATCH = 2048  # samples per batch of the output accelerations (bounds the memory of long rides)


class RideOptions(eqx.Module):
    """Static options of one ride solve (changing one recompiles)."""

    picks: tuple[int, ...] = eqx.field(static=True)
    relative: tuple[float, ...] = eqx.field(static=True)
    fs: float = eqx.field(static=True)
    lead: int = eqx.field(static=True)
    settings: SteadyStateSettings = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    relative_x: tuple[float, ...] = eqx.field(static=True, default=())


def output_accelerations(model: SteadyStateModel, drive, aux, picks, t, y) -> jax.Array:
    """d²/dt² of the outputs ``picks`` at (t, y) along the vector field (nested jvp), in output
    units per s²."""
    idx = jnp.asarray(picks)

    def flow(tt, yy):
        return model.vector_field(tt, yy, drive, aux)

    def out(tt, yy):
        return model.outputs(tt, yy, drive, aux)[idx]

    def rate(tt, yy):
        return jax.jvp(out, (tt, yy), (jnp.ones_like(tt), flow(tt, yy)))[1]

    return jax.jvp(rate, (t, y), (jnp.ones_like(t), flow(t, y)))[1]


def ride_one(model: SteadyStateModel, floor: jax.Array, opt: RideOptions):
    """One ride: (absolute accelerations (k, n) in m/s², linearized ones (k, n), status, steps,
    the time (s, on the record's axis) at which it left the valid range: NaN if it did not).

    ``floor`` holds ``lead + n`` vertical floor samples (m/s²) at ``1/fs`` spacing, or (2, lead + n):
    the vertical and the fore-aft floor samples."""
    aux = model.prepare()
    y0 = model.initial_state(aux)
    dt = 1.0 / opt.fs
    floor_x = None
    if floor.ndim == 2:
        floor, floor_x = floor[0], floor[1]
    drive = SampledSignal(floor, dt, floor_x)
    n = floor.shape[-1] - opt.lead
    ts = (opt.lead + jnp.arange(n)) * dt
    s = opt.settings
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, args: model.vector_field(t, y, drive, aux)),
        _SOLVERS[s.solver](),
        t0=0.0,
        t1=ts[-1],
        dt0=0.25 * dt,
        y0=y0,
        saveat=diffrax.SaveAt(ts=ts, t1=True),  # t1: where an event stopped the ride
        # Steps land on the samples: between two the drive is linear, so no step straddles a kink.
        stepsize_controller=diffrax.ClipStepSizeController(
            diffrax.PIDController(rtol=s.rtol, atol=s.atol), step_ts=jnp.arange(floor.shape[-1]) * dt
        ),
        max_steps=opt.max_steps,
        # Stop where the state leaves the model's valid range (e.g. a foam strain past the stress
        # law's fitted range): the rest of the ride would follow extrapolated laws.
        event=diffrax.Event(lambda t, y, args, **kw: ~model.in_valid_range(y, aux)),
        throw=False,
    )
    # the end of the step that found the state outside (the t1 save; samples not reached are inf)
    t_stop = jnp.max(jnp.where(jnp.isfinite(sol.ts), sol.ts, -jnp.inf)) - opt.lead * dt
    ys = jax.tree.map(lambda y: y[:n], sol.ys)  # the samples (a stopped ride's are masked below)
    # in batches of samples: all at once, 32 seat records of 60 s at 1 kHz needed 34 GB
    acc = jax.lax.map(
        lambda ty: output_accelerations(model, drive, aux, opt.picks, *ty),
        (ts, ys),
        batch_size=ACCEL_BATCH,
    )
    rel = jnp.asarray(opt.relative)
    acc = acc.T + rel[:, None] * floor[None, opt.lead :]
    if floor_x is None or "x" not in model.base_axes:
        lin = linear_ride_response(model, floor[opt.lead :], opt.fs, opt.picks, rel, aux)
    else:
        rel_x = jnp.asarray(opt.relative_x or (0.0,) * len(opt.picks))
        acc = acc + rel_x[:, None] * floor_x[None, opt.lead :]
        lin = linear_ride_response(
            model, floor[opt.lead :], opt.fs, opt.picks, rel, aux, floor_x[opt.lead :], rel_x
        )
    code = jnp.select(
        [
            sol.result == diffrax.RESULTS.successful,
            sol.result == diffrax.RESULTS.event_occurred,
            sol.result == diffrax.RESULTS.max_steps_reached,
        ],
        [int(Status.OK), int(Status.OUT_OF_RANGE), int(Status.MAX_STEPS)],
        int(Status.SOLVER_FAILED),
    )
    code = jnp.where((code == int(Status.OK)) & ~jnp.all(jnp.isfinite(acc)), int(Status.NONFINITE), code)
    acc = jnp.where(code == int(Status.OK), acc, jnp.nan)  # a flagged ride has no signals
    steps = sol.stats["num_steps"] + sol.stats["num_rejected_steps"]
    t_out = jnp.where(code == int(Status.OUT_OF_RANGE), t_stop, jnp.nan)
    return acc, lin, code, steps, t_out


@eqx.filter_jit
def _ride_batch(models, floors, opt: RideOptions):
    return jax.vmap(ride_one, in_axes=(0, 0, None))(models, floors, opt)


def ride_metrics(signals: np.ndarray, axes: tuple[str, ...], fs: float) -> dict[str, np.ndarray]:
    """Weighted r.m.s. (m/s²), MTVV (m/s²), VDV (m/s^1.75), crest factor (1) of (..., signal, n)
    accelerations; signal i is weighted by ``WEIGHTING[axes[i]]`` (a periodic record)."""
    w = jnp.stack([weighted(signals[..., i, :], fs, WEIGHTING[a]) for i, a in enumerate(axes)], -2)
    return {
        "weighted_rms": np.asarray(rms(w)),
        "mtvv": np.asarray(mtvv(w, fs)),
        "vdv": np.asarray(vdv(w, fs)),
        "crest_factor": np.asarray(crest_factor(w)),
    }


@dataclass
class RideKernel:
    """One chunk of rides (the floors travel through the chunk loop as its 'accels')."""

    opt: RideOptions
    n: int
    desc: str = "ride"
    unit: str = "chunk"
    steps: int = 1
    bucket: bool = False
    dims: dict = field(default_factory=dict)

    def __post_init__(self):
        self.dims = {
            "accel": ("ride_signal", "time"),
            "accel_linear": ("ride_signal", "time"),
            "status": (),
            "steps": (),
            "out_of_range_time": (),
        }

    def solve(self, models, floors, progress) -> dict[str, np.ndarray]:
        acc, lin, code, steps, t_out = _ride_batch(models, floors, self.opt)
        return {
            "accel": np.asarray(acc),
            "accel_linear": np.asarray(lin),
            "status": np.asarray(code).astype(np.int32),
            "steps": np.asarray(steps).astype(np.int64),
            "out_of_range_time": np.asarray(t_out),
        }


def _options(setup: Setup, spec: RunSpec, sig: FloorSignals):
    names = setup.output_names
    rides = setup.ride_signals()
    picks = tuple(names.index(out) for _, out, _ in rides)
    relative = tuple(1.0 if rel is True or rel == "z" else 0.0 for _, _, rel in rides)
    relative_x = tuple(1.0 if rel == "x" else 0.0 for _, _, rel in rides)
    settings = steady_settings(spec)
    steps = max(settings.max_steps, 8 * sig.accel_z.shape[-1])
    return rides, RideOptions(picks, relative, sig.fs, sig.lead, settings, steps, relative_x)


def ride(setup: Setup, spec: RunSpec, out: Path | None, show: bool) -> xr.Dataset:
    """The ride Dataset of every point of (model grid × excitation grid)."""
    t0 = time.perf_counter()
    sig = floor_signals(spec)
    mgrid, mvalues = point_values(spec, model_parameters(spec))
    models_m = setup.build(spec, mvalues)
    n_exc = sig.accel_z.shape[0]
    n_m = len(next(iter(mvalues.values()))) if mvalues else 1
    idx = np.arange(n_m * n_exc)
    models = jax.tree.map(lambda x: x[idx // n_exc], models_m)
    floors = sig.accel_z[idx % n_exc]
    driven_x = sig.accel_x is not None and "x" in setup.model_class.base_axes
    # (points, 2, samples): the vertical and the fore-aft floor records of every point
    inputs = np.stack([floors, sig.accel_x[idx % n_exc]], 1) if driven_x else floors
    rides, opt = _options(setup, spec, sig)
    flat, _ = run_chunks(spec, models, inputs, RideKernel(opt, sig.n), out, show)
    grid = {**mgrid, **sig.grid}
    ds = ride_dataset(spec, grid, sig, floors[:, sig.lead :], rides, flat, t0)
    if sig.accel_x is not None:
        ds.attrs["fore_aft_input"] = (
            "floor_accel_x drives the model fore-aft (its seat frame moves with the floor)"
            if driven_x
            else f"floor_accel_x is stored but does not drive model = {setup.model!r}: it has no "
            "fore-aft freedom (vertical input only)"
        )
    return ds


def ride_dataset(spec, grid, sig: FloorSignals, floors, rides, flat, t0) -> xr.Dataset:
    """Labeled ride results (see the module docstring)."""
    g = tuple(grid)
    gt = (*g, "time")
    names = ("floor_accel_z", *(r[0] for r in rides))
    axes = ("z", *(r[0].split("_")[-1] for r in rides))
    signals = np.concatenate([floors[:, None], flat["accel"]], 1)
    linear = np.concatenate([floors[:, None], flat["accel_linear"]], 1)
    data = {
        nm: variable(gt, unflatten(signals[:, i], grid), "m/s^2", doc)
        for i, (nm, doc) in enumerate(zip(names, _docs(rides), strict=True))
    }
    if sig.accel_x is not None:
        n_m = floors.shape[0] // sig.accel_x.shape[0]
        ax = np.tile(sig.accel_x[:, sig.lead :], (n_m, 1))
        data["floor_accel_x"] = variable(gt, unflatten(ax, grid), "m/s^2", "fore-aft floor acceleration")
    units = {"weighted_rms": "m/s^2", "mtvv": "m/s^2", "vdv": "m/s^1.75", "crest_factor": "1"}
    docs = {
        "weighted_rms": "frequency-weighted r.m.s. (ISO 2631-1)",
        "mtvv": "maximum transient vibration value, 1 s linear running r.m.s.",
        "vdv": "vibration dose value (integral of a_w^4)^(1/4)",
        "crest_factor": "max |a_w| / weighted r.m.s.",
    }
    gs = (*g, "signal")
    for k, v in ride_metrics(signals, axes, sig.fs).items():
        data[k] = variable(gs, unflatten(v, grid), units[k], docs[k])
    lin_rms = ride_metrics(linear, axes, sig.fs)["weighted_rms"]
    w = data["weighted_rms"].values
    vd = data["vdv"].values
    data["SEAT"] = variable(
        g, _ratio(w[..., 1], w[..., 0]), "1", "seat effective amplitude transmissibility, Wk r.m.s."
    )
    data["SEAT_vdv"] = variable(
        g, _ratio(vd[..., 1], vd[..., 0]), "1", "SEAT from the Wk vibration dose values"
    )
    lin = unflatten(_ratio(lin_rms[:, 1], lin_rms[:, 0]), grid)
    data["SEAT_linear"] = variable(g, lin, "1", "SEAT of the model linearized about its static equilibrium")
    data["status"] = variable(
        g,
        unflatten(flat["status"], grid),
        "1",
        "solver status code",
        flag_meanings=flag_meanings(RIDE_STATUSES),
    )
    data["solver_steps"] = variable(g, unflatten(flat["steps"], grid), "1", "accepted + rejected steps")
    data["out_of_range_time"] = variable(
        g,
        unflatten(flat["out_of_range_time"], grid),
        "s",
        "time at which the ride left the model's valid range (status 7): the end of the solver step "
        "that found it outside, on the time axis (negative: in the lead-in); NaN for other statuses",
    )
    coords = {
        **coords_for(grid, {**spec.units, **EXCITATION_UNITS}),
        "time": xr.Variable("time", np.arange(sig.n) / sig.fs, {"units": "s"}),
        "signal": xr.Variable("signal", list(names)),
        "weighting": xr.Variable("signal", [WEIGHTING[a] for a in axes]),
    }
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["sample_rate_hz"] = sig.fs
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    return ds


def _ratio(num, den):
    """num / den, NaN where the floor's vertical value is 0 (SEAT is undefined without vertical
    input, e.g. a fore-aft-only record)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def _docs(rides) -> list[str]:
    out = ["vertical floor acceleration"]
    for name, output, rel in rides:
        base = ""
        if rel is True or rel == "z":
            base = " plus the floor acceleration"
        elif rel == "x":
            base = " plus the fore-aft floor acceleration"
        out.append(f"absolute acceleration {name}: d2/dt2 of output '{output}'{base}")
    return out


MAX_LISTED = 6  # rides that left the range named in a summary or figure note


def value_text(x) -> str:
    """A grid coordinate value as short text ('7', '0.5', a name)."""
    v = np.asarray(x).item()
    return f"{v:g}" if isinstance(v, float | int) else str(v)


def out_of_range_rides(ds: xr.Dataset) -> list[tuple[dict, float]]:
    """({grid dimension: value}, time in s) of every ride that left the model's valid range
    (status 7), in grid order; the time is NaN where the result does not record it (results
    written before ``out_of_range_time``), negative where it left in the lead-in."""
    if "status" not in ds:
        return []
    st = ds["status"]
    t = ds["out_of_range_time"] if "out_of_range_time" in ds else xr.full_like(st, np.nan, dtype=float)
    out = []
    for idx in np.argwhere(np.asarray(st.values) == int(Status.OUT_OF_RANGE)):
        sel = dict(zip(st.dims, (int(i) for i in idx), strict=True))
        where = {d: np.asarray(ds[d].values[i]).item() for d, i in sel.items()}
        out.append((where, float(t.isel(sel))))
    return out


def left_text(where: dict, t: float) -> str:
    """'scale = 10, seed = 0 left at t = 3.21 s' ('in the lead-in' for a negative time, 'time not
    recorded' for NaN; no grid: 'left at t = 3.21 s')."""
    at = ", ".join(f"{d} = {value_text(v)}" for d, v in where.items())
    if not np.isfinite(t):
        return f"{at} left (time not recorded)".lstrip()
    return f"{at} left at t = {t:.3g} s".lstrip() + (" (in the lead-in)" if t < 0 else "")
