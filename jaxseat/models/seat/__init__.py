"""The planar seat-occupant model: geometry, equations of motion, statics and modes, with the
optional head on a torsional neck, the optional pivoting seat back and occupants of other sizes."""

from ._anthropometry import MASS_RANGE as MASS_RANGE
from ._anthropometry import PRESETS as PRESETS
from ._anthropometry import STATURE_RANGE as STATURE_RANGE
from ._anthropometry import body_segments as body_segments
from ._bodies import Head as Head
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
from ._settle import EquilibriumError as EquilibriumError
from ._settle import settle as settle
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
