"""Seat design by gradient: minimize the seat's SEAT over foam thickness, foam stiffness and damping.

The objective is the spectral shortcut of the ride analysis (``jaxseat.analyses.linear_seat_value``):
the H-point transmissibility of the seat-occupant model linearized about its static equilibrium,
weighted by Wk and the floor PSD. Two inputs: the EN 13490 / ISO 7096 class EM6 (its energy lies at
6.5-9 Hz, where this foam seat's vertical resonance sits, so SEAT > 1 and the design matters; the
low-frequency classes EM1-EM3 lie below the resonance, where SEAT stays near 1 whatever the foam) and
an ISO 8608 class-C road at 60 km/h through the default quarter-car.

Design variables (box bounds through log-sigmoid transforms, ``DESIGN_PARAMETERS``): the free
thickness of the seat-cushion foam (m), a scale on the foam's stress law (elastic polynomial and Prony
moduli, 1) and the damper of each foam element (N s/m). The static equilibrium q*(θ) is Newton's
(warm-started from the previous iterate, no gradient through the iterations) followed by one Newton
step that carries the derivative: at convergence that step's derivative is the implicit-function
one, ``dq*/dθ = −J⁻¹ ∂r/∂θ``. Forward mode gives the Jacobian (three directions at once).

Constraints (quadratic penalties): the H-point height ζ* within ``H_TOLERANCE`` of the default (the
penalty starts at ``PENALTY_MARGIN``), the largest foam strain below ``STRAIN_LIMIT`` (the valid range
of the stress law) and a stable equilibrium: the largest real part of the linearized state matrix's
eigenvalues below ``-STABILITY_MARGIN`` (its forward-mode derivative is the eigenvalue's). An
unstable linearization makes the shortcut's SEAT meaningless (the first road optimum, found without
this constraint, had an eigenvalue at +6.96 1/s).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr
from jaxtyping import Array, Float
from scipy import stats

from jaxseat import table1
from jaxseat.analyses import linear_seat_value, linearization, run, transmissibility
from jaxseat.comfort import (
    DEFAULT_BAND,
    INPUT_CLASSES,
    QuarterCar,
    input_spectrum,
    road_time_psd,
)
from jaxseat.identification import (
    Bounded,
    OptimizerSettings,
    drive,
    physical,
    unconstrained,
)
from jaxseat.io import to_netcdf
from jaxseat.plots import plot_seat_design
from jaxseat.seat import HIP_Z, Equilibrium, SeatOccupant, default_seat, design_model

from .common import logger

RIDE_LEAD_IN_S = 3.0  # s of the periodic record run before saving (decay of the start)
# Integrator settings of the nonlinear rides: the seat's foam dampers switch on and off with
# contact, so a 23 s ride at full EM6 level can take 10^5-10^6 steps (the default limit is 2e5).
RIDE_SETTINGS = {"rtol": 1e-6, "atol": 1e-8, "max_steps": 3_000_000}
RIDE_CHUNK = 1  # seeds per compiled call: no lane waits for the slowest seed, each seed resumable
DESIGN_PARAMETERS = (
    Bounded("seat.foam_thickness_bottom", 0.05, 0.02, 0.12, "log_sigmoid"),
    Bounded("foam.stiffness_scale", 1.0, 0.3, 3.0, "log_sigmoid"),
    Bounded("seat.damping", 40.0, 5.0, 400.0, "log_sigmoid"),
)
DESIGN_UNITS = ("m", "1", "N s/m")
H_TOLERANCE = 0.010  # m, H-point height window about the default
PENALTY_MARGIN = 0.0095  # m, the penalty starts here so the optimum stays inside the window
STRAIN_LIMIT = 0.65  # largest static foam strain (the stress law is valid to 0.70)
STABILITY_MARGIN = 0.02  # 1/s, the largest real eigenvalue must stay below -0.02 1/s (50 s decay)
PENALTY_WEIGHT = 100.0
INPUTS = ("EM6", "road_C_60")
DESIGN_FREQ_HZ = np.arange(1, 1201) * 0.05  # 0.05-60 Hz
# Levels of the verification rides (x the input PSD's r.m.s.). At the full EM6 level the default
# seat's foam passes the stress law's valid range (strain 0.70) within 20 s in every seed, and such
# a ride stops there, flagged; half the level stays in range. The shortcut does not depend on it.
RIDE_SCALES = (1.0, 0.5)


def input_psd(name: str, f_hz) -> Float[Array, " F"]:
    """Floor-acceleration PSD ((m/s²)²/Hz) of a design input: an EM class, or ``road_<class>_<km/h>``
    (ISO 8608 road through the default ``QuarterCar``, in its spatial band)."""
    f = jnp.asarray(f_hz, dtype=float)
    if name in INPUT_CLASSES:
        return input_spectrum(name, f)
    parts = name.split("_")
    if len(parts) != 3 or parts[0] != "road":
        raise ValueError(f"design input {name!r}: use an EM class or 'road_<class>_<speed_kmh>'")
    speed = float(parts[2])
    g = road_time_psd(parts[1], f, speed)
    n = f / (speed / 3.6)
    g = jnp.where((n >= DEFAULT_BAND[0]) & (n <= DEFAULT_BAND[1]), g, 0.0)
    return g * jnp.abs((2j * jnp.pi * f) ** 2 * QuarterCar().transmissibility(f)) ** 2


def implicit_equilibrium(model: SeatOccupant) -> Equilibrium:
    """Static equilibrium with implicit-function derivatives: Newton without gradient, then one
    differentiable Newton step (same value at convergence, derivative −J⁻¹ ∂r/∂θ)."""
    eq = jax.lax.stop_gradient(model).solve_equilibrium()
    x0 = jax.lax.stop_gradient(jnp.concatenate([eq.q, eq.lam[None]]))
    r = model.static_residual(x0)
    x = x0 - jnp.linalg.solve(jax.jacfwd(model.static_residual)(x0), r)
    return Equilibrium(q=x[:-1], lam=x[-1], residual=eq.residual, tolerance=eq.tolerance)


def seat_quantities(base, theta, q_guess, f_hz, psd) -> Float[Array, " 5+n"]:
    """(SEAT 1, H-point height ζ* m, largest foam strain 1, equilibrium residual N, largest real part
    of the linearized eigenvalues 1/s, then q* (m, rad)) of the design θ."""
    model = design_model(base, theta, q_guess)
    eq = implicit_equilibrium(model)
    seat = linear_seat_value(model, f_hz, psd, HIP_Z, 1.0, "Wk", aux=eq)
    strain = jnp.max(model.element_strains(eq.q))
    a_mat, _, _ = linearization(model, (HIP_Z,), eq)
    alpha = jnp.max(jnp.linalg.eigvals(a_mat).real)
    head = jnp.stack([seat, eq.q[1], strain, jax.lax.stop_gradient(eq.residual), alpha])
    return jnp.concatenate([head, eq.q])


def value_and_jacobian(fun: Callable, x: Float[Array, " P"]):
    """(fun(x), ∂fun/∂x) by forward mode, all P directions in one vmapped pass."""
    ys, ts = jax.vmap(lambda v: jax.jvp(fun, (x,), (v,)))(jnp.eye(x.shape[0], dtype=x.dtype))
    return ys[0], ts.T


@eqx.filter_jit
def _seat_jac(base, theta, q_guess, f_hz, psd):
    return value_and_jacobian(lambda th: seat_quantities(base, th, q_guess, f_hz, psd), theta)


def central_differences(fun: Callable, x: np.ndarray, rel_step: float = 1e-5) -> np.ndarray:
    """∂fun/∂x by central differences with steps ``rel_step·|x_i|`` (columns per parameter)."""
    x = np.asarray(x, float)
    cols = []
    for i in range(x.size):
        h = rel_step * max(abs(x[i]), 1e-12)
        e = np.zeros_like(x)
        e[i] = h
        cols.append((np.asarray(fun(x + e)) - np.asarray(fun(x - e))) / (2 * h))
    return np.stack(cols, -1)


def penalized(y, jac, zeta0: float):
    """Objective SEAT + penalties (H-point window, foam strain, stability) and its gradient in θ
    (``y``, ``jac``: the rows of ``seat_quantities`` and their Jacobian)."""
    dz = y[1] - zeta0
    over = jnp.maximum(jnp.abs(dz) - PENALTY_MARGIN, 0.0) / PENALTY_MARGIN
    strain = jnp.maximum(y[2] - STRAIN_LIMIT, 0.0) / 0.05
    unstable = jnp.maximum(y[4] + STABILITY_MARGIN, 0.0) / STABILITY_MARGIN
    value = y[0] + PENALTY_WEIGHT * (over**2 + strain**2 + unstable**2)
    dvalue = (
        jac[0]
        + PENALTY_WEIGHT * 2 * over * jnp.sign(dz) / PENALTY_MARGIN * jac[1]
        + PENALTY_WEIGHT * 2 * strain / 0.05 * jac[2]
        + PENALTY_WEIGHT * 2 * unstable / STABILITY_MARGIN * jac[4]
    )
    return value, dvalue


def theta_default() -> np.ndarray:
    return np.array([b.init for b in DESIGN_PARAMETERS])


def optimize_design(
    base: SeatOccupant,
    q0: np.ndarray,
    psd,
    f_hz=DESIGN_FREQ_HZ,
    settings: OptimizerSettings | None = None,
    theta0: np.ndarray | None = None,
) -> dict:
    """Minimize the penalized SEAT with the project's driver (Adam with step control, then L-BFGS
    with an Armijo line search) in the unconstrained coordinates u (θ = T(u), the box bounds). Each
    accepted point carries its equilibrium, from which the next trials' Newton solves start."""
    params = DESIGN_PARAMETERS
    settings = (
        OptimizerSettings(adam_steps=12, learning_rate=0.05, lbfgs_steps=16) if settings is None else settings
    )
    theta0 = theta_default() if theta0 is None else np.asarray(theta0, float)
    jac_u = jax.jit(jax.jacfwd(lambda uu: physical(params, uu)))
    zeta0 = float(q0[1])

    def evaluate(x, rows, aux):
        loss, grad, new = np.full(len(x), np.nan), np.zeros_like(x), [None] * len(x)
        for i in np.flatnonzero(rows):
            u = jnp.asarray(x[i])
            q = jnp.asarray(q0 if aux[i] is None else aux[i]["q"])
            y, jac = _seat_jac(base, physical(params, u), q, f_hz, psd)
            value, g = penalized(y, jac, zeta0)
            y = np.asarray(y)
            if np.all(np.isfinite(y)) and y[3] < 1e-6:  # else: Newton lost the equilibrium, rejected
                loss[i], grad[i] = float(value), np.asarray(g @ jac_u(u))
                new[i] = {"q": y[5:], "y": y}
        return loss, grad, new

    u0 = np.asarray(unconstrained(params, jnp.asarray(theta0)))[None]
    opt = drive(evaluate, u0, settings, physical=lambda u: np.asarray(physical(params, jnp.asarray(u))))
    aux = opt.aux[opt.best]
    return {
        "theta": np.asarray(opt.theta),
        "y": aux["y"],
        "q_guess": aux["q"],
        "objective": opt.loss,
        "history": np.asarray(opt.loss_history).tolist(),
        "iterations": list(opt.iterations),
        "evaluations": opt.evaluations,
    }


