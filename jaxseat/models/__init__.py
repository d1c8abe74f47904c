"""Pure-JAX physics: the foam block and the seat-occupant model."""

from ._foam_block import FoamBlock as FoamBlock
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
from .seat import linear_response as linear_response
from .seat import seat_equilibrium as seat_equilibrium
from .seat import settle as settle
