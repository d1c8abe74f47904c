"""Figures from result Datasets (PNG); plots read Datasets and their attrs and never build models."""

from ._calibration import plot_calibration as plot_calibration
from ._common import bad_points as bad_points
from ._continuation import branch_axes as branch_axes
from ._continuation import plot_branch as plot_branch
from ._continuation import sweep_jumps as sweep_jumps
from ._fit import plot_fit as plot_fit
from ._fit import plot_sdof_fit as plot_sdof_fit
from ._foam_block import plot_compression as plot_compression
from ._foam_block import plot_cyclic as plot_cyclic
from ._foam_block import plot_natural_frequency as plot_natural_frequency
from ._foam_id import plot_foam_fit as plot_foam_fit
from ._modes import plot_modes as plot_modes
from ._posture import plot_posture_study as plot_posture_study
from ._response import plot_response_axes as plot_response_axes
from ._response import plot_response_panels as plot_response_panels
from ._result import plot_result as plot_result
from ._ride import plot_ride as plot_ride
from ._seat import modes_table as modes_table
from ._seat import plot_fig10 as plot_fig10
from ._seat import plot_fig11 as plot_fig11
from ._seat import plot_fig12 as plot_fig12
from ._seat_geometry import element_points as element_points
from ._seat_geometry import plot_posture as plot_posture
from ._seat_geometry import seat_geometry as seat_geometry
from ._transient import plot_transient as plot_transient
