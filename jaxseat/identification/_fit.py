"""``jaxseat.fit(config)``: identify model parameters from frequency-response data.

The config is a frequency-response run (any model of the engine) plus a ``[fit]`` table naming
the data file and the parameters to fit (see README, "Fitting"). The data's excitation levels
(and, for the foam block, masses) become the fit's conditions; its frequencies, outputs and
harmonics select what the model is compared against. The fitted parameters come back with
Gauss–Newton standard errors, and can be written as a runnable config.
"""

from __future__ import annotations

import copy
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import tomli_w

from ..analyses import steady_settings, steady_solver
from ..engine import G, direction_labels
from ..io import ConfigError, RunSpec, read_frf_data, validate_table
from ..setups import Setup, get_setup, load_config
from ._address import Address, resolve
from ._frf import LOSSES, FrfIndex, FrfProblem
from ._optimize import OptimizerSettings, Optimum, minimize, residual_kernel, start_points
from ._transforms import Bounded, unconstrained


@dataclass
class FitResult:
    """A finished fit (host-side values).

    Attributes:
        params: name -> fitted value (physical units, see ``units``).
        stderr: name -> Gauss–Newton standard error (same units).
        init: name -> start value.
        units: name -> unit.
        identifiable: name -> False where the data cannot pin the parameter down.
        loss_history: loss Σr²/N of the best start per iteration (Adam, then L-BFGS, then final).
        optimum: the full optimizer result (``Optimum``).
        data: the data table that was fitted.
        fitted, initial: model amplitude and phase per data row at the optimum / at the start.
        config: the fitted run configuration (a dict loadable by ``jaxseat.load_config``).
        n_failed: data rows whose solve failed at the optimum (they carry the penalty residual).
        wall_time_s: s.
    """

    params: dict[str, float]
    stderr: dict[str, float]
    init: dict[str, float]
    units: dict[str, str]
    identifiable: dict[str, bool]
    loss_history: np.ndarray
    optimum: Optimum
    data: dict[str, np.ndarray]
    fitted: dict[str, np.ndarray]
    initial: dict[str, np.ndarray]
    config: dict
    n_failed: int
    wall_time_s: float
    model: str = ""
    output_names: tuple[str, ...] = ()
    settings: dict = field(default_factory=dict)

    def summary(self) -> str:
        """Fitted values ± standard errors, one per line."""
        lines = []
        for k, v in self.params.items():
            se = self.stderr[k]
            rel = se / abs(v) if v else math.inf
            flag = "" if self.identifiable[k] else "  (not identified by the data)"
            lines.append(f"{k} = {v:.6g} ± {se:.3g} {self.units[k]} ({100 * rel:.2g} %){flag}")
        lines.append(
            f"loss {self.loss_history[0]:.4g} -> {self.optimum.loss:.4g} after "
            f"{sum(self.optimum.iterations)} iterations; Fisher eigenvalues "
            f"{np.array2string(self.optimum.eigenvalues, precision=3)}"
        )
        if self.n_failed:
            lines.append(f"warning: {self.n_failed} data row(s) failed to solve at the optimum")
        return "\n".join(lines)

    def to_toml(self) -> str:
        """The fitted config as TOML, headed by a comment with the fit's values and errors."""
        head = ["# Fitted by jaxseat fit. Parameter = value ± standard error (Gauss–Newton):"]
        head += [f"#   {line}" for line in self.summary().splitlines()]
        return "\n".join(head) + "\n" + tomli_w.dumps(self.config)

    def report(self) -> dict:
        """JSON-ready diagnostics."""
        o = self.optimum
        return {
            "model": self.model,
            "params": self.params,
            "stderr": self.stderr,
            "init": self.init,
            "units": self.units,
            "identifiable": self.identifiable,
            "loss_initial": float(self.loss_history[0]),
            "loss_final": o.loss,
            "loss_history": [float(x) for x in self.loss_history],
            "loss_starts": [float(x) for x in o.loss_starts],
            "theta_starts": o.theta_starts.tolist(),
            "fisher_eigenvalues": o.eigenvalues.tolist(),
            "fisher_eigenvectors": o.eigenvectors.tolist(),
            "iterations": {"adam": o.iterations[0], "lbfgs": o.iterations[1]},
            "n_rows": int(len(self.data["freq_hz"])),
            "n_failed": self.n_failed,
            "wall_time_s": self.wall_time_s,
            "settings": self.settings,
        }

    def save(self, out: str | Path, plot=None) -> dict[str, Path]:
        """Write the fitted config (TOML), a JSON report and, with ``plot`` (a function
        ``plot(result, path) -> path``, e.g. ``jaxseat.plots.plot_fit``), a diagnostics PNG."""
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(self.to_toml())
        paths = {"toml": out, "json": out.with_suffix(".json")}
        paths["json"].write_text(json.dumps(self.report(), indent=2))
        if plot is not None:
            paths["png"] = plot(self, out.with_suffix(".png"))
        return paths


