"""jaxseat: seat-occupant whole-body vibration with a nonlinear viscoelastic foam model, in JAX.

Importing jaxseat does not change JAX's global configuration. Enable float64 yourself
(``jax.config.update("jax_enable_x64", True)``) for results you intend to trust; the CLI does.
"""

from ._cyclic import CyclicTest as CyclicTest
from ._cyclic import cyclic_test as cyclic_test
from ._foam import FoamParams as FoamParams
from ._foam import elastic_stress as elastic_stress
from ._foam import energy_density as energy_density
from ._foam import in_contact as in_contact
from ._foam import out_of_range as out_of_range
from ._foam import prony_rate as prony_rate
from ._foam import storage_loss_modulus as storage_loss_modulus
from ._foam import table1 as table1
from ._foam import tangent_modulus as tangent_modulus
from ._foam import total_stress as total_stress
from .engine._continuation import Branch as Branch
from .engine._continuation import ContinuationSettings as ContinuationSettings
from .engine._continuation import branch_events as branch_events
from .engine._continuation import continuation as continuation
from .engine._continuation import period_map as period_map
from .engine._model import G as G
from .engine._model import Harmonic as Harmonic
from .engine._model import SteadyStateModel as SteadyStateModel
from .engine._shooting import PeriodicOrbit as PeriodicOrbit
from .engine._shooting import shooting as shooting
from .engine._steady_state import STATUS_MAX_STEPS as STATUS_MAX_STEPS
from .engine._steady_state import STATUS_MEANINGS as STATUS_MEANINGS
from .engine._steady_state import STATUS_NONFINITE as STATUS_NONFINITE
from .engine._steady_state import STATUS_OK as STATUS_OK
from .engine._steady_state import STATUS_SOLVER_FAILED as STATUS_SOLVER_FAILED
from .engine._steady_state import SteadyState as SteadyState
from .engine._steady_state import SteadyStateSettings as SteadyStateSettings
from .engine._steady_state import harmonic_coefficients as harmonic_coefficients
from .engine._steady_state import integrate as integrate
from .engine._steady_state import steady_state as steady_state
from .engine._sweep import DIRECTIONS as DIRECTIONS
from .engine._sweep import sweep as sweep
from .engine._sweep import sweep_grid as sweep_grid
from .models._foam_block import FoamBlock as FoamBlock
from .models._seat_occupant import COORDINATES as COORDINATES
from .models._seat_occupant import Equilibrium as Equilibrium
from .models._seat_occupant import Occupant as Occupant
from .models._seat_occupant import Seat as Seat
from .models._seat_occupant import SeatOccupant as SeatOccupant
from .models._seat_statics import EquilibriumError as EquilibriumError
from .models._seat_statics import EquilibriumReport as EquilibriumReport
from .models._seat_statics import check_equilibrium as check_equilibrium
from .models._seat_statics import impulse_frequencies as impulse_frequencies
from .models._seat_statics import linear_modes as linear_modes
from .models._seat_statics import seat_equilibrium as seat_equilibrium
from .models._seat_statics import settle as settle

__version__ = "0.1.0"

from ._api import run as run  # noqa: E402
from ._fit_api import FitResult as FitResult  # noqa: E402
from ._fit_api import fit as fit  # noqa: E402
from ._fit_api import simulate as simulate  # noqa: E402
from .io._config import ConfigError as ConfigError  # noqa: E402
from .io._config import load_config as load_config  # noqa: E402
