"""The posture and occupant study: equilibrium, modes and the linear H-point / head responses of
the seat-occupant model against the seat-back angle, the seat-pan angle, the occupant's size and
the stiffness of the back support, with the head and the pivoting seat back off and on.

Equilibria: at the most upright back angle every lane (occupant, pan angle, back support; the
lanes of a variant go through one vmapped program) settles from the generic posture by damped
settling, as ``seat_equilibrium`` does, then Newton. Each next back angle starts from the lane's
equilibrium at the previous one (warm start): an energy descent that cannot stop at a saddle
(``descend``), then Newton. A point whose Newton solve does not converge, or whose equilibrium
is unstable or implausible (``jaxseat.seat.check_equilibrium``), is flagged by its
status (``STATUS``) and kept; its neighbour then starts from the lane's last converged solution.

Per point: the H-point (m), the bottom and back foam strains (max and mean over the elements in
contact), the undamped natural frequencies (elastic foam and with the instantaneous Prony
modulus), and from the closed-form linear response over 0.5–15 Hz the peak of the H-point and the
seat-to-head vertical transmissibilities (head centre of mass with a head, neck point without)
and of the apparent mass.
"""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from jaxseat.io import to_netcdf
from jaxseat.seat import (
    Occupant,
    Seat,
    SeatOccupant,
    check_equilibrium,
    initial_posture,
    linear_modes,
    linear_response,
    plot_posture_study,
    settle,
)

from .common import logger, rounded
from .posture_claims import claims, mannequin_table

DEG = np.pi / 180.0
VARIANTS = {"none": (False, False), "head": (True, False), "back": (False, True), "head+back": (True, True)}
OCCUPANTS = ("mannequin", "female_5th", "male_50th", "male_95th")
STATUS = {0: "ok", 1: "not converged", 2: "unstable", 3: "implausible"}
NEWTON_STEPS = 30  # like seat_equilibrium
CONVERGED = 1e-9  # N, N m: the residual of a converged equilibrium (seat_equilibrium's tolerance)
MAX_MODES = 6
SETTLE_SECONDS = 4.0  # s of settling from the generic posture (the model's settle)
DESCENT_STEPS = 60
MAX_STEP = (0.01, 0.05)  # m, rad: the largest move of a coordinate in one descent step
PENALTY = 1e7  # N/m, stiffness of the floor constraint's penalty during the descent


@dataclasses.dataclass(frozen=True)
class PostureGrid:
    """The study's grid: every back angle for each lane. The lanes are every occupant on the
    paper's pan, the mannequin on the other pan angles, and the mannequin on the paper's pan with
    the back foam's contact area scaled by each ``back_support`` factor."""

    back_deg: tuple[float, ...] = (100.0, 102.5, 105.0, 107.5, 110.0, 115.0, 120.0, 125.0)
    pan_deg: tuple[float, ...] = (0.0, 8.0)  # besides the paper's
    occupants: tuple[str, ...] = OCCUPANTS
    variants: tuple[str, ...] = tuple(VARIANTS)
    back_support: tuple[float, ...] = (0.5, 2.0)
    reference_pan_deg: float = 4.0  # the paper's pan
    freq_hz: tuple[float, float, float] = (0.5, 15.0, 0.05)  # start, stop, step of the responses

    def lanes(self) -> list[tuple[str, float, float]]:
        """(occupant, pan angle deg, back-foam area factor) of every lane."""
        ref = self.reference_pan_deg
        out = [(o, ref, 1.0) for o in self.occupants]
        if "mannequin" in self.occupants:
            out += [("mannequin", p, 1.0) for p in self.pan_deg if p != ref]
            out += [("mannequin", ref, f) for f in self.back_support if f != 1.0]
        return out

    def frequencies(self) -> np.ndarray:
        start, stop, step = self.freq_hz
        return np.arange(start, stop + 0.5 * step, step)

    def validate(self) -> None:
        bad = [v for v in self.variants if v not in VARIANTS]
        bad += [o for o in self.occupants if o not in OCCUPANTS]
        if bad:
            raise ValueError(
                f"posture study: unknown variants/occupants {bad}; choose from "
                f"{tuple(VARIANTS)} and {OCCUPANTS}"
            )
        if not (self.back_deg and self.occupants and self.variants):
            raise ValueError("posture study: the grid needs back angles, occupants and variants")


