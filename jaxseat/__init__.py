"""jaxseat: seat-occupant whole-body vibration with a nonlinear viscoelastic foam model, in JAX.

Importing jaxseat does not change JAX's global configuration. Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for results you intend to trust; the CLI does.
"""

from ._cyclic import CyclicTest as CyclicTest, cyclic_test as cyclic_test
from ._foam import (
    FoamParams as FoamParams,
    elastic_stress as elastic_stress,
    energy_density as energy_density,
    in_contact as in_contact,
    out_of_range as out_of_range,
    prony_rate as prony_rate,
    storage_loss_modulus as storage_loss_modulus,
    table1 as table1,
    tangent_modulus as tangent_modulus,
    total_stress as total_stress,
)
from .engine._model import G as G, Harmonic as Harmonic, SteadyStateModel as SteadyStateModel
from .engine._steady_state import (
    STATUS_MAX_STEPS as STATUS_MAX_STEPS,
    STATUS_MEANINGS as STATUS_MEANINGS,
    STATUS_NONFINITE as STATUS_NONFINITE,
    STATUS_OK as STATUS_OK,
    STATUS_SOLVER_FAILED as STATUS_SOLVER_FAILED,
    SteadyState as SteadyState,
    SteadyStateSettings as SteadyStateSettings,
    harmonic_coefficients as harmonic_coefficients,
    integrate as integrate,
    steady_state as steady_state,
)
from .engine._sweep import DIRECTIONS as DIRECTIONS, sweep as sweep, sweep_grid as sweep_grid
from .models._foam_block import FoamBlock as FoamBlock

__version__ = "0.1.0"

from ._api import run as run  # noqa: E402
from .io._config import ConfigError as ConfigError, load_config as load_config  # noqa: E402