def stability(base: SeatOccupant, theta, q_guess) -> float:
    """Largest real part (1/s) of the linearized state matrix's eigenvalues at the equilibrium
    (negative: a stable equilibrium)."""
    model = design_model(base, jnp.asarray(theta), q_guess)
    a_mat, _, _ = linearization(model, (HIP_Z,))
    return float(np.max(np.linalg.eigvals(np.asarray(a_mat)).real))


def gradient_check(base, theta, q_guess, psd, f_hz=DESIGN_FREQ_HZ, rel_step: float = 1e-5) -> dict:
    """Forward-mode Jacobian of (SEAT, ζ*, largest real eigenvalue) against central differences:
    relative errors (2-norm)."""
    y, jac = _seat_jac(base, jnp.asarray(theta), jnp.asarray(q_guess), f_hz, psd)

    def value(th):
        return np.asarray(_seat_jac(base, jnp.asarray(th), jnp.asarray(q_guess), f_hz, psd)[0])

    fd = central_differences(value, np.asarray(theta), rel_step)
    jac = np.asarray(jac)
    err = [float(np.linalg.norm(jac[i] - fd[i]) / np.linalg.norm(fd[i])) for i in (0, 1)]
    return {
        "theta": np.asarray(theta).tolist(),
        "grad_seat": jac[0].tolist(),
        "fd_seat": fd[0].tolist(),
        "grad_zeta": jac[1].tolist(),
        "fd_zeta": fd[1].tolist(),
        "rel_error_seat": err[0],
        "rel_error_zeta": err[1],
        "grad_max_real_eigenvalue": jac[4].tolist(),
        "fd_max_real_eigenvalue": fd[4].tolist(),
        # absolute (1/s per unit of θ): at the default design the largest eigenvalue is the slow
        # Prony relaxation −α₂ of elements out of contact, which no design variable moves
        "abs_error_max_real_eigenvalue": float(np.linalg.norm(jac[4] - fd[4])),
        "rel_step": rel_step,
    }