# --- building the problem -------------------------------------------------------------------------
def _base_models(setup: Setup, spec: RunSpec, conds: list[dict]):
    """One concrete base model per condition, stacked (leading axis = condition); conditions
    that differ only in their level share one built model."""
    fixed = {k: v for k, v in spec.grid.items() if k not in ("accel_g", *setup.condition_keys)}
    if fixed:
        raise ConfigError(
            f"fit: config key(s) {sorted(fixed)} list several values; a fit needs one value each "
            "(the data's levels and masses set the conditions)"
        )
    names = [k for k in spec.params if k != "accel_g"]
    rows = [tuple(c.get(k, spec.params[k]) for k in names) for c in conds]
    unique = list(dict.fromkeys(rows))
    values = {k: np.asarray([u[j] for u in unique], float) for j, k in enumerate(names)}
    models = setup.build(spec, values)
    idx = np.asarray([unique.index(r) for r in rows])
    return jax.tree.map(lambda x: jnp.asarray(x)[idx], models)


# Address tables per (model, n_k, n_prony). An Address holds closures and compares by identity;
# as a static field of FrfProblem, one object per address lets later fits of the same shapes
# reuse the compiled residual kernel instead of compiling it again.
_ADDRESS_TABLES: dict[tuple[str, int, int], dict[str, Address]] = {}


def _address_table(setup: Setup, n_k: int, n_p: int) -> dict[str, Address]:
    key = (setup.model, n_k, n_p)
    if key not in _ADDRESS_TABLES:
        _ADDRESS_TABLES[key] = setup.addresses(n_k, n_p)
    return _ADDRESS_TABLES[key]


def _parameters(spec: RunSpec, table: dict[str, Address], base_one) -> tuple[tuple[Bounded, ...], tuple]:
    params, addrs = [], []
    for name, entry in spec.fit["parameters"].items():
        try:
            addr = resolve(name, table)
        except KeyError as e:
            raise ConfigError(f"config key 'fit.parameters.{name}': {e.args[0]}") from None
        init = entry.get("init", addr.get_model(base_one))
        lo, hi = entry.get("lower", -math.inf), entry.get("upper", math.inf)
        try:
            tr = entry.get("transform") or Bounded.default_transform(lo, hi)
            params.append(Bounded(addr.name, init, lo, hi, tr))
        except ValueError as e:
            raise ConfigError(f"config key 'fit.parameters.{name}': {e}") from None
        addrs.append(addr)
    names = [a.name for a in addrs]
    if len(set(names)) != len(names):
        raise ConfigError(f"config key 'fit.parameters' names one field twice: {names}")
    return tuple(params), tuple(addrs)


