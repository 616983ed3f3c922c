"""Typed configuration of a simulation: dataclasses with the paper's values as defaults.

Every case is a small YAML file that overrides some of these defaults; :func:`load_config` reads it with
``pydrake.common.yaml.yaml_load_typed`` and :meth:`Config.validate` refuses bad values early, naming the
field.  Units are in the field names (``_s``, ``_px``, ``_N``, ``_Nm``, ``_m``) or docstrings.
"""

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_vsadmit.config import schema as yaml_schema
from drake_vsadmit.files import resources

N_FEATURES = 8  # 4 image points, (u, v) each
CAMERA_MODES = ("analytic", "rendered")
DEPTH_SOURCES = ("depth_image", "kinematics")


@dataclass(frozen=True)
class ControllerChoice:
    """What a controller name means: the configuration section its gains come from and whether it has the
    auxiliary dynamic model (the one place the ADM is switched).  How each section's system is built is
    :data:`drake_vsadmit.station.registry.FACTORIES`."""

    section: str
    uses_adm: bool
    label: str
    description: str


#: Every controller, by the name used in configurations and on the command line.
CONTROLLERS: dict[str, ControllerChoice] = {
    "ltasmc": ControllerChoice("ltasmc", True, "LTASMC", "the paper's leakage-type adaptive SMC with the ADM"),
    "ltasmc-noadm": ControllerChoice("ltasmc", False, "LTASMC w/o ADM", "LTASMC without the ADM (Case 2)"),
    "asmc": ControllerChoice("asmc", True, "ASMC", "conventional adaptive SMC baseline, eq. 55, with the ADM"),
    "pvfc": ControllerChoice("pvfc", False, "PVFC", "parallel vision/force control baseline, eqs. 56-57"),
}

# The sliding-mode gains of Section 5.3, shared by LTASMC (Controller 1) and ASMC ("other elements the same
# as Controller 1", eq. 55): one home for both sections' defaults.
PAPER_LAMBDA = 5.0
PAPER_PHI = 10.0
PAPER_K0 = 0.0


def _vec(value: float, n: int) -> list[float]:
    return [float(value)] * n


class ConfigError(ValueError):
    """A configuration value is invalid; the message names the field and what is allowed."""


@dataclass
class RobotConfig:
    """The arm: URDF and named frames (docs/modelling.md, 'Arm')."""

    #: URDF path; relative paths are resolved against the repository's ``urdf/`` folder.
    urdf: str = "sd7_700.urdf"
    base_frame: str = "base_link"
    tool_tip_frame: str = "tool_tip"
    camera_frame: str = "camera"
    #: Weld joint between flange and tool whose reaction force the wrist force sensor reads.
    force_sensor_joint: str = "ft_sensor"
    #: Initial joint positions q(0) [rad] (paper Section 5.1) and velocities [rad/s].
    q0_rad: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0, -1.4708, 0.5236])
    v0_rad_per_s: list[float] = field(default_factory=lambda: _vec(0.0, 6))


@dataclass
class CameraConfig:
    """Eye-in-hand pinhole camera and the four world point features (paper Section 5.1)."""

    #: Focal length in pixels: 10 mm at 100 px/mm.
    focal_length_px: float = 1000.0
    principal_point_px: list[float] = field(default_factory=lambda: [512.0, 512.0])
    image_size_px: list[int] = field(default_factory=lambda: [1024, 1024])
    #: "analytic": the four points projected exactly; "rendered": Drake's RgbdSensor renders the scene (four
    #: coloured marker spheres at features_W_m) and a detector finds the markers in each image
    #: (drake_vsadmit.station.rendered_camera; docs/modelling.md, 'Rendered camera').
    mode: str = "analytic"
    #: Sampling period [s] (docs/modelling.md, 'Sampling and latency': 1 kHz by default); measurements are held
    #: between samples.  For the rendered camera, one frame per period (30-60 Hz is what cameras do; 1 kHz renders
    #: 1000 frames/s).
    sample_period_s: float = 1e-3
    #: Latency [s] from taking a frame to the controller having it: a frame taken at t is delivered at the first
    #: control tick at or after t + latency_s (docs/modelling.md, 'Sampling and latency'); 0: the next tick.
    latency_s: float = 0.0
    #: Standard deviation of the Gaussian pixel noise [px] (docs/modelling.md, 'Noise levels': 0.025 px in Case 3).
    pixel_noise_std_px: float = 0.0
    #: Rendered camera only: where Z comes from, "depth_image" (the rendered depth at the centroid) or
    #: "kinematics" (the camera pose, as the analytic sensor), and the marker spheres' radius [m].
    depth_source: str = "depth_image"
    marker_radius_m: float = 0.01
    #: The features A1..A4 in world [m], one [x, y, z] per point.
    features_W_m: list[list[float]] = field(
        default_factory=lambda: [
            [0.55, 0.05, 0.3],
            [0.55, -0.05, 0.3],
            [0.45, -0.05, 0.3],
            [0.45, 0.05, 0.3],
        ]
    )