# --- verification by the nonlinear ride analysis --------------------------------------------------
def ride_config(theta, name: str, seeds, duration: float, fs: float, base_foam=None, scale=1.0) -> dict:
    """The ``analysis.kind = "ride"`` config of design θ under input ``name`` (an EM class or
    ``road_<class>_<km/h>``; one run, seeds a grid; ``scale``: the level, a list makes it a grid
    dimension)."""
    foam = table1() if base_foam is None else base_foam
    k, a = np.asarray(foam.k), np.asarray(foam.a)
    if name in INPUT_CLASSES:
        exc = {"kind": "spectrum", "spectrum": name}
    else:
        _, road_class, speed = name.split("_")
        exc = {"kind": "road", "road_class": road_class, "speed_kmh": float(speed)}
    exc |= {"duration": duration, "sample_rate": fs, "seed": list(seeds), "lead_in": RIDE_LEAD_IN_S}
    exc["scale"] = list(scale) if isinstance(scale, (list, tuple)) else float(scale)
    return {
        "model": "seat_occupant",
        "seat": {"damping": float(theta[2]), "foam_thickness": {"bottom": float(theta[0])}},
        "foam": {"k": (k * theta[1]).tolist(), "a": (a * theta[1]).tolist()},
        "excitation": exc,
        "analysis": {"kind": "ride"},
        "steady_state": dict(RIDE_SETTINGS),
        "run": {"progress": False, "chunk_size": RIDE_CHUNK},
    }


