"""Run configurations: the model-agnostic sections and the validated ``RunSpec``.

A config is a nested mapping (from a TOML file or a dict). The model's own sections are parsed by
its setup (``jaxseat.setups``, which also holds ``load_config``); this module validates the
sections every model shares ([foam], [excitation], [sweep], [steady_state], [analysis],
[continuation], [run], [fit]) and assembles the ``RunSpec``. Scalars of the model section and
of ``[excitation]`` given as lists become grid dimensions named after the key. It builds no models.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from ..comfort import INPUT_CLASSES, ROAD_CLASSES
from ..engine import BUCKETS, DIRECTIONS, SteadyStateSettings
from ..foam import DEFAULT_STRAIN_MAX, TABLE1_A, TABLE1_ALPHA, TABLE1_K
from ._methods import CONTINUATION_KEYS, HARMONIC_BALANCE_KEYS, METHODS, SHOOTING_KEYS, solver_section
from ._schema import (
    ConfigError,
    Key,
    check_fit_data,
    check_keys,
    keys_of,
    nonneg,
    number,
    parse_freqs,
    positive,
    quantity_weights,
    resolve_path,
    section,
    validate_value,
)

FOAM_KEYS = {
    "k": Key("floats", list(TABLE1_K), "Pa", None, "", "elastic polynomial coefficients k_1..k_M"),
    "a": Key("floats", list(TABLE1_A), "Pa", None, "", "Prony moduli a_i"),
    "alpha": Key("floats", list(TABLE1_ALPHA), "1/s", positive, "> 0", "Prony decay rates alpha_i"),
    "strain_max": Key(
        "float", DEFAULT_STRAIN_MAX, "1", lambda x: 0 < x < 1, "in (0, 1)", "end of the valid strain range"
    ),
    "file": Key("str", None, "path to a TOML file with a [foam] table", doc="foam law from a file"),
}

EXCITATION_KINDS = ("harmonic", "signal", "spectrum", "road")
EXCITATION_AXES = ("z", "x")
_AXIS_DOC = "kind = 'harmonic': base axis shaken, z vertical or x fore-aft (models with a fore-aft freedom)"
_SEED = Key("grid_float", 0, "1", lambda x: x >= 0 and float(x).is_integer(), "a non-negative integer")
EXCITATION_KEYS = {
    "kind": Key(
        "str",
        "harmonic",
        "",
        lambda k: k in EXCITATION_KINDS,
        f"one of {EXCITATION_KINDS}",
        "sinusoid (frequency response) or a floor signal for analysis.kind = 'ride'",
    ),
    "accel_g": Key(
        "grid_float", 0.1, "g (peak base acceleration, g = 9.81 m/s^2)", positive, "> 0", "excitation level"
    ),
    "axis": Key("str", "z", "", EXCITATION_AXES.__contains__, f"one of {EXCITATION_AXES}", _AXIS_DOC),
    "file": Key("str", None, "path to a CSV time_s, accel_z[, accel_x] (s, m/s^2)", doc="kind = 'signal'"),
    "spectrum": Key(
        "str", None, "an EM class (EM1..EM9) or a CSV f_hz, psd", doc="kind = 'spectrum': the floor PSD"
    ),
    "road_class": Key("str", None, "ISO 8608 class A..H", doc="kind = 'road'"),
    "speed_kmh": Key("grid_float", 60.0, "km/h", positive, "> 0", "kind = 'road': vehicle speed"),
    "sample_rate": Key("float", 1000.0, "Hz", positive, "> 0", "ride output rate (signals are resampled)"),
    "duration": Key("float", 60.0, "s", positive, "> 0", "kind = 'spectrum' | 'road': record length"),
    "seed": Key(_SEED.kind, 0, "1", _SEED.check, _SEED.rule, "random phases (a list: Monte Carlo grid)"),
    "scale": Key("grid_float", 1.0, "1", positive, "> 0", "multiplies the floor signal (levels)"),
    "lead_in": Key(
        "float", 2.0, "s", nonneg, ">= 0", "kind = 'spectrum' | 'road': periodic lead-in before the record"
    ),
}
# The keys each excitation kind accepts (besides ``kind``) and those it requires.
_EXCITATION_USES = {
    "harmonic": (("accel_g", "axis"), ()),
    "signal": (("file", "sample_rate", "scale"), ("file",)),
    "spectrum": (("spectrum", "sample_rate", "duration", "seed", "scale", "lead_in"), ("spectrum",)),
    "road": (
        ("road_class", "speed_kmh", "sample_rate", "duration", "seed", "scale", "lead_in"),
        ("road_class",),
    ),
}

# "continuation": pseudo-arclength continuation of periodic orbits from the first to the last
# sweep frequency (jaxseat.engine._continuation), with the [continuation] table's step control.
SWEEP_DIRECTIONS = (*DIRECTIONS, "continuation")
SWEEP_KEYS = {
    "freq_hz": Key("freqs", None, "Hz", doc="frequencies: a list or {start, stop, step}"),
    "direction": Key(
        "str",
        "independent",
        "",
        lambda d: d in SWEEP_DIRECTIONS,
        f"one of {SWEEP_DIRECTIONS}",
        "independent points, up/down/both sweeps, or branch continuation",
    ),
    "harmonics": Key("int", 3, "", lambda h: h >= 1, ">= 1", "harmonics extracted"),
    "method": Key(
        "str",
        "transient",
        "",
        lambda m: m in METHODS,
        f"one of {METHODS}",
        "steady state by integration through the transient, by shooting, or by harmonic balance",
    ),
}

STEADY_KEYS = keys_of(SteadyStateSettings)

ANALYSIS_KEYS = {
    "kind": Key("str", None, "", None, "", "the analysis; the model's first is the default"),
}

RUN_KEYS = {
    "chunk_size": Key("int", 64, "grid points per compiled batch", positive, ">= 1"),
    "progress": Key("bool", True, "", doc="show a progress bar"),
    "devices": Key("devices", 1, "devices the grid is sharded over: 'all' or a count"),
    # Straggler control (jaxseat.engine._buckets): "cost" orders the grid points by a cost proxy before
    # chunking, so slow points share chunks; "none" keeps the grid order.
    "bucket": Key("str", "cost", "", lambda s: s in BUCKETS, f"one of {BUCKETS}", "grid-point ordering"),
}

# [fit] (parameter identification from frequency-response data; jaxseat.fit / `jaxseat fit`).
FIT_KEYS = {
    "data": Key("str", None, "path to a CSV or jaxseat NetCDF frequency-response file"),
    "parameters": Key("table", None, "name = {init, lower, upper, transform}"),
    "targets": Key("strs", None, "biodynamic data (CSV, UFF 58) or shipped curve names, fitted together"),
    "weights": Key("table", None, "quantity = weight of the biodynamic targets (default 1 each)"),
    "outputs": Key("strs", None, "model outputs to fit (default: all in the data)"),
    "loss": Key("str", "log", "", lambda x: x in ("log", "linear"), "log | linear"),
    "phase_weight": Key(
        "float", 0.0, "weight of a phase residual (rad) vs a log-amplitude one", nonneg, ">= 0"
    ),
    "starts": Key("int", 1, "configured init + Latin-hypercube starts", positive, ">= 1"),
    "seed": Key("int", 0, "", nonneg, ">= 0"),
    "adam_steps": Key("int", 60, "", nonneg, ">= 0"),
    "learning_rate": Key("float", 0.05, "unconstrained units per step", positive, "> 0"),
    "lbfgs_steps": Key("int", 40, "", nonneg, ">= 0"),
    "ftol": Key("float", 1e-10, "relative loss change", positive, "> 0"),
    "gtol": Key("float", 1e-9, "gradient norm (unconstrained units)", positive, "> 0"),
    "identifiability_tol": Key("float", 1e-6, "eigenvalue / largest", positive, "> 0"),
    "failed_penalty": Key("float", 5.0, "residual given to a row whose solve failed", positive, "> 0"),
}
FIT_PARAM_KEYS = ("init", "lower", "upper", "transform")

# The sections every model shares (the model's own ones come from its setup).
GENERIC_SECTIONS = {
    "foam": FOAM_KEYS,
    "excitation": EXCITATION_KEYS,
    "sweep": SWEEP_KEYS,
    "steady_state": STEADY_KEYS,
    "analysis": ANALYSIS_KEYS,
    "continuation": CONTINUATION_KEYS,
    "run": RUN_KEYS,
    "fit": FIT_KEYS,
    "harmonic_balance": HARMONIC_BALANCE_KEYS,
    "shooting": SHOOTING_KEYS,
}


@dataclass
class ModelSection:
    """What a setup's parser returns for its model's own config sections.

    Attributes:
        params: flat model parameters (lists only for grid dimensions).
        units: parameter -> unit.
        extra: non-grid model settings (e.g. the seat's profiles).
        raw: the resolved model sections, as they go into the resolved config.
    """

    params: dict[str, Any]
    units: dict[str, str]
    extra: dict[str, Any] = field(default_factory=dict)
    raw: dict[str, Any] = field(default_factory=dict)


@dataclass
class RunSpec:
    """A validated run: everything normalized to plain Python values in SI units (accel in g)."""

    model: str
    params: dict[str, Any]  # model section, lists kept only for grid dims
    grid: dict[str, list]  # ordered grid dimensions -> coordinate values
    foam: dict[str, Any]
    freqs: list[float]
    direction: str
    harmonics: int
    steady_state: dict[str, Any]
    analysis: str
    run: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)  # non-grid model settings (seat profiles, ...)
    sections: dict[str, dict] = field(default_factory=dict)  # the setup's analysis sections, resolved
    fit: dict[str, Any] = field(default_factory=dict)  # the [fit] table, empty when absent
    method: str = "transient"  # sweep.method
    continuation: dict[str, Any] = field(default_factory=dict)  # the [continuation] table, resolved
    excitation: dict[str, Any] = field(default_factory=dict)  # the [excitation] table, resolved
    solver_settings: dict[str, Any] = field(default_factory=dict)  # the sweep.method's own section, resolved

    def toml(self) -> str:
        """The resolved configuration (defaults filled in) as TOML text."""
        return tomli_w.dumps(self.raw)


def fit_section(cfg: dict) -> dict:
    """The validated [fit] table (defaults filled in); parameter names are checked by the fitter."""
    tab = cfg.get("fit", {})
    check_keys(tab, FIT_KEYS, "fit")
    out: dict[str, Any] = {}
    for k, spec in FIT_KEYS.items():
        if k not in tab:
            if spec.default is not None:
                out[k] = spec.default
            continue
        v = tab[k]
        if k == "weights":
            out[k] = quantity_weights(v, "fit.weights")
        elif spec.kind == "table":
            out[k] = _fit_parameters(v)
        elif spec.kind == "strs":
            if not isinstance(v, list) or not v or not all(isinstance(x, str) for x in v):
                what = "data files or reference names" if k == "targets" else "output names"
                raise ConfigError(f"config key 'fit.{k}' must be a non-empty list of {what}")
            out[k] = list(v)
        else:
            out[k] = validate_value(v, spec, f"fit.{k}")
    if "parameters" not in out:
        raise ConfigError("config key 'fit.parameters' is missing: name the model fields to fit")
    return out


def _fit_parameters(v) -> dict:
    if not isinstance(v, dict) or not v:
        raise ConfigError(
            "config key 'fit.parameters' must be a non-empty table: name = {init, lower, upper}, "
            "e.g. parameters = { damping = { init = 5.0, lower = 0.1, upper = 100.0 } }"
        )
    params = {}
    for name, p in v.items():
        where = f"fit.parameters.{name}"
        if not isinstance(p, dict):
            raise ConfigError(f"config key '{where}' must be a table {{init, lower, upper}}, got {p!r}")
        check_keys(p, dict.fromkeys(FIT_PARAM_KEYS), where)
        entry = {}
        for kk in ("init", "lower", "upper"):
            if kk in p:
                entry[kk] = number(p[kk], f"{where}.{kk}", "float")
        if "transform" in p:
            entry["transform"] = validate_value(p["transform"], Key("str", None, ""), f"{where}.transform")
        params[name] = entry
    return params


def excitation_section(cfg: dict, base: Path | None, analysis: str) -> dict:
    """The validated [excitation] table: ``{"accel_g": ...}`` for a sinusoid (as before kinds
    existed), otherwise ``kind`` and the keys of that kind with defaults filled in (``file`` and a
    PSD file resolved against the config's folder, ``seed`` as int or list of ints)."""
    tab = cfg.get("excitation", {})
    check_keys(tab, EXCITATION_KEYS, "excitation")
    kind = section({"excitation": {"kind": tab.get("kind", "harmonic")}}, "excitation", EXCITATION_KEYS)[
        "kind"
    ]
    allowed, required = _EXCITATION_USES[kind]
    for k in tab:
        if k != "kind" and k not in allowed:
            raise ConfigError(
                f"config key 'excitation.{k}' does not apply to excitation.kind = {kind!r}; "
                f"that kind takes {', '.join(allowed)}"
            )
    for k in required:
        if k not in tab:
            raise ConfigError(f"config key 'excitation.{k}' is missing: excitation.kind = {kind!r} needs it")
    if (kind == "harmonic") != (analysis != "ride"):
        need = "'signal', 'spectrum' or 'road'" if analysis == "ride" else "'harmonic' (the default)"
        raise ConfigError(
            f"config key 'excitation.kind' = {kind!r} does not fit analysis.kind = {analysis!r}; "
            f"use excitation.kind = {need}" + ("" if analysis == "ride" else " or analysis.kind = 'ride'")
        )
    schema = {k: EXCITATION_KEYS[k] for k in allowed}
    out = section({"excitation": {k: v for k, v in tab.items() if k != "kind"}}, "excitation", schema)
    if kind == "harmonic":
        if "axis" not in tab:  # the vertical default stays implicit: a vertical config is unchanged
            out.pop("axis")
        return out
    if "seed" in out:
        out["seed"] = [int(x) for x in out["seed"]] if isinstance(out["seed"], list) else int(out["seed"])
    if kind == "signal":
        out["file"] = str(resolve_path(out["file"], base))
    if kind == "spectrum" and out["spectrum"] not in INPUT_CLASSES:
        path = resolve_path(out["spectrum"], base)
        if not path.exists():
            raise ConfigError(
                f"config key 'excitation.spectrum' = {out['spectrum']!r} is neither an input class "
                f"({', '.join(INPUT_CLASSES)}) nor an existing CSV file (f_hz, psd)"
            )
        out["spectrum"] = str(path)
    if kind == "road" and out["road_class"] not in ROAD_CLASSES:
        raise ConfigError(
            f"config key 'excitation.road_class' = {out['road_class']!r}; "
            f"choose one of {', '.join(ROAD_CLASSES)}"
        )
    return {"kind": kind, **out}


def foam_section(cfg: dict, base: Path | None) -> dict:
    """The validated [foam] table (a table, a file name, or a table with ``file``)."""
    spec = cfg.get("foam", {})
    if isinstance(spec, str):
        spec = {"file": spec}
    check_keys(spec, FOAM_KEYS, "foam")
    table = dict(spec)
    own = {k: v for k, v in FOAM_KEYS.items() if k != "file"}
    if "file" in table:
        path = resolve_path(table.pop("file"), base)
        if not path.exists():
            raise ConfigError(f"config key 'foam.file': no such file {str(path)!r}")
        with open(path, "rb") as fh:
            loaded = tomllib.load(fh)
        if "foam" not in loaded:
            raise ConfigError(f"config key 'foam.file': {str(path)!r} has no [foam] table")
        check_keys(loaded["foam"], own, f"foam ({path})")
        table = {**loaded["foam"], **table}
    out = section({"foam": table}, "foam", own)
    if len(out["a"]) != len(out["alpha"]):
        raise ConfigError(
            f"config keys 'foam.a' and 'foam.alpha' must have equal lengths, got {len(out['a'])} and "
            f"{len(out['alpha'])}"
        )
    return out


def _sweep(cfg: dict, analysis: str) -> tuple[dict, dict, dict, list[float]]:
    """(sweep table, continuation table, fit table, frequencies), cross-checked."""
    sweep_tab = cfg.get("sweep", {})
    check_keys(sweep_tab, SWEEP_KEYS, "sweep")
    sweep = section({"sweep": {k: v for k, v in sweep_tab.items() if k != "freq_hz"}}, "sweep", SWEEP_KEYS)
    continuation = section(cfg, "continuation", CONTINUATION_KEYS)
    if sweep["direction"] == "continuation":
        if sweep_tab.get("method") == "transient":
            raise ConfigError(
                "config key 'sweep.method' = 'transient' cannot trace a branch: sweep.direction = "
                "'continuation' continues periodic orbits by shooting; drop sweep.method or set 'shooting'"
            )
        if sweep["method"] != "harmonic_balance":
            sweep["method"] = "shooting"
        if not (continuation["ds_min"] <= continuation["ds0"] <= continuation["ds_max"]):
            raise ConfigError(
                "config keys 'continuation.ds_min' <= 'continuation.ds0' <= 'continuation.ds_max' must hold, "
                f"got {continuation['ds_min']}, {continuation['ds0']}, {continuation['ds_max']}"
            )
        if "fit" in cfg:
            raise ConfigError(
                "config section 'fit' needs sweep.direction = 'independent', 'up', 'down' or 'both', "
                "not 'continuation'"
            )
    elif "continuation" in cfg:
        raise ConfigError(
            "config section 'continuation' applies only with sweep.direction = 'continuation'; "
            f"got {sweep['direction']!r}"
        )
    fit = fit_section(cfg) if "fit" in cfg else {}
    check_fit_data(fit, analysis)
    if analysis == "frequency_response" and not ("freq_hz" not in sweep_tab and fit):
        if "freq_hz" not in sweep_tab:
            raise ConfigError(
                "config key 'sweep.freq_hz' is missing: give a list of Hz or {start, stop, step}"
            )
        freqs = parse_freqs(sweep_tab["freq_hz"])
        if sweep["direction"] == "continuation" and (len(freqs) < 2 or freqs[0] == freqs[-1]):
            raise ConfigError(
                "config key 'sweep.freq_hz' must give two different frequencies for sweep.direction = "
                "'continuation' (the branch runs from the first to the last)"
            )
    else:
        freqs = parse_freqs(sweep_tab["freq_hz"]) if "freq_hz" in sweep_tab else []
    return sweep, continuation, fit, freqs


def analysis_kind(cfg: dict, model: str, kinds: tuple[str, ...], all_kinds: tuple[str, ...]) -> str:
    """The validated ``analysis.kind``: one of ``kinds`` (the model's, the first is the default);
    ``all_kinds`` are those of every model."""
    rule = f"one of {kinds} for model = {model!r}"
    schema = {"kind": Key("str", kinds[0], "", lambda k: k in all_kinds, rule)}
    check_keys(cfg.get("analysis", {}), schema, "analysis")
    analysis = section({"analysis": {"kind": kinds[0], **cfg.get("analysis", {})}}, "analysis", schema)[
        "kind"
    ]
    if analysis not in kinds:
        raise ConfigError(
            f"config key 'analysis.kind' = {analysis!r} does not apply to model = {model!r}; "
            f"choose one of {kinds}"
        )
    return analysis


def assemble_spec(
    cfg: dict,
    base: Path | None,
    model: str,
    own: ModelSection,
    analysis: str,
    steady_defaults: dict[str, Any],
    analysis_sections: dict[str, dict],
) -> RunSpec:
    """The ``RunSpec`` from the model's parsed sections and the shared sections of ``cfg``.

    ``analysis_sections`` are the setup's sections for its own analyses (name -> schema); the one
    named like the chosen analysis goes into the resolved config.
    """
    params, units = dict(own.params), dict(own.units)
    excitation = excitation_section(cfg, base, analysis)
    sections = {name: section(cfg, name, schema) for name, schema in analysis_sections.items()}
    sweep, continuation, fit, freqs = _sweep(cfg, analysis)
    steady_schema = {
        k: Key(v.kind, steady_defaults[k], v.unit, v.check, v.rule, v.doc) if k in steady_defaults else v
        for k, v in STEADY_KEYS.items()
    }
    steady = section(cfg, "steady_state", steady_schema)
    if steady["samples_per_cycle"] <= 2 * sweep["harmonics"]:
        raise ConfigError(
            f"config key 'steady_state.samples_per_cycle' = {steady['samples_per_cycle']} must exceed "
            f"2 x sweep.harmonics = {2 * sweep['harmonics']}"
        )
    run = section(cfg, "run", RUN_KEYS)
    foam = foam_section(cfg, base)

    grid = {k: v for k, v in params.items() if isinstance(v, list)}
    if "accel_g" in excitation:  # a sinusoid; the other kinds' grid dimensions are the ride's
        units["accel_g"] = "g"
        if isinstance(excitation["accel_g"], list):
            grid["accel_g"] = excitation["accel_g"]
        params["accel_g"] = excitation["accel_g"]
    raw = {
        "model": model,
        **own.raw,
        "foam": foam,
        "excitation": excitation,
        "sweep": {**sweep, **({"freq_hz": freqs} if freqs else {})},
        "steady_state": steady,
        "analysis": {"kind": analysis},
        "run": run,
    }
    if sweep["direction"] == "continuation":
        raw["continuation"] = continuation
    solver_tab = solver_section(cfg, sweep["method"], sweep["harmonics"], sweep["direction"])
    if solver_tab:
        raw[sweep["method"]] = solver_tab
    if analysis in sections:
        raw[analysis] = sections[analysis]
    return RunSpec(
        model=model,
        params=params,
        grid=grid,
        foam=foam,
        freqs=freqs,
        direction=sweep["direction"],
        harmonics=sweep["harmonics"],
        steady_state=steady,
        analysis=analysis,
        run=run,
        raw=raw,
        units=units,
        extra=own.extra,
        sections=sections,
        fit=fit,
        method=sweep["method"],
        continuation=continuation if sweep["direction"] == "continuation" else {},
        excitation=excitation,
        solver_settings=solver_tab,
    )
