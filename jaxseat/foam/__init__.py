"""The foam law: elastic polynomial, Prony memory terms, moduli and the cyclic compression test."""

from ._cycles import find_cycles as find_cycles
from ._cycles import turning_points as turning_points
from ._cyclic import CyclicTest as CyclicTest
from ._cyclic import cyclic_test as cyclic_test
from ._law import DEFAULT_STRAIN_MAX as DEFAULT_STRAIN_MAX
from ._law import TABLE1_A as TABLE1_A
from ._law import TABLE1_ALPHA as TABLE1_ALPHA
from ._law import TABLE1_K as TABLE1_K
from ._law import FoamParams as FoamParams
from ._law import check_monotone as check_monotone
from ._law import elastic_stress as elastic_stress
from ._law import energy_density as energy_density
from ._law import in_contact as in_contact
from ._law import max_supported_stress as max_supported_stress
from ._law import out_of_range as out_of_range
from ._law import prony_offset as prony_offset
from ._law import prony_rate as prony_rate
from ._law import storage_loss_modulus as storage_loss_modulus
from ._law import table1 as table1
from ._law import tangent_modulus as tangent_modulus
from ._law import total_stress as total_stress

__all__ = ["find_cycles"]