def thickness_ride_seat(thickness_mm: float, name: str, duration: float, fs: float, seeds: int = 4):
    """SEAT per seed of nonlinear rides under input ``name`` of the default design with a
    ``thickness_mm`` thick cushion foam (the time-domain points that ``jaxseat reproduce
    --with-fits`` adds to the ride figure of SEAT against thickness)."""
    theta = theta_default()
    theta[0] = thickness_mm * 1e-3
    return run(ride_config(theta, name, range(seeds), duration, fs), progress=False)["SEAT"].values.ravel()


def t_interval(x, level: float = 0.95) -> dict:
    """Mean and the Student-t confidence interval of the mean over seeds."""
    x = np.asarray(x, float).ravel()
    half = float(stats.t.ppf(0.5 + level / 2, x.size - 1) * x.std(ddof=1) / np.sqrt(x.size))
    m = float(x.mean())
    return {"mean": m, "ci95": [m - half, m + half], "half_width": half, "n": int(x.size)}


def verify(theta, name: str, seeds, duration: float, fs: float, out=None) -> tuple[dict, xr.Dataset]:
    """SEAT of design θ from the nonlinear ride over ``seeds`` at each level of
    ``RIDE_SCALES``: mean and t-interval over the seeds whose ride succeeded (status 0, finite),
    with the shortcut on the same records. With ``out`` (a NetCDF path) every seed's ride is
    written as it finishes and a rerun resumes."""
    t0 = time.perf_counter()
    ds = run(ride_config(theta, name, seeds, duration, fs, scale=RIDE_SCALES), out, progress=False)
    wall = time.perf_counter() - t0
    result: dict = {"wall_time_s": wall, "ride_time_per_seed_s": wall / (len(seeds) * len(RIDE_SCALES))}
    for level in RIDE_SCALES:
        d = ds.sel(scale=level)
        status = np.atleast_1d(d["status"].values)
        ok = (status == 0) & np.isfinite(np.atleast_1d(d["SEAT"].values))
        rec = {
            k: t_interval(np.atleast_1d(d[k].values)[ok]) if ok.sum() > 1 else None
            for k in ("SEAT", "SEAT_vdv", "SEAT_linear")
        }
        rec |= {
            "status": status.tolist(),
            "seeds_ok": int(ok.sum()),
            "seeds_out_of_range": int((status == 7).sum()),
            "solver_steps": np.atleast_1d(d["solver_steps"].values).tolist(),
        }
        result[f"scale_{level:g}"] = rec
    return result, ds