# --- models ------------------------------------------------------------------------------------
def occupant(name: str, head: bool) -> Occupant:
    """The mannequin (Table 2, default head) or a preset body (its own head)."""
    return Occupant(head=head) if name == "mannequin" else Occupant.from_preset(name, head=head)


def point_model(variant: str, name: str, pan_deg: float, back_deg: float, area_factor: float = 1.0):
    """The seat-occupant model of one grid point (default head and pin; q_guess the generic
    posture), as built for a direct call of ``seat_equilibrium``."""
    head, pivot = VARIANTS[variant]
    seat = Seat(seat_pan_angle=pan_deg * DEG, seat_back_angle=back_deg * DEG, back_pivot=pivot)
    seat = eqx.tree_at(lambda s: s.area_back, seat, seat.area_back * area_factor)
    return SeatOccupant(occupant(name, head), seat)


def _stack(models):
    return jax.tree.map(lambda *x: jnp.stack(x), *models)


def _lane_models(variant: str, grid: PostureGrid, back_deg: float, lanes=None):
    """The lanes' models of a variant at one back angle, stacked (q_guess left at zero)."""
    head, pivot = VARIANTS[variant]
    bases = {}
    out = []
    for name, pan, factor in grid.lanes() if lanes is None else lanes:
        if name not in bases:
            occ = occupant(name, head)
            seat = Seat(back_pivot=pivot)
            n_q = 5 + int(head) + int(pivot)
            bases[name] = SeatOccupant(occ, seat, q_guess=jnp.zeros(n_q))
        m = bases[name]
        m = eqx.tree_at(lambda m: m.seat.seat_pan_angle, m, jnp.asarray(pan * DEG))
        m = eqx.tree_at(lambda m: m.seat.seat_back_angle, m, jnp.asarray(back_deg * DEG))
        m = eqx.tree_at(lambda m: m.seat.area_back, m, m.seat.area_back * factor)
        out.append(m)
    return _stack(out)


# --- equilibria ----------------------------------------------------------------------------
def _settle(model: SeatOccupant, q0, seconds):
    """The model's damped settling (``settle``) from rest at q0 for
    ``seconds``, at the looser tolerances that a start for Newton needs; non-finite where the
    integration fails."""
    return settle(model, q0, seconds, rtol=1e-5, atol=1e-7, max_steps=20_000)


@eqx.filter_jit
def relax_equilibria(models, q0, seconds):
    """Equilibria of stacked models (lanes on the leading axis): damped settling from q0 for
    ``seconds`` (per lane), then Newton (``solve_equilibrium``, as in ``seat_equilibrium``)."""

    def lane(m, q, t):
        return m.solve_equilibrium(_settle(m, q, t), iterations=NEWTON_STEPS)

    return jax.vmap(lane)(models, q0, seconds)


def descend(model: SeatOccupant, q0, iterations: int = DESCENT_STEPS):
    """A local minimum of the potential energy with the floor constraint as a stiff penalty,
    U(q) + ½·k_φ·φ(q)², near q0: Newton steps on its Hessian with the eigenvalues taken by
    magnitude (every step goes downhill), each limited to ``MAX_STEP`` (m, rad) per coordinate
    and halved until the energy drops (Armijo). Unlike plain Newton it does not stop at a saddle
    when a contact opens; ``solve_equilibrium`` then polishes q on the exact constraint."""
    nq = model.n_q
    limit = jnp.asarray([MAX_STEP[0]] * 2 + [MAX_STEP[1]] * (nq - 2))
    alphas = 0.5 ** jnp.arange(12.0)

    def energy(q):
        return model.potential_energy(q) + 0.5 * PENALTY * model.constraint(q) ** 2

    def step(_, q):
        g, h = jax.grad(energy)(q), jax.hessian(energy)(q)
        w, v = jnp.linalg.eigh(h)
        w = jnp.maximum(jnp.abs(w), 1e-6 * jnp.max(jnp.abs(w)))
        d = -v @ ((v.T @ g) / w)
        d = d / jnp.maximum(1.0, jnp.max(jnp.abs(d) / limit))
        trial = jax.vmap(lambda a: energy(q + a * d))(alphas)
        good = jnp.isfinite(trial) & (trial <= energy(q) + 1e-4 * alphas * (g @ d))
        return q + jnp.where(jnp.any(good), alphas[jnp.argmax(good)], 0.0) * d

    return jax.lax.fori_loop(0, iterations, step, q0)


