"""Parameter identification: FRF fits, the two-stage foam fit, seat calibration."""

from ._address import Address as Address
from ._address import addresses as addresses
from ._address import apply as apply
from ._address import resolve as resolve
from ._biodynamic_fit import fit as fit
from ._biodynamic_fit import fit_metrics as fit_metrics
from ._driver import OptimizerSettings as OptimizerSettings
from ._driver import Optimum as Optimum
from ._driver import drive as drive
from ._fit import FitResult as FitResult
from ._fit import build_problem as build_problem
from ._fit import simulate as simulate
from ._foam_id import FoamFit as FoamFit
from ._foam_id import two_stage_fit as two_stage_fit
from ._foam_joint import joint_refine as joint_refine
from ._foam_joint import prony_states_diffrax as prony_states_diffrax
from ._foam_record import find_cycles as find_cycles
from ._foam_record import monotone_limit as monotone_limit
from ._foam_record import prony_states as prony_states
from ._foam_record import stress_prediction as stress_prediction
from ._frf import predict as predict
from ._optimize import minimize as minimize
from ._optimize import residual_kernel as residual_kernel
from ._transforms import Bounded as Bounded
from ._transforms import latin_hypercube as latin_hypercube
from ._transforms import physical as physical
from ._transforms import unconstrained as unconstrained

__all__ = [
    "OptimizerSettings",
    "drive",
    "build_problem",
    "two_stage_fit",
    "prony_states",
    "stress_prediction",
    "minimize",
    "Bounded",
    "physical",
    "unconstrained",
]
