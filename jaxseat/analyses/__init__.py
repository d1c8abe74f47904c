"""Model-agnostic analyses behind run(): frequency response and continuation over any setup."""

from ..setups import build_foam_blocks as build_foam_blocks
from ..setups import foam_from_spec as foam_from_spec
from ._chunks import ChunkKernel as ChunkKernel
from ._chunks import run_chunks as run_chunks
from ._continuation import branch_dataset as branch_dataset
from ._frequency_response import frequency_response as frequency_response
from ._frequency_response import grid_models as grid_models
from ._peaks import find_peaks as find_peaks
from ._peaks import global_peak as global_peak
from ._peaks import peak_frequency as peak_frequency
from ._ride import ride as ride
from ._ride import ride_metrics as ride_metrics
from ._ride_biodynamics import normalized_apparent_mass as normalized_apparent_mass
from ._ride_biodynamics import resonance_vs_level as resonance_vs_level
from ._ride_linear import apparent_mass as apparent_mass
from ._ride_linear import feedthrough as feedthrough
from ._ride_linear import linear_response as linear_response
from ._ride_linear import linear_seat_value as linear_seat_value
from ._ride_linear import linearization as linearization
from ._ride_linear import transmissibility as transmissibility
from ._ride_signals import floor_signals as floor_signals
from ._run import run as run
from ._settings import continuation_settings as continuation_settings
from ._settings import harmonic_balance_settings as harmonic_balance_settings
from ._settings import steady_settings as steady_settings