@eqx.filter_jit
def _transmissibility(base, theta, q_guess, f_hz):
    model = design_model(base, theta, q_guess)
    return transmissibility(model, f_hz, (HIP_Z,), jnp.ones(1), implicit_equilibrium(model))[0]


def _design_record(base, q0, name: str, settings: OptimizerSettings | None) -> dict:
    """Optimize for input ``name``; the optimum's parameters, constraint, stability and SEATs."""
    t0 = time.perf_counter()
    psd = input_psd(name, DESIGN_FREQ_HZ)
    y0 = np.asarray(_seat_jac(base, jnp.asarray(theta_default()), jnp.asarray(q0), DESIGN_FREQ_HZ, psd)[0])
    best = optimize_design(base, q0, psd, settings=settings)
    y = best["y"]
    names = [b.name for b in DESIGN_PARAMETERS]
    return {
        "parameters": {
            n: {"before": float(a), "after": float(b), "unit": u, "bounds": [p.lower, p.upper]}
            for n, a, b, u, p in zip(
                names, theta_default(), best["theta"], DESIGN_UNITS, DESIGN_PARAMETERS, strict=True
            )
        },
        "theta_after": best["theta"].tolist(),
        "q_after": best["q_guess"].tolist(),
        "SEAT_linear_before": float(y0[0]),
        "SEAT_linear_after": float(y[0]),
        "h_point_shift_mm": float(1e3 * (y[1] - q0[1])),
        "h_point_window_mm": 1e3 * H_TOLERANCE,
        "max_strain_after": float(y[2]),
        "max_strain_before": float(y0[2]),
        "equilibrium_residual_N": float(y[3]),
        "max_real_eigenvalue_before": float(y0[4]),
        "max_real_eigenvalue_after": float(y[4]),
        "max_real_eigenvalue_after_check": stability(base, best["theta"], best["q_guess"]),
        "stability_margin": STABILITY_MARGIN,
        "iterations_adam_lbfgs": best["iterations"],
        "evaluations": best["evaluations"],
        "objective_history": best["history"],
        "optimize_wall_time_s": time.perf_counter() - t0,
    }


