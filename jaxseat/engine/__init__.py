"""Numerics that know no model: steady states, shooting, continuation, sweeps, sharding."""

from ._buckets import BUCKETS as BUCKETS
from ._buckets import grid_order as grid_order
from ._buckets import inverse as inverse
from ._compile_cache import enable_compile_cache as enable_compile_cache
from ._continuation import Branch as Branch
from ._continuation import ContinuationSettings as ContinuationSettings
from ._continuation import branch_events as branch_events
from ._continuation import period_map as period_map
from ._dense import lu_factor as lu_factor
from ._dense import lu_solve as lu_solve
from ._dense import solve_bordered as solve_bordered
from ._dense import solve_small as solve_small
from ._dense import solve_spd as solve_spd
from ._hb_form import BalanceForm as BalanceForm
from ._hb_form import balance_problem as balance_problem
from ._hb_solver import HarmonicBalance as HarmonicBalance
from ._hb_solver import harmonic_balance as harmonic_balance
from ._iterate import IterationState as IterationState
from ._iterate import iterate as iterate
from ._model import G as G
from ._model import Harmonic as Harmonic
from ._model import SteadyStateModel as SteadyStateModel
from ._model import check_field as check_field
from ._model import field_jacobian as field_jacobian
from ._progress import NullProgress as NullProgress
from ._progress import Progress as Progress
from ._progress import TqdmProgress as TqdmProgress
from ._results import RIDE_STATUSES as RIDE_STATUSES
from ._results import STEADY_STATE_STATUSES as STEADY_STATE_STATUSES
from ._results import Status as Status
from ._results import flag_meanings as flag_meanings
from ._shard import grid_sharding as grid_sharding
from ._shard import shard_leading as shard_leading
from ._shooting import shooting as shooting
from ._signal import SampledSignal as SampledSignal
from ._solution import Solution as Solution
from ._solvers import DIRECTIONS as DIRECTIONS
from ._solvers import Shooting as Shooting
from ._solvers import SteadyStateSolver as SteadyStateSolver
from ._solvers import Transient as Transient
from ._solvers import direction_labels as direction_labels
from ._steady_state import SteadyStateSettings as SteadyStateSettings
from ._steady_state import harmonic_coefficients as harmonic_coefficients
from ._steady_state import integrate as integrate
from ._sweep import SOLVERS as SOLVERS
from ._sweep import continuation as continuation
from ._sweep import steady_state as steady_state
from ._sweep import sweep as sweep
from ._sweep import sweep_grid as sweep_grid

__all__ = [
    "grid_order",
    "Progress",
    "grid_sharding",
    "SampledSignal",
    "SOLVERS",
]
