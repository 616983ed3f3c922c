"""Typed configuration of a simulation: dataclasses with the paper's values as defaults.

Where things go: a new field goes in its section's dataclass, with its unit in the name and the paper's value
as default, and its check goes in that dataclass's ``validate`` beside it, naming the field by its dotted path
(``camera.latency_s``) with the helpers of :mod:`~drake_vsadmit.config.checks`.  A new section is a dataclass
with its own ``validate`` in the module of what it holds (:mod:`~drake_vsadmit.config.cell`: the arm, camera,
surface, force sensor and faults; :mod:`~drake_vsadmit.config.reference`: the desired path and the
vision-admittance reference; :mod:`~drake_vsadmit.config.controller`: the controllers, the control loop and
the saturation; or a new module of its own), a field of :class:`~drake_vsadmit.config.case.Config` and one
call in :meth:`Config.validate` (which passes counts such as the arm's joints to the sections that need
them); export its class here.  Names chosen between (controllers, case names) are in
:mod:`~drake_vsadmit.config.names`; reading and writing YAML is :mod:`~drake_vsadmit.config.loader` and
:mod:`~drake_vsadmit.config.schema`.

Every case is a small YAML file that overrides some of these defaults; :func:`load_config` reads it with
``pydrake.common.yaml.yaml_load_typed`` and :meth:`Config.validate` refuses bad values early, naming the
field.  Units are in the field names (``_s``, ``_px``, ``_N``, ``_Nm``, ``_m``) or docstrings.
"""

from drake_vsadmit.config.case import FIXED_STEP_SCHEMES, Config, SimulationConfig
from drake_vsadmit.config.cell import (
    CAMERA_MODES,
    DEPTH_SOURCES,
    N_FEATURES,
    SURFACE_NORMAL_W,
    CameraConfig,
    FaultsConfig,
    ForceSensorConfig,
    RobotConfig,
    SurfaceConfig,
)
from drake_vsadmit.config.checks import ConfigError
from drake_vsadmit.config.controller import (
    ASMC_LAWS,
    FRICTION_COMPENSATIONS,
    PAPER_K0,
    PAPER_LAMBDA,
    PAPER_PHI,
    ASMCConfig,
    AuxiliaryDynamicsConfig,
    ControlConfig,
    LTASMCConfig,
    PVFCConfig,
    SaturationConfig,
)
from drake_vsadmit.config.lcm import LcmConfig
from drake_vsadmit.config.loader import (
    CASES_DIR,
    case_path,
    dump_config,
    load_config,
    parse_override,
    replace,
    resolve_config,
)
from drake_vsadmit.config.names import CASE_NAME_PATTERN, CONTROLLERS, ControllerChoice
from drake_vsadmit.config.reference import FEATURE_MAPPINGS, AdmittanceConfig, TrajectoryConfig

__all__ = [
    "SURFACE_NORMAL_W",
    "ASMC_LAWS",
    "CAMERA_MODES",
    "CASES_DIR",
    "CASE_NAME_PATTERN",
    "CONTROLLERS",
    "DEPTH_SOURCES",
    "FEATURE_MAPPINGS",
    "FIXED_STEP_SCHEMES",
    "FRICTION_COMPENSATIONS",
    "N_FEATURES",
    "PAPER_K0",
    "PAPER_LAMBDA",
    "PAPER_PHI",
    "ASMCConfig",
    "AdmittanceConfig",
    "AuxiliaryDynamicsConfig",
    "CameraConfig",
    "Config",
    "ConfigError",
    "ControlConfig",
    "ControllerChoice",
    "FaultsConfig",
    "ForceSensorConfig",
    "LTASMCConfig",
    "LcmConfig",
    "PVFCConfig",
    "RobotConfig",
    "SaturationConfig",
    "SimulationConfig",
    "SurfaceConfig",
    "TrajectoryConfig",
    "case_path",
    "dump_config",
    "load_config",
    "parse_override",
    "replace",
    "resolve_config",
]