@dataclass
class SurfaceConfig:
    """The compliant plane (paper Section 5.1, eq. 16): a finite box patch whose top is the contact plane."""

    #: Centre of the patch's top face [m] (the plane is z = top_center_W_m[2]).
    top_center_W_m: list[float] = field(default_factory=lambda: [0.3, 0.0, 0.4])
    #: Box size [m] along x, y, z.
    size_m: list[float] = field(default_factory=lambda: [0.4, 0.4, 0.02])
    #: Effective normal stiffness K_e [N/m] of tool and surface together (series combination).
    stiffness_N_per_m: float = 1.0e4
    #: Effective normal damping D_e [N s/m], realised as Hunt-Crossley dissipation D_e / F_ref at the
    #: operating force F_ref (docs/modelling.md, 'Contact').
    damping_N_s_per_m: float = 0.57
    damping_reference_force_N: float = 10.0
    #: Coulomb friction of the tool on the surface (the pair's dynamic coefficient; frictionless in the paper).
    #: The surface geometry's own coefficient is chosen so that, combined with the tool's (1 in the URDFs), the
    #: pair has this one (robot.surface_friction); the static coefficient is friction * static_friction_ratio.
    friction: float = 0.0
    static_friction_ratio: float = 1.0
    #: Drake's regularised Coulomb friction for a continuous plant (MultibodyPlant.set_stiction_tolerance):
    #: below this slip speed [m/s] friction is proportional to the slip; Drake's default.
    stiction_tolerance_m_per_s: float = 1e-4


@dataclass
class ForceSensorConfig:
    """Wrist force sensor: scalar normal force F_n >= 0 on the plane (docs/modelling.md, 'Force sign')."""

    sample_period_s: float = 1e-3
    #: Standard deviation of the Gaussian force noise [N] (docs/modelling.md, 'Noise levels': 0.025 N in Case 3).
    noise_std_N: float = 0.0


@dataclass
class TrajectoryConfig:
    """Desired tool-tip path p_d(t) (eqs. 52-53) and force command F_d(t) (Section 5.2)."""

    #: End of the approach (eq. 52) [s]; p_d then holds until hold_end_s.
    approach_end_s: float = 2.0
    hold_end_s: float = 3.0
    #: Approach target [m]; eq. 52 adds approach_cubic_m_per_s3 * (approach_end_s - t)^3 to z.
    approach_target_W_m: list[float] = field(default_factory=lambda: [0.3, 0.05, 0.4005])
    approach_cubic_m_per_s3: float = 1.0 / 80.0
    #: Circle of eq. 53: centre [m], radius [m], angular rate [rad/s]; x = cx + R sin(w (t - t_h)),
    #: y = cy + R cos(w (t - t_h)), z = cz.
    circle_center_W_m: list[float] = field(default_factory=lambda: [0.3, 0.0, 0.4])
    circle_radius_m: float = 0.05
    circle_rate_rad_per_s: float = 0.5
    #: Force command [N], switched on at force_start_s (docs/modelling.md, 'The t = 3 s switch').
    force_N: float = 10.0
    force_start_s: float = 3.0


