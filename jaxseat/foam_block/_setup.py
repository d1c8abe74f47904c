"""``model = "foam_block"``: a rigid block on a foam cube (config, models, statics, addresses)."""

from __future__ import annotations

from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np
import xarray as xr

from ..engine import G
from ..foam import FoamParams, max_supported_stress
from ..io import ConfigError, Key, RunSpec, coords_for, nonneg, positive, unflatten, variable
from ..setups import (
    CYCLIC_KEYS,
    Address,
    FoamModelSetup,
    config_setter,
    cyclic_dataset,
    cyclic_raw,
    foam_from_spec,
    leaf,
    point_values,
    register_setup,
)
from ._model import FoamBlock

FOAM_BLOCK_KEYS = {
    "mass": Key("grid_float", 2.5, "kg", positive, "> 0", "block mass"),
    "damping": Key(
        "grid_float",
        10.0,
        "N s/m",
        nonneg,
        ">= 0",
        "linear damper (jaxseat reproduce uses 15, the paper's curves)",
    ),
    "viscoelastic": Key("grid_bool", False, "1", doc="keep the Prony terms (false: elastic + damper)"),
    "area": Key("grid_float", 0.0762**2, "m^2", positive, "> 0", "loaded foam area"),
    "height": Key("grid_float", 0.0762, "m", positive, "> 0", "free foam height"),
}
# Model fields of the foam block that a config may turn into grid dimensions.
FOAM_BLOCK_FIELDS = tuple(FOAM_BLOCK_KEYS)


def build_foam_blocks(values: dict[str, np.ndarray], foam: FoamParams) -> FoamBlock:
    """A batched FoamBlock (leading axis = grid point) from flat per-point field values."""
    fields = {k: jnp.asarray(values[k]) for k in FOAM_BLOCK_FIELDS}
    return jax.vmap(lambda kw: FoamBlock(foam=foam, **kw))(fields)


_equilibrium_strains = jax.jit(jax.vmap(FoamBlock.equilibrium_strain))
_natural_elastic = jax.jit(jax.vmap(FoamBlock.natural_frequency_elastic))
_state_matrices = jax.jit(jax.vmap(FoamBlock.state_matrix))


def check_equilibria(models: FoamBlock, values: dict[str, np.ndarray], foam: FoamParams) -> np.ndarray:
    """Static compression per block; a ConfigError names the first block the foam cannot carry."""
    strain = np.asarray(_equilibrium_strains(models))
    bad = np.flatnonzero(~np.isfinite(strain))
    if bad.size:
        i = bad[0]
        cap = float(max_supported_stress(foam)) * values["area"][i]
        raise ConfigError(
            f"config key 'foam_block.mass' = {values['mass'][i]:g} kg: m*g = {values['mass'][i] * G:.4g} N "
            f"exceeds the {cap:.4g} N the foam carries at foam.strain_max = {float(foam.strain_max):g} "
            f"(area {values['area'][i]:.4g} m^2). Lower the mass or raise foam_block.area."
        )
    return strain


def _natural_variables(models: FoamBlock, grid: dict, g: tuple) -> dict:
    f_el = np.asarray(_natural_elastic(models))
    mats = np.asarray(_state_matrices(models))
    lam = np.linalg.eigvals(mats)
    osc = np.where(lam.imag > 1e-9, lam, np.nan)
    pick = np.nanargmax(np.where(np.isnan(osc.imag), -np.inf, osc.imag), axis=-1)
    lam1 = osc[np.arange(len(pick)), pick]
    f_dyn = np.abs(lam1) / (2 * np.pi)
    return {
        "natural_frequency": variable(
            (*g, "form"),
            unflatten(np.stack([f_el, f_dyn], -1), grid),
            "Hz",
            "linearized natural frequency: elastic-only sqrt(k/m)/2pi, or |lambda|/2pi of the state matrix",
        ),
        "damped_frequency": variable(g, unflatten(lam1.imag / (2 * np.pi), grid), "Hz", "Im(lambda)/2pi"),
        "damping_ratio": variable(g, unflatten(-lam1.real / np.abs(lam1), grid), "1", "-Re(lambda)/|lambda|"),
    }


class FoamBlockSetup(FoamModelSetup):
    """The foam block (``FoamBlock``): frequency response, static
    equilibrium, linearized natural frequency and the cyclic test of its foam."""

    model: ClassVar[str] = "foam_block"
    analyses: ClassVar[tuple[str, ...]] = (
        "frequency_response",
        "equilibrium",
        "natural_frequency",
        "cyclic_test",
        "ride",
    )
    sections: ClassVar[dict[str, dict]] = {"foam_block": FOAM_BLOCK_KEYS}
    model_class: ClassVar[type] = FoamBlock
    analysis_sections: ClassVar[dict[str, dict]] = {"cyclic_test": CYCLIC_KEYS}
    condition_keys: ClassVar[tuple[str, ...]] = ("mass",)
    output_description: ClassVar[tuple[str, str]] = (
        "the block displacement relative to equilibrium",
        "the relative displacement",
    )

    def raw_config(self, raw: dict, analysis: str) -> dict:
        return cyclic_raw(raw) if analysis == "cyclic_test" else raw

    def build(self, spec: RunSpec, values: dict[str, np.ndarray]) -> FoamBlock:
        foam = foam_from_spec(spec)
        values = {k: np.asarray(values[k], dtype=float) for k in FOAM_BLOCK_FIELDS}
        models = build_foam_blocks(values, foam)
        check_equilibria(models, values, foam)
        return models

    def analyse(self, spec: RunSpec) -> xr.Dataset:
        if spec.analysis == "cyclic_test":
            return cyclic_dataset(spec)
        return self._statics(spec, natural=spec.analysis == "natural_frequency")

    def _statics(self, spec: RunSpec, natural: bool) -> xr.Dataset:
        foam = foam_from_spec(spec)
        grid, values = point_values(spec, FOAM_BLOCK_FIELDS)
        models = build_foam_blocks(values, foam)
        strain = check_equilibria(models, values, foam)
        g = tuple(grid)
        height = values["height"] * (1 - strain)
        data = {
            "compression": variable(
                g,
                unflatten(strain, grid),
                "1",
                "static compression strain eps0, a fraction of the free height (x 100 for %)",
            ),
            "equilibrium_height": variable(
                g, unflatten(height, grid), "m", "foam height at static equilibrium"
            ),
            "static_force": variable(g, unflatten(values["mass"] * G, grid), "N", "block weight m*g"),
        }
        coords = coords_for(grid, spec.units)
        if natural:
            data.update(_natural_variables(models, grid, g))
            coords["form"] = xr.Variable("form", ["elastic", "dynamic"])
        return xr.Dataset(data, coords=coords)

    def own_addresses(self) -> dict[str, Address]:
        out = {}
        for name, unit in (("damping", "N s/m"), ("mass", "kg"), ("area", "m^2"), ("height", "m")):
            sm, gm = leaf(lambda m, name=name: getattr(m, name))
            out[f"foam_block.{name}"] = Address(
                f"foam_block.{name}", unit, sm, gm, config_setter("foam_block", name)
            )
        return out


register_setup(FoamBlockSetup)
