"""What the setups of foam models share, and ``model = "foam"``: the foam law alone (cyclic test)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
import xarray as xr

from ..foam import FoamParams, check_monotone, cyclic_test
from ..io import ConfigError, Key, ModelSection, RunSpec, positive, variable
from ._address import Address, foam_addresses
from ._base import Setup
from ._registry import register_setup

CYCLIC_KEYS = {
    "strain_rate": Key("float", 0.0043, "1/s", positive, "> 0", "compression rate"),
    "strain_peak": Key("float", 0.667, "1", lambda x: 0 < x < 1, "in (0, 1)", "largest strain of a cycle"),
    "cycles": Key("int", 3, "", positive, ">= 1", "load-unload cycles"),
    "points_per_half": Key("int", 400, "", lambda n: n >= 2, ">= 2", "samples per loading or unloading"),
}


def foam_from_spec(spec: RunSpec) -> FoamParams:
    """The foam law of a run (refused with a ConfigError when not monotone up to strain_max)."""
    f = spec.foam
    foam = FoamParams(f["k"], f["a"], f["alpha"], f["strain_max"])
    try:
        check_monotone(foam)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    return foam


def cyclic_dataset(spec: RunSpec) -> xr.Dataset:
    """The ``[cyclic_test]`` of the run's foam law: strain, stress and Prony states over time."""
    foam = foam_from_spec(spec)
    c = spec.sections["cyclic_test"]
    test = cyclic_test(foam, c["strain_rate"], c["strain_peak"], c["cycles"], c["points_per_half"])
    t = ("time",)
    return xr.Dataset(
        {
            "strain": variable(t, test.strain, "1", "compressive strain"),
            "stress": variable(t, test.stress, "Pa", "total contact stress (clipped at 0: no tension)"),
            "elastic_stress": variable(t, test.elastic, "Pa", "elastic part sigma_e"),
            "prony_state": variable((*t, "prony_term"), test.prony, "Pa", "Prony states s_i"),
            "cycle": variable(t, np.asarray(test.cycle, dtype=np.int32), "1", "cycle index from 0"),
            "loading": variable(t, test.loading, "1", "true while compressing"),
        },
        coords={
            "time": xr.Variable("time", np.asarray(test.time), {"units": "s"}),
            "prony_term": xr.Variable("prony_term", np.arange(1, foam.n_prony + 1)),
        },
    )


def cyclic_raw(raw: dict) -> dict:
    """The resolved config of a cyclic test: the foam law and the test only."""
    keep = ("model", "foam", "analysis", "cyclic_test")
    return {k: raw[k] for k in keep}


class FoamModelSetup(Setup):
    """Base of setups whose model rests on foam elements: the foam law from ``[foam]``, its fit
    addresses, and the foam diagnostics (largest strain, lift-off, time beyond strain_max) laid
    out as the ``max_strain``, ``strain_out_of_range``, ``liftoff_fraction`` and
    ``out_of_range_fraction`` variables."""

    def addresses(self, n_k: int, n_prony: int) -> dict[str, Address]:
        return {**self.own_addresses(), **foam_addresses(n_k, n_prony)}

    def own_addresses(self) -> dict[str, Address]:
        """The model's own addresses (the foam law's are added by ``addresses``)."""
        return {}

    def diagnostic_variables(self, spec: RunSpec, dims, diag: np.ndarray, analysis: str) -> dict:
        strain_max = float(spec.foam["strain_max"])
        peak, lift, over = diag[..., 0], diag[..., 1], diag[..., 2]
        out = {}
        if analysis == "frequency_response":
            out["max_strain"] = variable(dims, peak, "1", "largest foam strain in steady state")
            out["strain_out_of_range"] = variable(
                dims,
                peak > strain_max,
                "1",
                f"foam strain exceeded strain_max = {strain_max:g} (C1 extension used)",
            )
        else:
            out["max_strain"] = variable(dims, peak, "1", "largest foam strain")
        out["liftoff_fraction"] = variable(
            dims,
            lift,
            "1",
            "fraction of the period with a foam element that is loaded at rest out of contact",
        )
        out["out_of_range_fraction"] = variable(
            dims, over, "1", f"fraction of the period with a foam strain beyond strain_max = {strain_max:g}"
        )
        return out


class FoamSetup(Setup):
    """``model = "foam"``: the foam law alone; its one analysis is the cyclic compression test."""

    model: ClassVar[str] = "foam"
    analyses: ClassVar[tuple[str, ...]] = ("cyclic_test",)
    sections: ClassVar[dict[str, dict]] = {}
    model_class: ClassVar[None] = None
    analysis_sections: ClassVar[dict[str, dict]] = {"cyclic_test": CYCLIC_KEYS}

    def parse(self, cfg: dict) -> ModelSection:
        return ModelSection({}, {}, {}, {})

    def raw_config(self, raw: dict, analysis: str) -> dict:
        return cyclic_raw(raw)

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        return cyclic_dataset(spec)


register_setup(FoamSetup)