@dataclass
class AdmittanceConfig:
    """Vision-admittance reference (eqs. 18-22 as decided in docs/modelling.md, 'Vision-admittance reference').

    Along the surface normal: B_a ë_p + D_a ė_p + K_a e_p = k_p e_f + k_j ∫ e_f, with K_a = K_e / rho.
    rho = 1 is the paper's literal stiffness (admittance = environment, K_a = K_e); the default rho = 200 is
    calibrated to the paper's force convergence (time constant (1/rho + k_p)/k_j = 0.31 s, 0.27 s with D_a).
    D_a and B_a are not the environment's D_e = 0.57 and B_e = 0.001: with those the closed force loop has
    poles at -283 ± 410j rad/s, which the 1 kHz sampled loop with its 2-3 ms of latency cannot follow (it bounces
    off the surface); D_a = 10, B_a = 0.1 put them at -61, -35 and -3.7 rad/s (docs/modelling.md).
    The literal D_e, B_e remain available through these two fields.
    """

    rho: float = 200.0
    #: The controller's model of the environment stiffness K_e [N/m]: K_a = model_stiffness_N_per_m / rho.  The
    #: paper's K_e = 1e4, the same as surface.stiffness_N_per_m by default; set apart, a study changes the surface
    #: and keeps the controller's model (a stiffness mismatch).
    model_stiffness_N_per_m: float = 1.0e4
    damping_N_s_per_m: float = 10.0
    inertia_kg: float = 0.1
    k_p: float = 0.02
    k_j: float = 0.08
    #: "exact": project the reference tool pose p_d + e_p; "first_order": e_s = L_s e_p (paper's reading).
    feature_mapping: str = "exact"
    sample_period_s: float = 1e-3


@dataclass
class AuxiliaryDynamicsConfig:
    """Auxiliary dynamic model (eqs. 23-28): one h1, h2 per image feature."""

    h1: list[float] = field(default_factory=lambda: _vec(13.0, N_FEATURES))
    h2: list[float] = field(default_factory=lambda: _vec(50.0, N_FEATURES))


@dataclass
class LTASMCConfig:
    """LT adaptive sliding-mode controller (eqs. 29-35), one gain per image feature."""

    lambda_: list[float] = field(default_factory=lambda: _vec(PAPER_LAMBDA, N_FEATURES))
    phi: list[float] = field(default_factory=lambda: _vec(PAPER_PHI, N_FEATURES))
    mu: list[float] = field(default_factory=lambda: _vec(200.0, N_FEATURES))
    k0: list[float] = field(default_factory=lambda: _vec(PAPER_K0, N_FEATURES))


@dataclass
class ASMCConfig:
    """Conventional adaptive SMC baseline (eq. 55, docs/modelling.md, 'ASMC'): LTASMC with k̇ = a |r| ("integral") or the
    literal static k = a |r| ("static"); the sliding variable's λ, φ and k(0) are its own, with LTASMC's values
    as defaults."""

    lambda_: list[float] = field(default_factory=lambda: _vec(PAPER_LAMBDA, N_FEATURES))
    phi: list[float] = field(default_factory=lambda: _vec(PAPER_PHI, N_FEATURES))
    k0: list[float] = field(default_factory=lambda: _vec(PAPER_K0, N_FEATURES))
    a: list[float] = field(default_factory=lambda: _vec(1.0, N_FEATURES))
    law: str = "integral"


@dataclass
class PVFCConfig:
    """Parallel vision/force controller baseline (eqs. 56-57)."""

    K_dv: float = 20.0
    K_pv: float = 50.0
    K_pf: float = 0.01
    K_if: float = 0.03


@dataclass
class ControlConfig:
    """What all controllers share: the control period and the controller's model of the arm."""

    #: Control period [s] of the controller, the ADM and the saturation block (1 kHz, docs/modelling.md,
    #: 'Sampling and latency').
    period_s: float = 1e-3
    #: Relative inertia error of the controllers' model: M_hat = M + delta * diag(M) (eq. 54; 0.05 in Case 3).
    inertia_uncertainty: float = 0.0
    #: The camera counts as lost when the frame the controller holds is older than it can be when all is well
    #: (camera.latency_s + camera.sample_period_s + period_s) by more than this [s], or fewer than min_features
    #: features are valid; the controller then follows the camera-loss policy
    #: (docs/modelling.md, 'Faults'), and returns to the feature law when fresh frames come back.
    camera_timeout_s: float = 0.1
    min_features: int = 3


