"""Pure-JAX physics: the foam block here; the seat-occupant model in ``jaxseat.models.seat`` and
the seated human in ``jaxseat.models.human``."""

from ._foam_block import FoamBlock as FoamBlock