@eqx.filter_jit
def continue_equilibria(models, q0):
    """Equilibria of stacked models (lanes on the leading axis) from their neighbours' q0: an
    energy descent (``descend``), then Newton (``solve_equilibrium``)."""
    return jax.vmap(lambda m, q: m.solve_equilibrium(descend(m, q), iterations=NEWTON_STEPS))(models, q0)


@eqx.filter_jit
def _generic_postures(models):
    return jax.vmap(lambda m: initial_posture(m.occupant, m.seat))(models)


def _converged(eq) -> np.ndarray:
    q, r = np.asarray(eq.q), np.asarray(eq.residual)
    return np.all(np.isfinite(q), axis=-1) & np.isfinite(r) & (r < CONVERGED)


def solve_variant(variant: str, grid: PostureGrid):
    """(models stacked (back, lane), Equilibrium stacked (back, lane)) of one variant: at the
    first back angle every lane settles from the generic posture (``SETTLE_SECONDS``, then
    Newton); each next back angle starts from the neighbour's equilibrium (the last converged
    one of the lane) by ``continue_equilibria``."""
    models = [_lane_models(variant, grid, grid.back_deg[0])]
    generic = _generic_postures(models[0])
    n_lane = generic.shape[0]
    eqs = [relax_equilibria(models[0], generic, jnp.full(n_lane, SETTLE_SECONDS))]
    start = np.asarray(generic)
    for back in grid.back_deg[1:]:
        ok = _converged(eqs[-1])
        start = np.where(ok[:, None], np.asarray(eqs[-1].q), start)
        models.append(_lane_models(variant, grid, back))
        eqs.append(continue_equilibria(models[-1], jnp.asarray(start)))
    return _stack(models), _stack(eqs)


# --- per-point analysis ------------------------------------------------------------------------
def point_response(model: SeatOccupant, eq, freq_hz):
    """Harmonic-1 vertical transmissibilities of the H-point and of the seat-to-head point
    (``model.head_point``) and the apparent mass (kg), complex, at ``freq_hz`` (Hz), from the
    closed-form linear response to the base acceleration sin(ωt) (m/s²)."""
    q = eq.q
    w = 2 * jnp.pi * jnp.asarray(freq_hz, dtype=float)
    x = linear_response(model, eq, freq_hz, 1.0)
    z = 1j / w**2  # base displacement amplitude of z'' = sin(wt), x ~ Re(X e^{iwt})
    head_y = jax.grad(lambda qq: model.head_point(qq)[1])(q)
    no = model.n_occupant_bodies
    com_y = jax.jacfwd(model.com_heights)(q)[:no]
    masses = model.body_masses()[:no]
    return 1.0 + x[1] / z, 1.0 + head_y @ x / z, jnp.sum(masses * (1.0 + com_y @ x / z))


@eqx.filter_jit
def _analyse(models, eqs, freq_hz):
    """Modes (elastic, instantaneous Prony) and responses of stacked points (leading axis)."""

    def one(m, eq):
        f_el = linear_modes(m, eq)[0]
        f_ve = linear_modes(m, eq, "viscoelastic")[0]
        resp = jax.vmap(lambda f: point_response(m, eq, f))(freq_hz)
        return f_el, f_ve, jnp.stack([jnp.abs(r) for r in resp])

    return jax.vmap(one)(models, eqs)


