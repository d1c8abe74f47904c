"""Physics shared by the model families: the base of models resting on foam elements
(``FoamContactModel``) and the seated human (``jaxseat.models.human``), which sits on any seat model."""

from ._foam_contact import FoamContactModel as FoamContactModel

__all__ = ["FoamContactModel"]
