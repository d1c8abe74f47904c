"""Ride comfort: ISO 2631-1 frequency weightings and metrics, ISO 10326-1 SEAT, and excitation synthesis.

Pure JAX (jit, vmap, grad); signals are arrays with time on the last axis and every function broadcasts
over leading axes. String arguments (weighting, metric, mode, class names) and record sizes (``fs``,
``duration``, ``tau``) are static. This is a base layer: it imports nothing else from jaxseat.
"""

from ._metrics import MULTIPLYING_FACTORS as MULTIPLYING_FACTORS
from ._metrics import MultiplyingFactor as MultiplyingFactor
from ._metrics import crest_factor as crest_factor
from ._metrics import msdv as msdv
from ._metrics import mtvv as mtvv
from ._metrics import multiplying_factor as multiplying_factor
from ._metrics import rms as rms
from ._metrics import running_rms as running_rms
from ._metrics import seat_value as seat_value
from ._metrics import spectral_seat_value as spectral_seat_value
from ._metrics import total_value as total_value
from ._metrics import vdv as vdv
from ._road import DEFAULT_BAND as DEFAULT_BAND
from ._road import N0 as N0
from ._road import ROAD_CLASSES as ROAD_CLASSES
from ._road import QuarterCar as QuarterCar
from ._road import road_floor_acceleration as road_floor_acceleration
from ._road import road_floor_psd as road_floor_psd
from ._road import road_profile as road_profile
from ._road import road_psd as road_psd
from ._road import road_time_psd as road_time_psd
from ._spectra import INPUT_CLASSES as INPUT_CLASSES
from ._spectra import InputClass as InputClass
from ._spectra import input_spectrum as input_spectrum
from ._spectra import random_phase_signal as random_phase_signal
from ._spectra import synthesis_frequencies as synthesis_frequencies
from ._spectra import synthesize as synthesize
from ._weighting import WEIGHTINGS as WEIGHTINGS
from ._weighting import WeightingParams as WeightingParams
from ._weighting import frequency_gain as frequency_gain
from ._weighting import weighted as weighted
from ._weighting import weighting as weighting

__all__ = [
    "crest_factor",
    "msdv",
    "mtvv",
    "multiplying_factor",
    "rms",
    "running_rms",
    "seat_value",
    "spectral_seat_value",
    "total_value",
    "vdv",
    "DEFAULT_BAND",
    "ROAD_CLASSES",
    "QuarterCar",
    "road_floor_acceleration",
    "road_floor_psd",
    "road_profile",
    "road_psd",
    "road_time_psd",
    "INPUT_CLASSES",
    "input_spectrum",
    "synthesize",
    "WEIGHTINGS",
    "frequency_gain",
    "weighted",
    "weighting",
]