@dataclass
class FaultsConfig:
    """Faults a real cell has (docs/modelling.md, 'Faults'): all off by default, each drawn from ``seed``.

    Windows are [start_s, duration_s] in simulated time; features are numbered 1..N as A1..AN.
    """

    #: Probability that a camera frame is lost (per frame, independent, from the seed): no new frame arrives.
    camera_drop_probability: float = 0.0
    #: The camera delivers no frame in these windows [[start_s, duration_s], ...].
    camera_outages_s: list[list[float]] = field(default_factory=list)
    #: Feature k is hidden in a window: [[k, start_s, duration_s], ...] (the camera reports it invalid).
    occlusions: list[list[float]] = field(default_factory=list)
    #: The force sensor reads F + bias + drift * t [N] (an uncalibrated, drifting sensor).
    force_bias_N: float = 0.0
    force_drift_N_per_s: float = 0.0
    #: The force sensor delivers no sample in these windows (it holds the last one and reports it invalid).
    force_dropouts_s: list[list[float]] = field(default_factory=list)
    #: Each joint gives this fraction of the torque it is sent (a weak actuator); [] for all 1.
    joint_torque_scale: list[float] = field(default_factory=list)


@dataclass
class SaturationConfig:
    """Actuator saturation (eq. 2) and the unknown torque disturbance tau_d (docs/modelling.md, 'Noise levels')."""

    enabled: bool = False
    tau_max_Nm: list[float] = field(default_factory=lambda: _vec(8.0, 6))
    tau_min_Nm: list[float] = field(default_factory=lambda: _vec(-8.0, 6))
    #: tau_d = fraction * |sat(tau)| * N(0, 1), drawn per joint per control tick (0.01 in Case 3).
    disturbance_fraction: float = 0.0


#: What a case name may be: it names result folders.
CASE_NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9_.+-]*"

#: Drake's integration schemes without an error estimate: they run fixed-step at max_step_size only.
FIXED_STEP_SCHEMES = ("explicit_euler", "runge_kutta2", "semi_explicit_euler")


def _default_simulator() -> SimulatorConfig:
    return SimulatorConfig(
        integration_scheme="runge_kutta3",
        accuracy=1e-4,
        max_step_size=1e-3,
        use_error_control=True,
        target_realtime_rate=0.0,
        publish_every_time_step=False,
    )


@dataclass
class SimulationConfig:
    duration_s: float = 20.0
    simulator: SimulatorConfig = field(default_factory=_default_simulator)


@dataclass
class Config:
    """Everything one simulation needs.  ``seed`` feeds every random draw."""

    case: str = "case1"
    controller: str = "ltasmc"
    seed: int = 0
    robot: RobotConfig = field(default_factory=RobotConfig)
    camera: CameraConfig = field(default_factory=CameraConfig)
    surface: SurfaceConfig = field(default_factory=SurfaceConfig)
    force_sensor: ForceSensorConfig = field(default_factory=ForceSensorConfig)
    trajectory: TrajectoryConfig = field(default_factory=TrajectoryConfig)
    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    auxiliary_dynamics: AuxiliaryDynamicsConfig = field(default_factory=AuxiliaryDynamicsConfig)
    ltasmc: LTASMCConfig = field(default_factory=LTASMCConfig)
    asmc: ASMCConfig = field(default_factory=ASMCConfig)
    pvfc: PVFCConfig = field(default_factory=PVFCConfig)
    control: ControlConfig = field(default_factory=ControlConfig)
    saturation: SaturationConfig = field(default_factory=SaturationConfig)
    faults: FaultsConfig = field(default_factory=FaultsConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)

    def validate(self) -> "Config":
        """Raise :class:`ConfigError` naming the first invalid field; return self when all is well."""
        _validate(self)
        return self

    def admittance_stiffness_N_per_m(self) -> float:
        """K_a = K_e / rho, with K_e the controller's model of the environment (admittance.model_stiffness_N_per_m)."""
        return self.admittance.model_stiffness_N_per_m / self.admittance.rho


# ----------------------------------------------------------------------------------------------------------
# Validation