def seat_design(
    outdir: Path,
    progress: bool = True,
    seeds: int = 16,
    duration: float = 20.0,
    fs: float = 200.0,
    settings: OptimizerSettings | None = None,
) -> dict:
    """Design the seat for each of ``INPUTS`` by gradient and verify it by nonlinear rides.

    Writes ``seat_design.json`` (the numbers returned), ``seat_design.png`` (H-point transmissibility
    before/after against the input PSD) and ``seat_design.nc`` into ``outdir``. ``seeds`` random
    records of ``duration`` s at ``fs`` Hz per input and design (before, after) give SEAT with a
    95 % Student-t interval over seeds (``seeds`` < 2: no rides, the spectral shortcut only).
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    log = logger(progress, "seat_design")
    t_start = time.perf_counter()
    base, q0 = default_seat()
    log(f"default seat settled, H-point height {1e3 * q0[1]:.2f} mm", t_start)
    t0 = time.perf_counter()
    summary: dict = {"inputs": list(INPUTS), "ride": {"seeds": seeds, "duration_s": duration, "fs_hz": fs}}
    summary["gradient_check"] = gradient_check(
        base, theta_default(), q0, input_psd(INPUTS[0], DESIGN_FREQ_HZ)
    )
    log(f"gradient check: relative error {summary['gradient_check']['rel_error_seat']:.2e}", t0)
    trans, psds = [], []
    for name in INPUTS:
        t0 = time.perf_counter()
        rec = _design_record(base, q0, name, settings)
        log(f"{name}: SEAT_linear {rec['SEAT_linear_before']:.4f} -> {rec['SEAT_linear_after']:.4f}", t0)
        designs = (("before", theta_default()), ("after", np.asarray(rec["theta_after"])))
        for label, theta in designs if seeds > 1 else ():  # seeds < 2: the shortcut only
            t0 = time.perf_counter()
            r, _ = verify(
                theta, name, range(seeds), duration, fs, outdir / f"seat_design_ride_{name}_{label}.nc"
            )
            rec[f"ride_{label}"] = r
            for level in RIDE_SCALES:
                rr = r[f"scale_{level:g}"]
                mean = rr["SEAT"]["mean"] if rr["SEAT"] else float("nan")
                log(
                    f"{name} {label} at {level:g}x: SEAT {mean:.4f} (time domain, {rr['seeds_ok']}/{seeds} "
                    f"seeds ok, {rr['seeds_out_of_range']} past the foam range)",
                    t0,
                )
        q_after = jnp.asarray(rec["q_after"])
        trans.append(
            [
                np.abs(np.asarray(_transmissibility(base, jnp.asarray(th), q, DESIGN_FREQ_HZ)))
                for th, q in ((theta_default(), jnp.asarray(q0)), (np.asarray(rec["theta_after"]), q_after))
            ]
        )
        psds.append(np.asarray(input_psd(name, DESIGN_FREQ_HZ)))
        summary[name] = rec
    ds = design_dataset(summary, np.asarray(trans), np.asarray(psds))
    to_netcdf(ds, outdir / "seat_design.nc")
    plot_seat_design(ds, outdir / "seat_design.png")
    summary["wall_time_s"] = time.perf_counter() - t_start
    (outdir / "seat_design.json").write_text(json.dumps(summary, indent=1, default=_plain))
    log(f"seat_design.png, seat_design.json in {outdir}", t_start)
    return summary


def design_dataset(summary: dict, trans: np.ndarray, psds: np.ndarray) -> xr.Dataset:
    """Transmissibility (input × design × freq_hz), floor PSDs and SEATs of the design record."""
    lin = [[summary[n]["SEAT_linear_before"], summary[n]["SEAT_linear_after"]] for n in INPUTS]
    return xr.Dataset(
        {
            "transmissibility": (("input", "design", "freq_hz"), trans, {"units": "1"}),
            "psd": (("input", "freq_hz"), psds, {"units": "(m/s^2)^2/Hz"}),
            "SEAT_linear": (("input", "design"), np.asarray(lin), {"units": "1"}),
        },
        coords={
            "input": list(INPUTS),
            "design": ["before", "after"],
            "freq_hz": ("freq_hz", DESIGN_FREQ_HZ, {"units": "Hz"}),
        },
        attrs={
            "description": "H-point vertical transmissibility of the linearized seat, before/after design"
        },
    )


def _plain(x):
    return np.asarray(x).tolist()
