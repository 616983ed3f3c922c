"""One LeafSystem per block of the paper's Fig. 2 (and the cell's arm driver, for running over LCM)."""

from drake_vsadmit.systems.asmc import ASMC
from drake_vsadmit.systems.auxiliary_dynamics import AuxiliaryDynamics
from drake_vsadmit.systems.camera_feature_sensor import CameraFeatureSensor
from drake_vsadmit.systems.desired_trajectory import DesiredTrajectory
from drake_vsadmit.systems.force_sensor import ForceSensor
from drake_vsadmit.systems.friction_compensation import FrictionCompensation
from drake_vsadmit.systems.gravity_offset import GravityOffset
from drake_vsadmit.systems.ltasmc import LTASMC
from drake_vsadmit.systems.pvfc import PVFC
from drake_vsadmit.systems.torque_driver import TorqueDriver
from drake_vsadmit.systems.torque_saturation import TorqueSaturation
from drake_vsadmit.systems.vision_admittance_reference import VisionAdmittanceReference

__all__ = [
    "ASMC",
    "PVFC",
    "AuxiliaryDynamics",
    "CameraFeatureSensor",
    "DesiredTrajectory",
    "ForceSensor",
    "FrictionCompensation",
    "GravityOffset",
    "LTASMC",
    "TorqueDriver",
    "TorqueSaturation",
    "VisionAdmittanceReference",
]
