"""The foam block family: a rigid mass on a foam block under vertical base excitation (the paper's
first test case) and its config setup (``model = "foam_block"``)."""

from ._model import FoamBlock as FoamBlock
from ._setup import build_foam_blocks as build_foam_blocks

__all__ = ["build_foam_blocks"]