def _require(cond: bool, name: str, value: object, allowed: str) -> None:
    if not cond:
        raise ConfigError(f"invalid configuration: {name} = {value!r}; allowed: {allowed}")


def _finite(x: object) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(float(x))


def _positive(name: str, x: float) -> None:
    _require(_finite(x) and x > 0, name, x, "a finite number > 0")


def _nonnegative(name: str, x: float) -> None:
    _require(_finite(x) and x >= 0, name, x, "a finite number >= 0")


def _vector(name: str, v: list, n: int | None, positive: bool = False, nonneg: bool = False) -> None:
    _require(isinstance(v, list), name, v, "a list of numbers")
    if n is not None:
        _require(len(v) == n, name, v, f"a list of exactly {n} numbers (got {len(v)})")
    for i, x in enumerate(v):
        if positive:
            _positive(f"{name}[{i}]", x)
        elif nonneg:
            _nonnegative(f"{name}[{i}]", x)
        else:
            _require(_finite(x), f"{name}[{i}]", x, "a finite number")


def _validate(c: Config) -> None:
    _require(c.controller in CONTROLLERS, "controller", c.controller, f"one of {list(CONTROLLERS)}")
    # Seeds are 32-bit: numpy's SeedSequence splits larger integers into 32-bit words, so 2**32 + k would share
    # noise with shorter seed lists.
    _require(isinstance(c.seed, int) and 0 <= c.seed < 2**32, "seed", c.seed, "an integer in [0, 2**32)")
    # The case name names result folders (results/<case>_<controller>): a plain name, no path.
    _require(
        isinstance(c.case, str) and re.fullmatch(CASE_NAME_PATTERN, c.case) is not None and ".." not in c.case,
        "case",
        c.case,
        "a plain name of letters, digits and _ . + - (it names result folders)",
    )
    r = c.robot
    _vector("robot.q0_rad", r.q0_rad, None)
    _require(len(r.q0_rad) > 0, "robot.q0_rad", r.q0_rad, "one position per joint of the arm")
    _require(
        len(r.v0_rad_per_s) == len(r.q0_rad),
        "robot.q0_rad",
        r.q0_rad,
        f"one position per joint, as many as robot.v0_rad_per_s has ({len(r.v0_rad_per_s)}; both must have the "
        "arm's joint count)",
    )
    _vector("robot.v0_rad_per_s", r.v0_rad_per_s, len(r.q0_rad))
    cam = c.camera
    _positive("camera.focal_length_px", cam.focal_length_px)
    _vector("camera.principal_point_px", cam.principal_point_px, 2)
    _vector("camera.image_size_px", cam.image_size_px, 2, positive=True)
    _require(cam.mode in CAMERA_MODES, "camera.mode", cam.mode, f"one of {list(CAMERA_MODES)}")
    _require(
        cam.depth_source in DEPTH_SOURCES, "camera.depth_source", cam.depth_source, f"one of {list(DEPTH_SOURCES)}"
    )
    _positive("camera.marker_radius_m", cam.marker_radius_m)
    _positive("camera.sample_period_s", cam.sample_period_s)
    _nonnegative("camera.latency_s", cam.latency_s)
    _nonnegative("camera.pixel_noise_std_px", cam.pixel_noise_std_px)
    _require(
        len(cam.features_W_m) == N_FEATURES // 2,
        "camera.features_W_m",
        cam.features_W_m,
        f"exactly {N_FEATURES // 2} points [x, y, z]",
    )
    for i, p in enumerate(cam.features_W_m):
        _vector(f"camera.features_W_m[{i}]", p, 3)
    for i in range(len(cam.features_W_m)):
        for j in range(i):
            d = math.dist(cam.features_W_m[i], cam.features_W_m[j])
            _require(
                d > 1e-6,
                f"camera.features_W_m[{i}]",
                cam.features_W_m[i],
                f"a point distinct from camera.features_W_m[{j}] (coincident features make J_s singular)",
            )
    s = c.surface
    _vector("surface.top_center_W_m", s.top_center_W_m, 3)
    _vector("surface.size_m", s.size_m, 3, positive=True)
    _positive("surface.stiffness_N_per_m", s.stiffness_N_per_m)
    _nonnegative("surface.damping_N_s_per_m", s.damping_N_s_per_m)
    _positive("surface.damping_reference_force_N", s.damping_reference_force_N)
    _nonnegative("surface.friction", s.friction)
    _require(
        _finite(s.static_friction_ratio) and s.static_friction_ratio >= 1.0,
        "surface.static_friction_ratio",
        s.static_friction_ratio,
        "a number >= 1 (static friction is not below dynamic)",
    )
    _positive("surface.stiction_tolerance_m_per_s", s.stiction_tolerance_m_per_s)
    _positive("force_sensor.sample_period_s", c.force_sensor.sample_period_s)
    _nonnegative("force_sensor.noise_std_N", c.force_sensor.noise_std_N)
    t = c.trajectory
    _positive("trajectory.approach_end_s", t.approach_end_s)
    _require(
        _finite(t.hold_end_s) and t.hold_end_s >= t.approach_end_s,
        "trajectory.hold_end_s",
        t.hold_end_s,
        "a number >= trajectory.approach_end_s",
    )
    _vector("trajectory.approach_target_W_m", t.approach_target_W_m, 3)
    _require(
        _finite(t.approach_cubic_m_per_s3),
        "trajectory.approach_cubic_m_per_s3",
        t.approach_cubic_m_per_s3,
        "a finite number",
    )
    _vector("trajectory.circle_center_W_m", t.circle_center_W_m, 3)
    _nonnegative("trajectory.circle_radius_m", t.circle_radius_m)
    _require(
        _finite(t.circle_rate_rad_per_s), "trajectory.circle_rate_rad_per_s", t.circle_rate_rad_per_s, "a finite number"
    )
    _nonnegative("trajectory.force_N", t.force_N)
    _nonnegative("trajectory.force_start_s", t.force_start_s)
    a = c.admittance
    _positive("admittance.rho", a.rho)
    _positive("admittance.model_stiffness_N_per_m", a.model_stiffness_N_per_m)
    _positive("admittance.damping_N_s_per_m", a.damping_N_s_per_m)
    _positive("admittance.inertia_kg", a.inertia_kg)
    _nonnegative("admittance.k_p", a.k_p)
    _nonnegative("admittance.k_j", a.k_j)
    _require(
        a.feature_mapping in ("exact", "first_order"),
        "admittance.feature_mapping",
        a.feature_mapping,
        "'exact' or 'first_order'",
    )
    _positive("admittance.sample_period_s", a.sample_period_s)
    adm = c.auxiliary_dynamics
    _vector("auxiliary_dynamics.h1", adm.h1, N_FEATURES, positive=True)
    _vector("auxiliary_dynamics.h2", adm.h2, N_FEATURES, positive=True)
    lt = c.ltasmc
    _vector("ltasmc.lambda_", lt.lambda_, N_FEATURES, positive=True)
    _vector("ltasmc.phi", lt.phi, N_FEATURES, positive=True)
    _vector("ltasmc.mu", lt.mu, N_FEATURES, positive=True)
    _vector("ltasmc.k0", lt.k0, N_FEATURES, nonneg=True)
    _vector("asmc.lambda_", c.asmc.lambda_, N_FEATURES, positive=True)
    _vector("asmc.phi", c.asmc.phi, N_FEATURES, positive=True)
    _vector("asmc.k0", c.asmc.k0, N_FEATURES, nonneg=True)
    _vector("asmc.a", c.asmc.a, N_FEATURES, nonneg=True)
    _require(c.asmc.law in ("integral", "static"), "asmc.law", c.asmc.law, "'integral' or 'static'")
    for name in ("K_dv", "K_pv", "K_pf", "K_if"):
        _nonnegative(f"pvfc.{name}", getattr(c.pvfc, name))
    _positive("control.period_s", c.control.period_s)
    _require(
        _finite(c.control.inertia_uncertainty) and c.control.inertia_uncertainty > -1.0,
        "control.inertia_uncertainty",
        c.control.inertia_uncertainty,
        "a finite number > -1",
    )
    sat = c.saturation
    _vector("saturation.tau_max_Nm", sat.tau_max_Nm, len(r.q0_rad))
    _vector("saturation.tau_min_Nm", sat.tau_min_Nm, len(r.q0_rad))
    for i, (lo, hi) in enumerate(zip(sat.tau_min_Nm, sat.tau_max_Nm, strict=True)):
        _require(lo < hi, f"saturation.tau_min_Nm[{i}]", lo, f"a number < saturation.tau_max_Nm[{i}] = {hi}")
    _nonnegative("saturation.disturbance_fraction", sat.disturbance_fraction)
    _positive("control.camera_timeout_s", c.control.camera_timeout_s)
    n_points = len(cam.features_W_m)
    _require(
        isinstance(c.control.min_features, int) and 1 <= c.control.min_features <= n_points,
        "control.min_features",
        c.control.min_features,
        f"an integer in [1, {n_points}] (3 points, 6 rows of J_s, are needed for a 6-joint arm)",
    )
    _validate_faults(c.faults, n_points, len(r.q0_rad))
    _positive("simulation.duration_s", c.simulation.duration_s)
    sim = c.simulation.simulator
    _require(
        sim.integration_scheme in GetIntegrationSchemes(),
        "simulation.simulator.integration_scheme",
        sim.integration_scheme,
        f"one of {GetIntegrationSchemes()}",
    )
    _require(
        not (sim.use_error_control and sim.integration_scheme in FIXED_STEP_SCHEMES),
        "simulation.simulator.integration_scheme",
        sim.integration_scheme,
        f"an error-controlled scheme (not {list(FIXED_STEP_SCHEMES)}), or set simulation.simulator.use_error_control: "
        "false to run it fixed-step at max_step_size",
    )
    _positive("simulation.simulator.accuracy", sim.accuracy)
    _positive("simulation.simulator.max_step_size", sim.max_step_size)
    # Every sample instant, noise tick and metric window counts from t = 0.
    _require(sim.start_time == 0.0, "simulation.simulator.start_time", sim.start_time, "0 (runs start at t = 0)")
    _require(
        _finite(sim.target_realtime_rate) and sim.target_realtime_rate >= 0,
        "simulation.simulator.target_realtime_rate",
        sim.target_realtime_rate,
        "a finite number >= 0 (0: as fast as possible)",
    )


