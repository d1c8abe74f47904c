"""One adapter per model: config schema, model construction, labels, fit addresses, own analyses.

Each setup registers itself from its module (the foam law and the seated human here, the foam
block and the seat in their families); add a model with ``register_setup`` (see the docs:
extending jaxseat).
"""

from ._address import Address as Address
from ._address import config_setter as config_setter
from ._address import element as element
from ._address import leaf as leaf
from ._base import Setup as Setup
from ._base import model_parameters as model_parameters
from ._base import point_values as point_values
from ._foam import CYCLIC_KEYS as CYCLIC_KEYS
from ._foam import FoamModelSetup as FoamModelSetup
from ._foam import cyclic_dataset as cyclic_dataset
from ._foam import cyclic_raw as cyclic_raw
from ._foam import foam_from_spec as foam_from_spec
from ._human import SEATED_PERSON_KEYS as SEATED_PERSON_KEYS
from ._registry import get_setup as get_setup
from ._registry import load_config as load_config
from ._registry import register_setup as register_setup
from ._registry import setup_names as setup_names
from ._tables import schema_tables as schema_tables

__all__ = ["Address", "Setup", "register_setup"]
