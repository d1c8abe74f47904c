"""The seed paper's figures and tables (a leaf; only the CLI imports it). The identification
experiments, the posture study and the seat design are scripts in ``experiments/``."""

from ._foam_block import reproduce_foam_block as reproduce_foam_block
from ._human_seat import reproduce_human_seat as reproduce_human_seat
from ._paper import reproduce as reproduce

__all__ = ["reproduce"]
