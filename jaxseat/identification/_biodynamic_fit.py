"""Fits of a model's linear responses to biodynamic data: apparent mass (absolute or normalized),
driving-point impedance, seat-to-head and seat transmissibility, modulus and phase, either axis.

The model is linearized about its static equilibrium (``jaxseat.analyses``'s state-space
responses, so any engine model with a ``force_z``/``force_x`` output fits); the residuals are
w·ln(|model|/|data|) per row and, where the data give a phase, phase_weight·w·(phase difference,
rad). The optimizer and its Gauss–Newton error bars are the ones every fit uses.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ..analyses import apparent_mass, transmissibility
from ..io import ConfigError, RunSpec, read_biodynamic_data, reference_data_path, validate_biodynamic_table
from ..setups import Setup, get_setup, load_config, model_parameters, point_values
from ._fit import (
    FitResult,
    _address_table,
    _parameters,
    _progress_bar,
    fit_frf,
    optimizer_settings,
    optimum_fields,
)
from ._optimize import minimize

QUANTITIES = ("apparent_mass", "normalized_apparent_mass", "impedance", "sth", "transmissibility")


def read_targets(names: list[str], base: Path | None) -> dict[str, np.ndarray]:
    """The rows of every target in ``names`` (a data file, relative to ``base``, or the name of a
    shipped reference curve such as ``iso5982_sth_mean``), concatenated."""
    parts = []
    for name in names:
        path = Path(name)
        if base is not None and not path.is_absolute() and (base / path).exists():
            path = base / path
        if not path.exists() and path.suffix == "":
            path = reference_data_path(name)
        parts.append(read_biodynamic_data(path))
    keys = parts[0].keys()
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def _curve(model, setup: Setup, quantity: str, axis: str, f: Array) -> Array:
    """The model's complex response ``quantity`` along ``axis`` at f (Hz)."""
    if quantity in ("apparent_mass", "normalized_apparent_mass", "impedance"):
        am = apparent_mass(model, f, axis)
        if quantity == "impedance":
            return 2j * jnp.pi * f * am
        if quantity == "normalized_apparent_mass":
            return am / jnp.real(apparent_mass(model, jnp.zeros(1), axis)[0])
        return am
    out = getattr(setup, "biodynamic_outputs", {}).get(quantity)
    if out is None:
        raise ConfigError(
            f"fit targets: model = {setup.model!r} has no output for {quantity!r}; it fits "
            f"{sorted(getattr(setup, 'biodynamic_outputs', {}))} and the apparent mass and impedance"
        )
    pick = model.output_names.index(out)
    return transmissibility(model, f, (pick,), jnp.ones(1), axis=axis)[0]


class BiodynamicProblem(eqx.Module):
    """θ -> residuals (and the model's complex values per row) for one base model."""

    base: eqx.Module
    freqs: tuple[Array, ...]
    modulus: tuple[Array, ...]
    phase: tuple[Array, ...]  # rad, NaN where not given
    weight: tuple[Array, ...]
    phase_weight: float
    groups: tuple[tuple[str, str], ...] = eqx.field(static=True)
    setters: tuple[Callable, ...] = eqx.field(static=True)
    setup: Setup = eqx.field(static=True)

    def model_at(self, theta):
        m = self.base
        for set_model, v in zip(self.setters, theta, strict=True):
            m = set_model(m, v)
        return m

    def __call__(self, theta: Float[Array, " P"]):
        m = self.model_at(theta)
        res, values = [], []
        for (q, axis), f, mod, ph, w in zip(
            self.groups, self.freqs, self.modulus, self.phase, self.weight, strict=True
        ):
            z = _curve(m, self.setup, q, axis, f)
            values.append(z)
            res.append(w * jnp.log(jnp.abs(z) / mod))
            dph = jnp.angle(z * jnp.exp(-1j * jnp.where(jnp.isnan(ph), 0.0, ph)))
            res.append(jnp.where(jnp.isnan(ph), 0.0, self.phase_weight * w * dph))
        r = jnp.concatenate(res)
        return jnp.where(jnp.isfinite(r), r, 5.0), jnp.concatenate(values)


def base_model(spec: RunSpec):
    """The run's model at its configured values (a grid's first point), unbatched."""
    _, values = point_values(spec, model_parameters(spec))
    batch = get_setup(spec.model).build(spec, {k: v[:1] for k, v in values.items()})
    return jax.tree.map(lambda a: a[0] if eqx.is_array(a) and a.ndim else a, batch)


