"""Model-agnostic analyses behind run(): frequency response and continuation over any setup."""

from ._frequency_response import frequency_response as frequency_response
from ._frequency_response import grid_models as grid_models
from ._peaks import find_peaks as find_peaks
from ._peaks import global_peak as global_peak
from ._peaks import peak_frequency as peak_frequency
from ._ride import MAX_LISTED as MAX_LISTED
from ._ride import left_text as left_text
from ._ride import out_of_range_rides as out_of_range_rides
from ._ride import ride as ride
from ._ride import value_text as value_text
from ._ride_biodynamics import normalized_apparent_mass as normalized_apparent_mass
from ._ride_biodynamics import resonance_vs_level as resonance_vs_level
from ._ride_linear import apparent_mass as apparent_mass
from ._ride_linear import linear_ride_response as linear_ride_response
from ._ride_linear import linear_seat_value as linear_seat_value
from ._ride_linear import linearization as linearization
from ._ride_linear import transmissibility as transmissibility
from ._ride_signals import floor_signals as floor_signals
from ._run import run as run
from ._seated_body import HumanOnSeat as HumanOnSeat
from ._seated_body import SeatLoad as SeatLoad
from ._seated_body import human_on_seat as human_on_seat
from ._seated_body import on_seat as on_seat
from ._seated_body import seat_load as seat_load
from ._settings import steady_settings as steady_settings
from ._settings import steady_solver as steady_solver

__all__ = [
    "find_peaks",
    "peak_frequency",
    "normalized_apparent_mass",
    "resonance_vs_level",
    "apparent_mass",
    "linear_seat_value",
    "linearization",
    "transmissibility",
    "human_on_seat",
    "seat_load",
]