def _checked_rows(setup: Setup, spec: RunSpec, data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The data rows the fit uses (``output`` and ``direction`` filled in), checked against the
    model and the config."""
    fit = spec.fit
    model_cls_outputs = setup.outputs_for(spec)[0]
    if "output" not in data:
        data["output"] = np.asarray([model_cls_outputs[0]] * len(data["freq_hz"]))
    if "outputs" in fit:
        keep = np.isin(data["output"], fit["outputs"])
        data = {k: v[keep] for k, v in data.items()}
        if not keep.any():
            raise ConfigError(f"fit: no data rows for fit.outputs = {fit['outputs']}")
    bad = sorted(set(data["output"]) - set(model_cls_outputs))
    if bad:
        raise ConfigError(
            f"fit data: output(s) {bad} are not outputs of {spec.model}; use {model_cls_outputs}"
        )
    if "mass" in data and "mass" not in setup.condition_keys:
        raise ConfigError(
            f"fit data: column 'mass' is not a condition of {spec.model} (the foam block's); drop it"
        )
    if np.max(data["harmonic"]) > spec.harmonics:
        raise ConfigError(
            f"fit data has harmonic {int(np.max(data['harmonic']))}; raise sweep.harmonics to at least that"
        )
    levels = spec.grid.get("accel_g")
    if levels is not None:
        extra = sorted(set(data["accel_g"]) - set(levels))
        if extra:
            raise ConfigError(f"fit data has accel_g {extra} g, not in excitation.accel_g = {levels}")

    labels = direction_labels(spec.direction)
    if "direction" not in data:
        data["direction"] = np.asarray([labels[0]] * len(data["freq_hz"]))
    bad = sorted(set(data["direction"]) - set(labels))
    if bad:
        raise ConfigError(
            f"fit data has direction {bad} but sweep.direction = {spec.direction!r} gives {labels}; "
            "set sweep.direction to match (e.g. 'both')"
        )
    return data


def _row_index(setup: Setup, spec: RunSpec, data: dict[str, np.ndarray]):
    """(conditions, frequency grid, row indices) of the data rows."""
    labels = direction_labels(spec.direction)
    model_cls_outputs = setup.outputs_for(spec)[0]
    cond_keys = ["accel_g"] + [k for k in setup.condition_keys if k in data]
    cond_tuples = sorted({tuple(float(data[k][i]) for k in cond_keys) for i in range(len(data["freq_hz"]))})
    conds = [dict(zip(cond_keys, t, strict=True)) for t in cond_tuples]
    cond_of = {t: i for i, t in enumerate(cond_tuples)}
    cond = np.asarray(
        [cond_of[tuple(float(data[k][i]) for k in cond_keys)] for i in range(len(data["freq_hz"]))]
    )

    freqs = np.asarray(spec.freqs if spec.freqs else sorted(set(data["freq_hz"].tolist())), float)
    fidx = np.abs(data["freq_hz"][:, None] - freqs[None, :]).argmin(axis=1)
    off = np.abs(freqs[fidx] - data["freq_hz"]) > 1e-9 * np.maximum(freqs[fidx], 1.0)
    if off.any():
        i = int(np.argmax(off))
        raise ConfigError(
            f"fit data row {i}: freq_hz = {data['freq_hz'][i]} is not on the sweep.freq_hz grid; put it on "
            "the grid or leave sweep.freq_hz out (the data's frequencies are then used)"
        )
    pairs = sorted({(int(c), int(f)) for c, f in zip(cond, fidx, strict=True)})
    pair_of = {p: i for i, p in enumerate(pairs)}
    pair = np.asarray([pair_of[(int(c), int(f))] for c, f in zip(cond, fidx, strict=True)])
    out_idx = np.asarray([model_cls_outputs.index(o) for o in data["output"]])
    dir_idx = np.asarray([labels.index(d) for d in data["direction"]])

    index = dict(
        cond=jnp.asarray(cond),
        direction=jnp.asarray(dir_idx),
        freq=jnp.asarray(fidx),
        pair=jnp.asarray(pair),
        pair_cond=jnp.asarray([p[0] for p in pairs]),
        pair_freq=jnp.asarray([freqs[p[1]] for p in pairs]),
        output=jnp.asarray(out_idx),
        harmonic=jnp.asarray(data["harmonic"]),
    )
    return conds, freqs, FrfIndex(**index)


def build_problem(spec: RunSpec, data: dict[str, np.ndarray]):
    """(problem, bounded parameters, addresses, data, frequency grid, conditions) of a fit config."""
    fit = spec.fit
    setup = get_setup(spec.model)
    data = _checked_rows(setup, spec, data)
    conds, freqs, index = _row_index(setup, spec, data)
    models = _base_models(setup, spec, conds)
    base_one = jax.tree.map(lambda x: x[0], models)
    n_k, n_p = len(spec.foam["k"]), len(spec.foam["a"])
    params, addrs = _parameters(spec, _address_table(setup, n_k, n_p), base_one)

    weight = data.get("weight", np.ones(len(data["freq_hz"])))
    phase_w = fit["phase_weight"]
    has_phase = ("phase" in data) and phase_w > 0
    prow = np.flatnonzero(np.isfinite(data["phase"])) if has_phase else np.zeros(0, int)
    amp = data["amplitude"]
    # Linear loss: residual relative to the largest amplitude of the same output and harmonic.
    scale = np.ones_like(amp)
    for o in set(data["output"]):
        for h in set(data["harmonic"].tolist()):
            sel = (data["output"] == o) & (data["harmonic"] == h)
            if sel.any():
                scale[sel] = amp[sel].max()
    if fit["loss"] not in LOSSES:
        raise ConfigError(f"config key 'fit.loss' = {fit['loss']!r}; choose one of {LOSSES}")
    problem = FrfProblem(
        models=models,
        accel=jnp.asarray([c["accel_g"] * G for c in conds]),
        freqs=jnp.asarray(freqs),
        index=index,
        log_amp=jnp.log(jnp.asarray(amp)),
        amp=jnp.asarray(amp),
        amp_scale=jnp.asarray(scale),
        amp_weight=jnp.asarray(weight),
        phase_row=jnp.asarray(prow, dtype=int),
        phase=jnp.asarray(data["phase"][prow] if has_phase else np.zeros(0)),
        phase_weight=jnp.asarray(weight[prow] * phase_w if has_phase else np.zeros(0)),
        settings=steady_settings(spec),
        direction=spec.direction,
        addresses=addrs,
        loss=fit["loss"],
        penalty=fit["failed_penalty"],
        solver=steady_solver(spec),
    )
    return problem, params, addrs, data, freqs, conds


def _fitted_config(spec: RunSpec, addrs, theta, freqs, conds) -> dict:
    cfg = copy.deepcopy(spec.raw)
    for a, v in zip(addrs, theta, strict=True):
        a.set_config(cfg, float(v))
    cfg["sweep"]["freq_hz"] = [float(f) for f in freqs]
    levels = sorted({c["accel_g"] for c in conds})
    cfg["excitation"]["accel_g"] = levels if len(levels) > 1 else levels[0]
    setup = get_setup(spec.model)
    for key in (k for k in setup.condition_keys if k in conds[0]):
        vals = sorted({c[key] for c in conds})
        setup.set_parameter(cfg, key, vals if len(vals) > 1 else vals[0])
    return cfg


def optimum_fields(opt: Optimum, params, addrs) -> dict:
    """The ``FitResult`` fields that come from the optimum (host values by parameter name)."""
    names = [a.name for a in addrs]
    return {
        "params": {k: float(v) for k, v in zip(names, opt.theta, strict=True)},
        "stderr": {k: float(v) for k, v in zip(names, opt.stderr, strict=True)},
        "init": {k: float(b.init) for k, b in zip(names, params, strict=True)},
        "units": {a.name: a.unit for a in addrs},
        "identifiable": {k: bool(v) for k, v in zip(names, opt.identifiable, strict=True)},
        "loss_history": opt.loss_history,
        "optimum": opt,
    }


def optimizer_settings(fit_tab: dict) -> OptimizerSettings:
    """The optimizer settings of a resolved [fit] table."""
    keys = ("starts", "seed", "adam_steps", "learning_rate", "lbfgs_steps", "ftol", "gtol")
    return OptimizerSettings(**{k: fit_tab[k] for k in (*keys, "identifiability_tol")})


def _progress_bar(total: int, enabled: bool):
    """(bar, hook) of a fit: ``hook`` advances the bar per optimizer step; ``bar.close()`` ends it at
    the step reached, marked "converged" when the optimizer stopped before its step budget (so an
    early stop does not read as an abort)."""
    from tqdm.auto import tqdm

    bar = tqdm(total=total, disable=not enabled, desc="fit", unit="iter", file=sys.stderr)
    close, last = bar.close, {"post": ""}

    def hook(stage, i, n, best):
        last["post"] = f"{stage} loss={best:.4g}"
        bar.set_postfix_str(last["post"])
        bar.update(1)

    def finish():
        if sys.exc_info()[0] is None and 0 < bar.n < (bar.total or 0):
            bar.total = bar.n
            bar.set_postfix_str(f"{last['post']}, converged at step {bar.n} of {total}")
        close()

    bar.close = finish
    return bar, hook


def _table_of(spec: RunSpec, data, base: Path | None) -> dict:
    outputs = tuple(spec.fit.get("outputs", ())) or None
    columns = None
    if data is None or isinstance(data, str | Path):
        path = Path(spec.fit.get("data", "")) if data is None else Path(data)
        if path.suffix.lower() == ".nc":  # a Dataset of this model: its setup names the variables
            columns = get_setup(spec.model).data_columns(outputs)
    if data is None:
        if "data" not in spec.fit:
            raise ConfigError("config key 'fit.data' is missing: give a CSV or NetCDF file")
        path = Path(spec.fit["data"])
        if base is not None and not path.is_absolute() and (base / path).exists():
            path = base / path
        return read_frf_data(path, outputs, columns)
    if isinstance(data, str | Path):
        return read_frf_data(data, outputs, columns)
    return validate_table(dict(data))


def simulate(config: str | Path | dict | RunSpec, data: dict | str | Path | None = None) -> dict:
    """The model's values on the rows of a data table, at the fit parameters' start values.

    Returns a copy of the table with ``amplitude`` and ``phase`` replaced by the model's (e.g. to
    make synthetic data for a recovery study, with the truth as ``init``). Rows whose solve
    failed are dropped, and their count is in the ``"failed"`` entry. A dict ``data`` needs only
    the row columns (``freq_hz``, ``accel_g``, ``harmonic``, ...); ``amplitude`` may be left out.
    """
    base = Path(config).parent if isinstance(config, str | Path) else None
    spec = config if isinstance(config, RunSpec) else load_config(config)
    if not spec.fit:
        raise ConfigError("the config has no [fit] table; add fit.parameters (and the rows as data)")
    if isinstance(data, dict) and "amplitude" not in data and "freq_hz" in data:
        data = {**data, "amplitude": np.ones(np.shape(np.ravel(np.asarray(data["freq_hz"]))))}
    problem, params, _, table, _, _ = build_problem(spec, _table_of(spec, data, base))
    x, status = _curves_at_starts(problem, params, 1, 0)
    ok = status == 0
    out = {k: v[ok] for k, v in table.items()}
    out["amplitude"] = np.abs(x)[ok]
    out["phase"] = np.angle(x)[ok]
    out["failed"] = int((~ok).sum())
    return out


def _curves_at_starts(problem: FrfProblem, params: tuple[Bounded, ...], starts: int, seed: int):
    """Coefficients and statuses of the data rows at the parameters' inits, from the fit's kernel
    for a batch of ``starts`` starts (the fit's own batch shape: the program is shared)."""
    u = unconstrained(params, jnp.asarray(start_points(params, starts, seed)))
    _, _, (x, status) = residual_kernel(problem.residuals_and_coefficients, params, has_aux=True)(u)
    return np.asarray(x[0]), np.asarray(status[0])


def fit_frf(
    config: str | Path | dict | RunSpec,
    data: dict | str | Path | None = None,
    *,
    progress: bool | None = None,
) -> FitResult:
    """Fit the ``[fit]`` parameters of a frequency-response config to data.

    Args:
        config: TOML path, dict or validated ``RunSpec`` with a ``[fit]`` table.
        data: a data table (dict of columns, see ``jaxseat.io._frf_data``) or a CSV/NetCDF
            path; default the config's ``fit.data`` (relative to the config file).
        progress: show a progress bar (default: the config's ``run.progress``).
    """
    base = Path(config).parent if isinstance(config, str | Path) else None
    spec = config if isinstance(config, RunSpec) else load_config(config)
    if not spec.fit:
        raise ConfigError("the config has no [fit] table; add fit.data and fit.parameters")
    table = _table_of(spec, data, base)
    t0 = time.perf_counter()
    problem, params, addrs, table, freqs, conds = build_problem(spec, table)
    fit_tab = spec.fit
    settings = optimizer_settings(fit_tab)
    show = spec.run["progress"] if progress is None else progress
    bar, hook = _progress_bar(settings.adam_steps + settings.lbfgs_steps, show)
    try:
        opt = minimize(problem.residuals_and_coefficients, params, settings, hook, has_aux=True)
    finally:
        bar.close()

    # The curves come from the kernel the optimizer ran (no second compiled program): at the best
    # start's final point, and at the inits (the same batch of starts; `simulate` with one start
    # runs the same program as a one-start fit of the same problem structure).
    x_fit, status = opt.aux[opt.best][2]
    x_init = _curves_at_starts(problem, params, settings.starts, settings.seed)[0]
    n_failed = int(np.sum(status != 0))
    wall = time.perf_counter() - t0
    return FitResult(
        **optimum_fields(opt, params, addrs),
        data=table,
        fitted={"amplitude": np.abs(np.asarray(x_fit)), "phase": np.angle(np.asarray(x_fit))},
        initial={"amplitude": np.abs(np.asarray(x_init)), "phase": np.angle(np.asarray(x_init))},
        config=_fitted_config(spec, addrs, opt.theta, freqs, conds),
        n_failed=n_failed,
        wall_time_s=wall,
        model=spec.model,
        output_names=get_setup(spec.model).outputs_for(spec)[0],
        settings={**fit_tab, "parameters": {b.name: vars(b) for b in params}},
    )