def _windows(name: str, windows: list, width: int) -> None:
    _require(isinstance(windows, list), name, windows, "a list of windows")
    for i, w in enumerate(windows):
        what = "[start_s, duration_s]" if width == 2 else "[feature 1..N, start_s, duration_s]"
        _require(isinstance(w, list) and len(w) == width, f"{name}[{i}]", w, what)
        _require(all(_finite(x) for x in w), f"{name}[{i}]", w, f"{what}, finite numbers")
        start, duration = w[-2], w[-1]
        _require(start >= 0 and duration > 0, f"{name}[{i}]", w, f"{what} with start >= 0 and duration > 0")


def _validate_faults(f: FaultsConfig, n_points: int, n_joints: int) -> None:
    p = f.camera_drop_probability
    _require(_finite(p) and 0.0 <= p < 1.0, "faults.camera_drop_probability", p, "a probability in [0, 1)")
    _windows("faults.camera_outages_s", f.camera_outages_s, 2)
    _windows("faults.occlusions", f.occlusions, 3)
    for i, (k, _, _) in enumerate(f.occlusions):
        _require(
            float(k).is_integer() and 1 <= k <= n_points,
            f"faults.occlusions[{i}]",
            f.occlusions[i],
            f"a feature number 1..{n_points} first",
        )
    _require(_finite(f.force_bias_N), "faults.force_bias_N", f.force_bias_N, "a finite number")
    _require(_finite(f.force_drift_N_per_s), "faults.force_drift_N_per_s", f.force_drift_N_per_s, "a finite number")
    _windows("faults.force_dropouts_s", f.force_dropouts_s, 2)
    if f.joint_torque_scale:
        _vector("faults.joint_torque_scale", f.joint_torque_scale, n_joints, nonneg=True)


