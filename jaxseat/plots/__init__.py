"""Figures from result Datasets (PNG); plots read Datasets and their attrs and never build models."""

from ._common import MM as MM
from ._common import STICK_NAMES as STICK_NAMES
from ._common import bad_points as bad_points
from ._common import points_by_letter as points_by_letter
from ._common import pyplot as pyplot
from ._common import save_png as save_png
from ._continuation import plot_branch as plot_branch
from ._continuation import sweep_jumps as sweep_jumps
from ._fit import plot_fit as plot_fit
from ._fit import plot_sdof_fit as plot_sdof_fit
from ._foam_block import plot_compression as plot_compression
from ._foam_block import plot_cyclic as plot_cyclic
from ._foam_block import plot_natural_frequency as plot_natural_frequency
from ._foam_id import plot_foam_fit as plot_foam_fit
from ._human_seat import plot_human_on_seat as plot_human_on_seat
from ._modes import plot_modes as plot_modes
from ._response import plot_response_axes as plot_response_axes
from ._response import plot_response_panels as plot_response_panels
from ._result import plot_result as plot_result
from ._ride import plot_normalized_apparent_mass as plot_normalized_apparent_mass
from ._ride import plot_resonance_vs_level as plot_resonance_vs_level
from ._ride import plot_ride_record as plot_ride_record
from ._ride import plot_seat_design as plot_seat_design
from ._ride import plot_seat_vs_thickness as plot_seat_vs_thickness
from ._ride import plot_weightings as plot_weightings
from ._ride_result import plot_ride as plot_ride
from ._transient import plot_transient as plot_transient

__all__ = [
    "plot_branch",
    "sweep_jumps",
    "plot_sdof_fit",
    "plot_result",
    "plot_seat_design",
]
