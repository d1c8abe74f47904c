"""The planar seat-occupant model family: the model (geometry, bodies, foam elements, the optional head
on a torsional neck, the optional pivoting back, occupants of other sizes), its statics and modes,
its config setup (``model = "seat"``), its calibration against measured responses, and its figures."""

from ._anthropometry import MASS_RANGE as MASS_RANGE
from ._anthropometry import PRESETS as PRESETS
from ._anthropometry import STATURE_RANGE as STATURE_RANGE
from ._anthropometry import body_segments as body_segments
from ._bodies import Head as Head
from ._calibrate import CalibrationResult as CalibrationResult
from ._calibrate import calibrate_seat as calibrate_seat
from ._calibrate_linear import base_model_from_config as base_model_from_config
from ._calibrate_linear import linear_frf as linear_frf
from ._calibrate_linear import settle_equilibrium as settle_equilibrium
from ._calibrate_objective import ObjectiveSettings as ObjectiveSettings
from ._calibrate_objective import linear_pieces as linear_pieces
from ._calibrate_objective import objective_value_and_grad as objective_value_and_grad
from ._calibrate_objective import pieces_response as pieces_response
from ._calibrate_parameters import DEFAULT_NAMES as DEFAULT_NAMES
from ._calibrate_parameters import PARAMETERS as PARAMETERS
from ._calibrate_parameters import PeakTarget as PeakTarget
from ._calibrate_parameters import parameter_values as parameter_values
from ._calibrate_problem import StartResult as StartResult
from ._design import HIP_Z as HIP_Z
from ._design import default_seat as default_seat
from ._design import design_model as design_model
from ._design import thickness_response as thickness_response
from ._model import COORDINATE_UNITS as COORDINATE_UNITS
from ._model import COORDINATES as COORDINATES
from ._model import N_Q as N_Q
from ._model import POINTS as POINTS
from ._model import Equilibrium as Equilibrium
from ._model import Occupant as Occupant
from ._model import Seat as Seat
from ._model import SeatOccupant as SeatOccupant
from ._model import initial_posture as initial_posture
from ._model import output_names as output_names
from ._model import output_units as output_units
from ._model import reduced_eigen as reduced_eigen
from ._model import shin_angle_on_floor as shin_angle_on_floor
from ._params import BACK_PIVOT_PARAMETERS as BACK_PIVOT_PARAMETERS
from ._params import HEAD_PARAMETERS as HEAD_PARAMETERS
from ._params import back_pivot_from_params as back_pivot_from_params
from ._params import head_from_params as head_from_params
from ._plot_calibration import plot_calibration as plot_calibration
from ._plot_figures import modes_table as modes_table
from ._plot_figures import plot_fig10 as plot_fig10
from ._plot_figures import plot_fig11 as plot_fig11
from ._plot_figures import plot_fig12 as plot_fig12
from ._plot_geometry import element_points as element_points
from ._plot_geometry import plot_posture as plot_posture
from ._plot_posture import plot_posture_study as plot_posture_study
from ._settle import EquilibriumError as EquilibriumError
from ._settle import settle as settle
from ._setup import SeatSetup as SeatSetup
from ._setup_analyses import equilibria as equilibria
from ._setup_config import seat_model as seat_model
from ._statics import EquilibriumReport as EquilibriumReport
from ._statics import check_equilibrium as check_equilibrium
from ._statics import impulse_frequencies as impulse_frequencies
from ._statics import linear_modes as linear_modes
from ._statics import linear_response as linear_response
from ._statics import seat_equilibrium as seat_equilibrium
from ._statics import storage_natural_frequencies as storage_natural_frequencies
from ._statics import undamped_variant as undamped_variant
from ._support import FLOOR_SHAPE_DIVISOR as FLOOR_SHAPE_DIVISOR
from ._support import BackPivot as BackPivot

__all__ = [
    "HIP_Z",
    "default_seat",
    "design_model",
    "body_segments",
    "Head",
    "CalibrationResult",
    "calibrate_seat",
    "base_model_from_config",
    "linear_frf",
    "settle_equilibrium",
    "ObjectiveSettings",
    "DEFAULT_NAMES",
    "PARAMETERS",
    "PeakTarget",
    "initial_posture",
    "plot_calibration",
    "plot_posture_study",
    "linear_response",
    "storage_natural_frequencies",
    "BackPivot",
]
