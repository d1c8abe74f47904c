"""A seated person for vertical whole-body vibration: a linear tree of masses on the seat (pelvis on
its soft tissue, viscera and upper body on the pelvis, head on the neck) and its fitted presets."""

from ._model import BODIES as BODIES
from ._model import JOINTS as JOINTS
from ._model import PRESET as PRESET
from ._model import REFERENCE_BODY_MASS as REFERENCE_BODY_MASS
from ._model import SeatedHuman as SeatedHuman
from ._model import scaled_human as scaled_human
from ._softening import SOFT_JOINTS as SOFT_JOINTS
from ._softening import SOFTENING_PRESET as SOFTENING_PRESET
from ._softening import quasi_static_force as quasi_static_force

__all__ = ["SeatedHuman", "SOFTENING_PRESET"]