# ----------------------------------------------------------------------------------------------------------
# YAML in and out

#: Folder of the shipped case files (the repository's ``cases/``; in a wheel install, its package data).
CASES_DIR = resources.cases_dir()


def case_path(case: str | int) -> Path:
    """Path of a shipped case file: ``1`` or ``"case1"`` -> ``cases/case1.yaml``; other strings are paths."""
    name = str(case)
    if name.isdigit():
        name = f"case{name}"
    try:
        return resources.case_file(f"{name}.yaml")  # exactly cases/<name>.yaml, as a file name
    except (FileNotFoundError, ValueError):
        pass
    path = Path(name)
    if path.exists():
        return path
    candidate = CASES_DIR / f"{name}.yaml"
    raise ConfigError(
        f"unknown case {case!r}: neither {candidate} nor {path} exists; shipped cases: {resources.case_names()}"
    )


def _read_case_text(filename: str | Path) -> str:
    path = Path(filename)
    if path.is_dir():
        raise ConfigError(f"invalid configuration file {str(path)!r}: it is a directory; allowed: a YAML file")
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"invalid configuration file {str(path)!r}: no such file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"invalid configuration file {str(path)!r}: not a text (UTF-8 YAML) file") from None
    except OSError as e:
        raise ConfigError(f"invalid configuration file {str(path)!r}: {e.strerror}") from None