def peak(freq_hz: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """(frequency Hz, value) of the global maximum of a sampled curve, the frequency refined by
    the parabola through the log values at the maximum and its neighbours; NaN if none."""
    v = np.asarray(values, float)
    if not np.all(np.isfinite(v)):
        return float("nan"), float("nan")
    i = int(np.argmax(v))
    if 0 < i < len(v) - 1:
        a, b, c = np.log(v[i - 1 : i + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den < 0 else 0.0
        return float(freq_hz[i] + shift * (freq_hz[1] - freq_hz[0])), float(v[i])
    return float(freq_hz[i]), float(v[i])


def _status(rep) -> tuple[int, str]:
    if not rep.stable:
        return 2, "unstable"
    if not rep.plausible:
        return 3, "; ".join(k for k, ok in rep.checks.items() if not ok)
    return 0, ""


def _equilibrium_fields(model, eq, ok: bool) -> dict:
    """Host-side equilibrium numbers of one point and its status."""
    nan = float("nan")
    out = dict.fromkeys(("hip_x", "hip_z", "theta1", "strain_bottom_max", "strain_bottom_mean"), nan)
    out.update(dict.fromkeys(("strain_back_max", "strain_back_mean", "back_rotation"), nan))
    out.update(status=1, reason="not converged", residual=float(eq.residual))
    if not ok:
        return out
    rep = check_equilibrium(model, eq)
    nb = rep.n_bottom
    for part, eps in (("bottom", rep.strains[:nb]), ("back", rep.strains[nb:])):
        touching = eps[eps > 0]
        out[f"strain_{part}_max"] = float(eps.max())
        out[f"strain_{part}_mean"] = float(touching.mean()) if touching.size else 0.0
    status, reason = _status(rep)
    out.update(hip_x=float(rep.q[0]), hip_z=float(rep.q[1]), theta1=float(rep.q[2] / DEG))
    out.update(status=status, reason=reason)
    if rep.back_rotation is not None:
        out["back_rotation"] = rep.back_rotation / DEG
    return out


def measure_variant(variant: str, grid: PostureGrid, models, eqs) -> dict:
    """Every per-point quantity of one variant, as arrays (back, lane[, mode | freq])."""
    n_back, n_lane = len(grid.back_deg), len(grid.lanes())
    flat = lambda t: jax.tree.map(lambda x: x.reshape(n_back * n_lane, *x.shape[2:]), t)  # noqa: E731
    ok = _converged(eqs).reshape(-1)
    q = np.asarray(eqs.q).reshape(n_back * n_lane, -1)
    fill = np.where(ok[:, None], q, np.nanmean(np.where(ok[:, None], q, np.nan), axis=0))
    fill = np.where(np.isfinite(fill), fill, 0.0)  # analyse finite points only; masked below
    e = flat(eqs)
    e = eqx.tree_at(lambda t: t.q, e, jnp.asarray(fill))
    f_el, f_ve, curves = (np.array(a) for a in _analyse(flat(models), e, jnp.asarray(grid.frequencies())))
    rows = []
    host_models, host_eqs = (jax.tree.map(np.asarray, flat(t)) for t in (models, eqs))
    for k in range(n_back * n_lane):
        mk = jax.tree.map(lambda x, k=k: x[k], host_models)
        ek = jax.tree.map(lambda x, k=k: x[k], host_eqs)
        rows.append(_equilibrium_fields(mk, ek, bool(ok[k])))
    out = {key: np.array([r[key] for r in rows]).reshape(n_back, n_lane) for key in rows[0]}
    bad = ~ok
    pad = lambda a: np.pad(a, ((0, 0), (0, MAX_MODES - a.shape[1])), constant_values=np.nan)  # noqa: E731
    for key, a in (("natural_frequency", f_el), ("natural_frequency_prony", f_ve)):
        a = pad(a)
        a[bad] = np.nan
        out[key] = a.reshape(n_back, n_lane, MAX_MODES)
    curves[bad] = np.nan
    out["curves"] = curves.reshape(n_back, n_lane, 3, -1)
    f = grid.frequencies()
    for j, name in enumerate(("hip_transmissibility", "sth", "apparent_mass")):
        pk = np.array([peak(f, c[j]) for c in curves]).reshape(n_back, n_lane, 2)
        out[f"{name}_peak_hz"], out[f"{name}_peak"] = pk[..., 0], pk[..., 1]
    return out


# --- the study ---------------------------------------------------------------------------------
def to_dataset(grid: PostureGrid, measured: dict[str, dict]) -> xr.Dataset:
    """The study's results as a labelled Dataset (dims variant, back_angle, lane, mode, curve, freq)."""
    lanes = grid.lanes()
    coords = {
        "variant": list(grid.variants),
        "back_angle": ("back_angle", list(grid.back_deg), {"units": "deg"}),
        "lane": np.arange(len(lanes)),
        "occupant": ("lane", [x[0] for x in lanes]),
        "pan_angle": ("lane", [x[1] for x in lanes], {"units": "deg"}),
        "back_support": ("lane", [x[2] for x in lanes], {"units": "1"}),
        "mode": np.arange(1, MAX_MODES + 1),
        "curve": ["hip_transmissibility", "sth", "apparent_mass"],
        "freq_hz": ("freq_hz", grid.frequencies(), {"units": "Hz"}),
    }
    units = {
        "hip_x": "m", "hip_z": "m", "theta1": "deg", "back_rotation": "deg", "residual": "N",
        "strain_bottom_max": "1", "strain_bottom_mean": "1", "strain_back_max": "1",
        "strain_back_mean": "1", "natural_frequency": "Hz", "natural_frequency_prony": "Hz",
        "hip_transmissibility_peak_hz": "Hz", "hip_transmissibility_peak": "1", "sth_peak_hz": "Hz",
        "sth_peak": "1", "apparent_mass_peak_hz": "Hz", "apparent_mass_peak": "kg", "status": "",
        "curves": "1 (kg for the apparent mass)",
    }  # fmt: skip
    point = ("variant", "back_angle", "lane")
    extra = {
        "natural_frequency": ("mode",),
        "natural_frequency_prony": ("mode",),
        "curves": ("curve", "freq_hz"),
    }
    data = {
        key: (
            point + extra.get(key, ()),
            np.stack([measured[v][key] for v in grid.variants]),
            {"units": unit},
        )
        for key, unit in units.items()
    }
    data["reason"] = (point, np.stack([measured[v]["reason"] for v in grid.variants]))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs["status_codes"] = json.dumps(STATUS)
    return ds


def run_study(grid: PostureGrid | None = None, progress: bool = False) -> xr.Dataset:
    """Solve and measure the whole grid; returns the Dataset (see ``to_dataset``)."""
    grid = PostureGrid() if grid is None else grid
    grid.validate()
    log = logger(progress, "posture")
    t0 = time.perf_counter()
    measured = {}
    for v in grid.variants:
        models, eqs = solve_variant(v, grid)
        measured[v] = measure_variant(v, grid, models, eqs)
        n_ok = int(np.sum(measured[v]["status"] == 0))
        log(f"{v}: {n_ok} of {measured[v]['status'].size} points ok", t0)
    ds = to_dataset(grid, measured)
    ds.attrs["wall_time_s"] = time.perf_counter() - t0
    return ds


def _records(ds: xr.Dataset) -> list[dict]:
    out = []
    for v in ds["variant"].values:
        for b in ds["back_angle"].values:
            for lane in ds["lane"].values:
                p = ds.sel(variant=v, back_angle=b, lane=lane)
                rec = {"variant": str(v), "back_angle_deg": float(b), "occupant": str(p["occupant"].values)}
                rec.update(pan_angle_deg=float(p["pan_angle"]), back_support=float(p["back_support"]))
                rec.update(status=int(p["status"]), reason=str(p["reason"].values))
                for key in ds.data_vars:
                    if ds[key].dims == ("variant", "back_angle", "lane") and key not in ("status", "reason"):
                        rec[key] = _num(p[key].values)
                for key in ("natural_frequency", "natural_frequency_prony"):
                    rec[key] = [_num(x) for x in p[key].values if np.isfinite(x)]
                out.append(rec)
    return out


def _num(x):
    x = float(x)
    return rounded(x) if np.isfinite(x) else None


def posture_study(outdir, progress: bool = True, grid: PostureGrid | None = None) -> dict:
    """Run the posture and occupant study and write into ``outdir``: ``posture_study.json`` (every
    point, the mannequin table, the paper's claims checked), ``posture_study.nc``,
    ``posture_table.md`` and the figures ``posture_*.png``. Returns the JSON's summary part."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    grid = PostureGrid() if grid is None else grid
    t0 = time.perf_counter()
    ds = run_study(grid, progress)
    to_netcdf(ds, outdir / "posture_study.nc")
    table, table_md = mannequin_table(ds)
    (outdir / "posture_table.md").write_text(table_md)
    figures = [str(p.name) for p in plot_posture_study(ds, outdir)]
    status = ds["status"].values
    summary = {
        "grid": dataclasses.asdict(grid),
        "points": int(status.size),
        "status_counts": {STATUS[k]: int(np.sum(status == k)) for k in STATUS},
        "mannequin": table,
        "claims": claims(ds),
        "figures": figures,
        "study_wall_time_s": rounded(ds.attrs["wall_time_s"]),
        "wall_time_s": rounded(time.perf_counter() - t0),
    }
    (outdir / "posture_study.json").write_text(
        json.dumps({**summary, "points_detail": _records(ds)}, indent=1)
    )
    if progress:
        logger(True, "posture")(f"done: {outdir}", t0)
    return summary
