"""jaxseat: seat-occupant whole-body vibration with a nonlinear viscoelastic foam model, in JAX.

Importing jaxseat does not change JAX's global configuration. Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for results you intend to trust; the CLI does.
"""

from importlib.metadata import version as _version

from .analyses import run as run
from .engine import DIRECTIONS as DIRECTIONS
from .engine import Branch as Branch
from .engine import ContinuationSettings as ContinuationSettings
from .engine import G as G
from .engine import Harmonic as Harmonic
from .engine import HarmonicBalance as HarmonicBalance
from .engine import Shooting as Shooting
from .engine import Solution as Solution
from .engine import Status as Status
from .engine import SteadyStateModel as SteadyStateModel
from .engine import SteadyStateSettings as SteadyStateSettings
from .engine import SteadyStateSolver as SteadyStateSolver
from .engine import Transient as Transient
from .engine import branch_events as branch_events
from .engine import continuation as continuation
from .engine import enable_compile_cache as enable_compile_cache
from .engine import harmonic_balance as harmonic_balance
from .engine import integrate as integrate
from .engine import shooting as shooting
from .engine import steady_state as steady_state
from .engine import sweep as sweep
from .engine import sweep_grid as sweep_grid
from .foam import CyclicTest as CyclicTest
from .foam import FoamParams as FoamParams
from .foam import cyclic_test as cyclic_test
from .foam import elastic_stress as elastic_stress
from .foam import energy_density as energy_density
from .foam import storage_loss_modulus as storage_loss_modulus
from .foam import table1 as table1
from .foam import tangent_modulus as tangent_modulus
from .foam import total_stress as total_stress
from .foam_block import FoamBlock as FoamBlock
from .identification import FitResult as FitResult
from .identification import fit as fit
from .identification import simulate as simulate
from .io import ConfigError as ConfigError
from .seat import COORDINATES as COORDINATES
from .seat import Equilibrium as Equilibrium
from .seat import EquilibriumError as EquilibriumError
from .seat import EquilibriumReport as EquilibriumReport
from .seat import Occupant as Occupant
from .seat import Seat as Seat
from .seat import SeatOccupant as SeatOccupant
from .seat import check_equilibrium as check_equilibrium
from .seat import impulse_frequencies as impulse_frequencies
from .seat import linear_modes as linear_modes
from .seat import seat_equilibrium as seat_equilibrium
from .seat import settle as settle
from .setups import load_config as load_config

__all__ = [
    "run",
    "Branch",
    "ContinuationSettings",
    "G",
    "Harmonic",
    "HarmonicBalance",
    "Shooting",
    "Status",
    "Solution",
    "SteadyStateModel",
    "SteadyStateSettings",
    "SteadyStateSolver",
    "Transient",
    "branch_events",
    "continuation",
    "enable_compile_cache",
    "harmonic_balance",
    "integrate",
    "shooting",
    "steady_state",
    "sweep",
    "sweep_grid",
    "FoamParams",
    "cyclic_test",
    "elastic_stress",
    "energy_density",
    "storage_loss_modulus",
    "table1",
    "tangent_modulus",
    "total_stress",
    "FoamBlock",
    "FitResult",
    "fit",
    "simulate",
    "ConfigError",
    "COORDINATES",
    "Equilibrium",
    "EquilibriumError",
    "EquilibriumReport",
    "Occupant",
    "Seat",
    "SeatOccupant",
    "check_equilibrium",
    "impulse_frequencies",
    "linear_modes",
    "seat_equilibrium",
    "settle",
    "load_config",
]


__version__ = _version("jaxseat")