def _load_typed(data: object, defaults: Config, where: str) -> Config:
    """Parsed YAML data over ``defaults``: checked against the schema first (one-line errors naming the dotted
    field), then loaded by Drake's ``yaml_load_typed``."""
    try:
        yaml_schema.check(data, Config)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid configuration{where}: {e}") from None
    if data is None or data == {}:
        return yaml_load_typed(schema=Config, data=dump_config(defaults), defaults=Config())
    try:
        return yaml_load_typed(schema=Config, data=yaml.safe_dump(data), defaults=defaults)
    except (RuntimeError, ValueError) as e:  # what the schema check could not foresee
        raise ConfigError(f"invalid configuration{where}: {str(e).splitlines()[0]}") from None


def load_config(filename: str | Path | None = None, data: str | None = None) -> Config:
    """Load a :class:`Config` from a YAML file or string over the paper's defaults, and validate it.

    Duplicate keys, unknown fields and values of the wrong type are refused with one line naming the field."""
    if filename is not None:
        text, where = _read_case_text(filename), f" in {filename}"
    else:
        text, where = (data or ""), ""
    try:
        parsed = yaml_schema.load_yaml(text)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid configuration{where}: {e}") from None
    return _load_typed(parsed, Config(), where).validate()


def dump_config(config: Config) -> str:
    """The resolved configuration as YAML (what ``vsadmit run`` writes to ``config.yaml``)."""
    return yaml_dump_typed(config)


def replace(config: Config, **changes: object) -> Config:
    """A copy of ``config`` with dotted-path changes, e.g. ``replace(c, **{"admittance.rho": 1.0})``, typed and
    validated like a YAML file (values may also be YAML text, as ``--set`` gives them)."""
    nested: dict = {}
    for dotted, value in changes.items():
        try:
            nested = yaml_schema.merge(nested, yaml_schema.nest(dotted, yaml_schema.plain(value)))
        except yaml_schema.SchemaError as e:
            raise ConfigError(f"invalid configuration: {e}") from None
    base = yaml_load_typed(schema=Config, data=dump_config(config), defaults=Config())
    return _load_typed(nested, base, "").validate()


def parse_override(item: str) -> tuple[str, object]:
    """``KEY=VALUE`` of ``--set``: a dotted configuration key and a YAML value (typed by :func:`replace`)."""
    if "=" not in item:
        raise ConfigError(f"invalid --set {item!r}: expected KEY=VALUE (a dotted key, a YAML value)")
    key, value = item.split("=", 1)
    try:
        return key.strip(), yaml_schema.load_yaml(value)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid --set {item!r}: {e}") from None


def resolve_config(case: str | int, changes: dict[str, object] | None = None, overrides: list[str] = ()) -> Config:
    """The configuration of a case (number, name or YAML path) with dotted-path changes and ``--set`` items."""
    config = load_config(case_path(case))
    all_changes = dict(changes or {})
    all_changes.update(parse_override(item) for item in overrides)
    return replace(config, **all_changes) if all_changes else config
