"""The seed paper's experiments: figures, tables and reports (a leaf; only the CLI imports it)."""

from ._calibration_config import calibrated_config_toml as calibrated_config_toml
from ._calibration_prose import discussion as discussion
from ._calibration_report import calibrate_seat_report as calibrate_seat_report
from ._calibration_setup import PAPER_TARGETS as PAPER_TARGETS
from ._fits import sdof_experiment as sdof_experiment
from ._foam_block import reproduce_foam_block as reproduce_foam_block
from ._human_seat import reproduce_human_seat as reproduce_human_seat
from ._paper import reproduce as reproduce
from ._posture import posture_study as posture_study
from ._seat_design import seat_design as seat_design
