"""The setup interface: one adapter per model between configs, the engine and the Datasets.

A setup says what its model's config looks like (sections and keys), which analyses it offers,
how to build a batch of engine models from per-point parameter values, how its outputs are
labeled in the results and which of its fields a fit may vary. The model-agnostic analyses
(``jaxseat.analyses``) do the rest; analyses that only make sense for one model (statics,
modes, a transient) are methods of its setup. Register a new one with
``jaxseat.setups.register_setup``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import equinox as eqx
import numpy as np
import xarray as xr

from ..engine import SteadyStateModel
from ..io import ConfigError, ModelSection, RunSpec, grid_points, section, variable
from ._address import Address


class Setup(eqx.Module):
    """Adapter of one model (subclass it; instances hold no state).

    Class variables (the first four must be set by every subclass):
        model: the config name (``model = "..."``).
        analyses: the analysis kinds it offers; the first is the default. ``"frequency_response"``
            is run by ``jaxseat.analyses``, every other kind by ``analyse``.
        sections: its own config sections: name -> schema (key -> ``Key`` or
            ``Group``). A section of another model is refused.
        model_class: the engine model (a ``SteadyStateModel`` subclass), or
            None for a setup without dynamics; its ``output_names``/``output_units`` label results.
        analysis_sections: config sections of its own analyses (name -> schema of Keys); the one
            named like the chosen analysis goes into the resolved config.
        steady_defaults: ``[steady_state]`` defaults that differ for this model.
        condition_keys: model parameters that fit data may vary per row (a data column each).
        fold_output: the output whose harmonic-1 amplitude is reported at continuation folds
            (default: the first).
        output_description: (amplitude, mean) wording of the default frequency-response layout.
    """

    model: eqx.AbstractClassVar[str]
    analyses: eqx.AbstractClassVar[tuple[str, ...]]
    sections: eqx.AbstractClassVar[dict[str, dict]]
    model_class: eqx.AbstractClassVar[type[SteadyStateModel] | None]
    analysis_sections: ClassVar[dict[str, dict]] = {}
    steady_defaults: ClassVar[dict[str, Any]] = {}
    condition_keys: ClassVar[tuple[str, ...]] = ()
    fold_output: ClassVar[str | None] = None
    output_description: ClassVar[tuple[str, str]] = ("each output", "each output")

    # --- configuration ---------------------------------------------------------------------------
    def parse(self, cfg: dict) -> ModelSection:
        """The model's parameters from its sections of ``cfg`` (validated, defaults filled in).

        The default reads flat sections of ``Key`` entries; each key is a model
        parameter (``grid_float``/``grid_bool`` keys may list values: grid dimensions).
        """
        params: dict[str, Any] = {}
        units: dict[str, str] = {}
        raw: dict[str, Any] = {}
        for name, schema in self.sections.items():
            vals = section(cfg, name, schema)
            raw[name] = vals
            params.update(vals)
            units.update({k: schema[k].unit for k in vals})
        return ModelSection(params, units, {}, raw)

    def raw_config(self, raw: dict, analysis: str) -> dict:
        """The resolved config of a run of ``analysis`` (default: ``raw`` as assembled)."""
        return raw

    def set_parameter(self, cfg: dict, name: str, value) -> None:
        """Write the model parameter ``name`` into a resolved config (e.g. a fit condition)."""
        for sec, schema in self.sections.items():
            if name in schema:
                cfg[sec][name] = value
                return
        raise KeyError(f"{self.model}: no config key for parameter '{name}'")

    # --- models -----------------------------------------------------------------------------------
    def build(self, spec: RunSpec, values: dict[str, np.ndarray]) -> SteadyStateModel:
        """A batch of engine models (leading axis = point) from per-point parameter values.

        ``values`` maps every model parameter of ``spec.params`` (not ``accel_g``) to an array
        with one value per point. Raise ``ConfigError`` naming the key where a
        point has no valid model (e.g. no static equilibrium).
        """
        raise ConfigError(
            f"model = {self.model!r} has no dynamic model; choose analysis.kind in {self.analyses}"
        )

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        """Run one of the setup's own analyses (``spec.analysis``, not ``frequency_response``)."""
        raise ConfigError(f"analysis.kind = {spec.analysis!r} is not implemented for model = {self.model!r}")

    # --- results ----------------------------------------------------------------------------------
    @property
    def output_names(self) -> tuple[str, ...]:
        return () if self.model_class is None else tuple(self.model_class.output_names)

    @property
    def output_units(self) -> tuple[str, ...]:
        return () if self.model_class is None else tuple(self.model_class.output_units)

    def result_attrs(self, spec: RunSpec) -> dict[str, Any]:
        """Extra attributes of every result Dataset of a run (default none), e.g. values the
        model derives from its config."""
        return {}

    def figure(self, ds: xr.Dataset, path, title: str):
        """The model's own figure of a result (a ``pathlib.Path``), or None for the generic one
        ``jaxseat.plots.plot_result`` draws. The seat draws its equilibrium posture here."""
        return None

    def outputs_for(self, spec: RunSpec) -> tuple[tuple[str, ...], tuple[str, ...]]:
        """(names, units) of the outputs of the run's models (default: the model class's; a
        model whose outputs depend on its config overrides this)."""
        return self.output_names, self.output_units

    def response_variables(self, spec: RunSpec, grid: dict, coeffs: np.ndarray, accels: np.ndarray, models):
        """Frequency-response variables from the harmonic coefficients: (leading variables,
        trailing variables, extra coordinates).

        ``coeffs``: complex (*grid, direction, freq_hz, output, harmonic0) with harmonic 0 the
        mean; ``accels``: peak base acceleration (m/s²) per grid point; ``models``: the batched
        models (flat grid axis). The default gives ``amplitude``/``phase`` (*, [output,] harmonic)
        and ``mean_offset`` (*, [output]); the ``output`` dimension only with several outputs.
        """
        d3 = (*grid, "direction", "freq_hz")
        amp_doc, mean_doc = self.output_description
        one = len(self.output_names) == 1
        c = coeffs[..., 0, :] if one else coeffs
        dh = (*d3, "harmonic") if one else (*d3, "output", "harmonic")
        units = ", ".join(self.output_units)
        head = {
            "amplitude": variable(
                dh, np.abs(c[..., 1:]), units, f"peak amplitude of harmonic h of {amp_doc}"
            ),
            "phase": variable(
                dh,
                np.angle(c[..., 1:]),
                "rad",
                "phase of harmonic h: x(t) ~ sum_h A_h cos(h w t + phase_h), t=0 at z'' upward zero crossing",
            ),
            "mean_offset": variable(dh[:-1], c[..., 0].real, units, f"mean of {mean_doc}"),
        }
        coords = {} if one else self.output_coords()
        return head, {}, coords

    def ride_signals(self) -> tuple[tuple[str, str, bool | str], ...]:
        """The ride's acceleration signals: (name, model output, relative to the base): the third
        entry is True (or "z") for an output measured relative to the base vertically, "x"
        relative to it fore-aft (the floor's fore-aft acceleration is added), False for neither.

        The first must be ``seat_accel_z`` (under the ischial region; SEAT uses it). The default
        takes the model's first output in m, relative to the base; override it to add, e.g.,
        ``backrest_accel_x`` or ``neck_accel_z`` (an ``_x`` name is weighted Wd, ``_z`` Wk).
        """
        for name, unit in zip(self.output_names, self.output_units, strict=True):
            if unit == "m":
                return (("seat_accel_z", name, True),)
        raise ConfigError(f"model = {self.model!r} has no output in m for analysis.kind = 'ride'")

    def output_coords(self) -> dict[str, xr.Variable]:
        """``output`` and ``output_units`` coordinates."""
        return {
            "output": xr.Variable("output", list(self.output_names)),
            "output_units": xr.Variable("output", list(self.output_units)),
        }

    def diagnostic_variables(
        self, spec: RunSpec, dims: tuple[str, ...], diag: np.ndarray, analysis: str
    ) -> dict:
        """Dataset variables of the model's diagnostics (``diag``: (*dims, diagnostic)) in a
        frequency response or a branch (``analysis`` = "frequency_response" | "continuation")."""
        cls = self.model_class
        return {
            name: variable(dims, diag[..., i], unit, doc)
            for i, (name, unit, doc) in enumerate(
                zip(cls.diagnostic_names, cls.diagnostic_units, cls.diagnostic_descriptions, strict=True)
            )
        }

    def data_columns(self, outputs: tuple[str, ...] | None) -> dict[str, tuple[str, str]]:
        """Output -> (amplitude variable, phase variable) of a frequency-response Dataset of this
        model, for reading it as fit data (an ``output`` dimension is selected by label)."""
        names = self.output_names
        picks = outputs or names
        bad = [o for o in picks if o not in names]
        if bad:
            raise ConfigError(f"fit data: outputs {bad} are not outputs of {self.model}; use {names}")
        return {o: ("amplitude", "phase") for o in picks}

    # --- identification ---------------------------------------------------------------------------
    def addresses(self, n_k: int, n_prony: int) -> dict[str, Address]:
        """Every fit address of the model (``n_k`` elastic and ``n_prony`` Prony foam terms)."""
        return {}


def point_values(spec: RunSpec, names) -> tuple[dict[str, list], dict[str, np.ndarray]]:
    """The grid restricted to ``names`` (in grid order) and per-point float values of every name
    (grid points in C order: the last grid dimension varies fastest)."""
    grid = {k: v for k, v in spec.grid.items() if k in names}
    flat = grid_points(grid)
    n = len(next(iter(flat.values()))) if flat else 1
    vals = {k: flat[k] if k in flat else np.full(n, spec.params[k]) for k in names}
    return grid, {k: np.asarray(v, dtype=float) for k, v in vals.items()}


def model_parameters(spec: RunSpec) -> tuple[str, ...]:
    """The model's parameter names of a run (every parameter but the excitation level)."""
    return tuple(k for k in spec.params if k != "accel_g")
