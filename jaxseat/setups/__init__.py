"""One adapter per model: config schema, model construction, labels, fit addresses, own analyses.

The foam block, the foam law alone, the seat-occupant model and the seated human register
themselves here; add a model with ``register_setup`` (see the docs: extending jaxseat).
"""

from . import _foam, _foam_block, _human
from ._address import Address as Address
from ._base import Setup as Setup
from ._base import model_parameters as model_parameters
from ._base import point_values as point_values
from ._foam import foam_from_spec as foam_from_spec
from ._foam_block import build_foam_blocks as build_foam_blocks
from ._registry import get_setup as get_setup
from ._registry import load_config as load_config
from ._registry import register_setup as register_setup
from ._registry import setup_names as setup_names
from ._seat import SeatSetup as SeatSetup
from ._seat_analyses import equilibria as equilibria
from ._seat_config import seat_model as seat_model
from ._tables import schema_tables as schema_tables

register_setup(_foam_block.FoamBlockSetup)
register_setup(_foam.FoamSetup)
register_setup(SeatSetup)
register_setup(_human.HumanSetup)
