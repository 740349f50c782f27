"""motorlink.model: four-bar kinematics, the 24-DOF motor–linkage system (Eq. 17-20),
electromechanical coupling (Eq. 21-33), modes over the crank cycle and the modal
equations (Eq. 34-36), calibration to measured frequencies.

Hands :class:`ModalSystem` to :mod:`motorlink.perturbation` and the Eq. (34) CasADi
Function to :mod:`motorlink.numeric`.
"""
from .assembly import PARAMETER_NAMES, Assembly, SectionProperties, build_assembly, link_properties
from .calibration import CALIBRATION_PARAMETERS, CalibrationResult, calibrate
from .coupling import FourierForce, RotorCoupling, fourier_series, kinematic_coefficients
from .dofs import DofMap, build_dofmap
from .kinematics import FourBar, FourBarState
from .modal import ModalSystem, ModeSweep, damping_matrix, generalized_modes
from .system import MotorLinkageSystem, build_system

__all__ = [
    "FourBar",
    "FourBarState",
    "DofMap",
    "build_dofmap",
    "SectionProperties",
    "PARAMETER_NAMES",
    "Assembly",
    "build_assembly",
    "link_properties",
    "RotorCoupling",
    "FourierForce",
    "fourier_series",
    "kinematic_coefficients",
    "generalized_modes",
    "damping_matrix",
    "ModeSweep",
    "ModalSystem",
    "MotorLinkageSystem",
    "build_system",
    "calibrate",
    "CalibrationResult",
    "CALIBRATION_PARAMETERS",
]