def build_biodynamic_problem(
    spec: RunSpec, base, table: dict[str, np.ndarray], setters, weights: dict[str, float]
):
    """The problem about the model ``base`` and the row order of its values (indices into ``table``)."""
    setup = get_setup(spec.model)
    keys = sorted({(str(q), str(a)) for q, a in zip(table["quantity"], table["axis"], strict=True)})
    freqs, mods, phases, ws, order = [], [], [], [], []
    for q, a in keys:
        idx = np.flatnonzero((table["quantity"] == q) & (table["axis"] == a))
        order.append(idx)
        freqs.append(jnp.asarray(table["freq_hz"][idx]))
        mods.append(jnp.asarray(table["modulus"][idx]))
        phases.append(jnp.asarray(np.deg2rad(table["phase_deg"][idx])))
        ws.append(jnp.asarray(table["weight"][idx] * weights.get(q, 1.0)))
    problem = BiodynamicProblem(
        base, tuple(freqs), tuple(mods), tuple(phases), tuple(ws), float(spec.fit["phase_weight"]),
        tuple(keys), tuple(setters), setup,
    )  # fmt: skip
    return problem, np.concatenate(order)


def fit_biodynamics(spec: RunSpec, base_dir: Path | None, progress: bool, data=None):
    """``jaxseat.fit`` for a ``[fit]`` table with ``targets``: see the module docstring."""
    fit_tab = spec.fit
    setup = get_setup(spec.model)
    if data is None:
        table = read_targets(list(fit_tab["targets"]), base_dir)
    else:
        table = validate_biodynamic_table(dict(data), "fit data")
    weights = dict(fit_tab.get("weights", {}))
    unknown = sorted(set(weights) - set(QUANTITIES))
    if unknown:
        raise ConfigError(f"config key 'fit.weights': unknown quantities {unknown}; use {list(QUANTITIES)}")
    t0 = time.perf_counter()
    base = base_model(spec)
    params, addrs = _parameters(spec, _address_table(setup, 0, 0), base)
    problem, order = build_biodynamic_problem(spec, base, table, [a.set_model for a in addrs], weights)
    settings = optimizer_settings(fit_tab)
    bar, hook = _progress_bar(settings.adam_steps + settings.lbfgs_steps, progress)
    try:
        opt = minimize(problem, params, settings, hook, has_aux=True)
    finally:
        bar.close()
    z_fit = np.empty(len(order), complex)
    z_fit[order] = np.asarray(opt.aux[opt.best][2])
    z_init = np.empty(len(order), complex)
    z_init[order] = np.asarray(problem(jnp.asarray([b.init for b in params]))[1])
    cfg = copy.deepcopy(spec.raw)
    for a, v in zip(addrs, opt.theta, strict=True):
        a.set_config(cfg, float(v))
    curve = lambda z: {"modulus": np.abs(z), "phase_deg": np.rad2deg(np.angle(z))}  # noqa: E731
    return FitResult(
        **optimum_fields(opt, params, addrs),
        data=table,
        fitted=curve(z_fit),
        initial=curve(z_init),
        config=cfg,
        n_failed=int(np.sum(~np.isfinite(z_fit))),
        wall_time_s=time.perf_counter() - t0,
        model=spec.model,
        output_names=tuple(sorted(set(table["quantity"]))),
        settings={**fit_tab, "parameters": {b.name: vars(b) for b in params}},
    )


def fit_metrics(result) -> dict[str, dict[str, float]]:
    """Per target quantity: rms |ln(model/data)|, rms phase error (deg, where given), and the
    peak frequencies of model and data (Hz) and the peak moduli."""
    d, out = result.data, {}
    for q in sorted(set(d["quantity"])):
        s = d["quantity"] == q
        f, m, dm = d["freq_hz"][s], result.fitted["modulus"][s], d["modulus"][s]
        ph = d["phase_deg"][s]
        dph = (result.fitted["phase_deg"][s] - ph + 180.0) % 360.0 - 180.0
        ok = np.isfinite(ph)
        out[q] = {
            "rms_log_modulus": float(np.sqrt(np.mean(np.log(m / dm) ** 2))),
            "rms_phase_deg": float(np.sqrt(np.mean(dph[ok] ** 2))) if ok.any() else float("nan"),
            "peak_hz_model": float(f[np.argmax(m)]),
            "peak_hz_data": float(f[np.argmax(dm)]),
            "peak_model": float(np.max(m)),
            "peak_data": float(np.max(dm)),
        }
    return out


def fit(
    config: str | Path | dict | RunSpec,
    data: dict | str | Path | None = None,
    *,
    progress: bool | None = None,
) -> FitResult:
    """Fit the ``[fit]`` parameters of a config to data.

    With ``fit.targets`` the data are biodynamic responses (apparent mass, impedance, STH, seat
    transmissibility; see ``fit_biodynamics``), otherwise harmonic amplitudes of a
    frequency-response run (``fit.data``).

    Args:
        config: TOML path, dict or validated ``RunSpec`` with a ``[fit]`` table.
        data: a data table (dict of columns) or a file path in place of the config's.
        progress: show a progress bar (default: the config's ``run.progress``).
    """
    if isinstance(config, RunSpec):
        spec, base = config, None
    else:
        base = Path(config).parent if isinstance(config, str | Path) else None
        spec = load_config(config)
    if "targets" not in spec.fit:
        return fit_frf(spec if base is None else config, data, progress=progress)
    show = spec.run["progress"] if progress is None else progress
    if isinstance(data, str | Path):
        data = read_biodynamic_data(data)
    return fit_biodynamics(spec, base, show, data)
