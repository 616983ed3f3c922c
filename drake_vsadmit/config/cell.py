"""The cell's sections: the arm, the eye-in-hand camera and its point features, the compliant surface, the wrist
force sensor, and the faults a real cell has.  Each dataclass validates its own fields."""

import math
from dataclasses import dataclass, field

from drake_vsadmit.config.checks import finite, nonnegative, positive, require, vector, windows

N_FEATURES = 8  # 4 image points, (u, v) each
CAMERA_MODES = ("analytic", "rendered")
DEPTH_SOURCES = ("depth_image", "kinematics")


def repeated(value: float, n: int) -> list[float]:
    """``n`` copies of ``value`` as floats: the default of a per-joint or per-feature list."""
    return [float(value)] * n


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
    v0_rad_per_s: list[float] = field(default_factory=lambda: repeated(0.0, 6))
    #: The arm's driver adds gravity compensation itself (as drake-iiwa-driver and drake-franka-driver do): the
    #: controller then sends τ - g(q) of its model and the cell adds g(q) of the arm's (docs/deploy.md).
    driver_adds_gravity: bool = False

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        vector("robot.q0_rad", self.q0_rad, None)
        require(len(self.q0_rad) > 0, "robot.q0_rad", self.q0_rad, "one position per joint of the arm")
        require(
            len(self.v0_rad_per_s) == len(self.q0_rad),
            "robot.q0_rad",
            self.q0_rad,
            f"one position per joint, as many as robot.v0_rad_per_s has ({len(self.v0_rad_per_s)}; both must have "
            "the arm's joint count)",
        )
        vector("robot.v0_rad_per_s", self.v0_rad_per_s, len(self.q0_rad))
        require(isinstance(self.driver_adds_gravity, bool), "robot.driver_adds_gravity", self.driver_adds_gravity,
                "true or false")  # fmt: skip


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

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        positive("camera.focal_length_px", self.focal_length_px)
        vector("camera.principal_point_px", self.principal_point_px, 2)
        vector("camera.image_size_px", self.image_size_px, 2, each=positive)
        require(self.mode in CAMERA_MODES, "camera.mode", self.mode, f"one of {list(CAMERA_MODES)}")
        require(
            self.depth_source in DEPTH_SOURCES,
            "camera.depth_source",
            self.depth_source,
            f"one of {list(DEPTH_SOURCES)}",
        )
        positive("camera.marker_radius_m", self.marker_radius_m)
        positive("camera.sample_period_s", self.sample_period_s)
        nonnegative("camera.latency_s", self.latency_s)
        nonnegative("camera.pixel_noise_std_px", self.pixel_noise_std_px)
        self._validate_features()

    def _validate_features(self) -> None:
        points = self.features_W_m
        require(
            len(points) == N_FEATURES // 2, "camera.features_W_m", points, f"exactly {N_FEATURES // 2} points [x, y, z]"
        )
        for i, p in enumerate(points):
            vector(f"camera.features_W_m[{i}]", p, 3)
        for i in range(len(points)):
            for j in range(i):
                require(
                    math.dist(points[i], points[j]) > 1e-6,
                    f"camera.features_W_m[{i}]",
                    points[i],
                    f"a point distinct from camera.features_W_m[{j}] (coincident features make J_s singular)",
                )


#: The polished plane's outward normal in the world frame: the surface is a horizontal box top (its height and
#: extent are SurfaceConfig's), so the normal is a fact of the model, not a field.
SURFACE_NORMAL_W = (0.0, 0.0, 1.0)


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

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        vector("surface.top_center_W_m", self.top_center_W_m, 3)
        vector("surface.size_m", self.size_m, 3, each=positive)
        positive("surface.stiffness_N_per_m", self.stiffness_N_per_m)
        nonnegative("surface.damping_N_s_per_m", self.damping_N_s_per_m)
        positive("surface.damping_reference_force_N", self.damping_reference_force_N)
        nonnegative("surface.friction", self.friction)
        require(
            finite(self.static_friction_ratio) and self.static_friction_ratio >= 1.0,
            "surface.static_friction_ratio",
            self.static_friction_ratio,
            "a number >= 1 (static friction is not below dynamic)",
        )
        positive("surface.stiction_tolerance_m_per_s", self.stiction_tolerance_m_per_s)


@dataclass
class ForceSensorConfig:
    """Wrist force sensor: scalar normal force F_n >= 0 on the plane (docs/modelling.md, 'Force sign')."""

    sample_period_s: float = 1e-3
    #: Standard deviation of the Gaussian force noise [N] (docs/modelling.md, 'Noise levels': 0.025 N in Case 3),
    #: on each axis.
    noise_std_N: float = 0.0
    #: Tare (zeroing) window [start_s, duration_s] in free motion: the sensor averages its reading over the window
    #: and subtracts the mean from every later sample (docs/modelling.md, 'Friction', "Tare"); [] (the paper) is off.
    tare_window_s: list[float] = field(default_factory=list)

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        positive("force_sensor.sample_period_s", self.sample_period_s)
        nonnegative("force_sensor.noise_std_N", self.noise_std_N)
        tare = self.tare_window_s
        ok = isinstance(tare, list) and (
            tare == [] or (len(tare) == 2 and all(finite(x) for x in tare) and tare[0] >= 0 and tare[1] > 0)
        )
        require(ok, "force_sensor.tare_window_s", tare, "[] (off) or [start_s >= 0, duration_s > 0]")


@dataclass
class FaultsConfig:
    """Faults a real cell has (docs/modelling.md, 'Faults'): all off by default, each drawn from ``seed``.

    Windows are [start_s, duration_s] in simulated time; features are numbered 1..N as A1..AN.
    """

    #: Probability that a camera frame is lost (per frame, independent, from the seed): no new frame arrives.
    camera_drop_probability: float = 0.0
    #: The camera delivers no frame in these windows [[start_s, duration_s], ...].
    camera_outages_s: list[list[float]] = field(default_factory=list)
    #: Feature k is hidden in a window: [[k, start_s, duration_s], ...] (the camera reports it invalid; the
    #: rendered camera renders an occluder between itself and marker k, so windows start after 0 s there).
    occlusions: list[list[float]] = field(default_factory=list)
    #: The force sensor reads F + bias + drift * t [N] (an uncalibrated, drifting sensor).
    force_bias_N: float = 0.0
    force_drift_N_per_s: float = 0.0
    #: The force sensor delivers no sample in these windows (it holds the last one and reports it invalid).
    force_dropouts_s: list[list[float]] = field(default_factory=list)
    #: Each joint gives this fraction of the torque it is sent (a weak actuator); [] for all 1.
    joint_torque_scale: list[float] = field(default_factory=list)
    #: The LCM links of ``vsadmit cell`` / ``vsadmit control`` (a one-process run has none): each status (cell to
    #: controller) and each command (controller to cell) is lost with this probability, from the seed, and
    #: arrives this much later [s of the cell's time] (docs/deploy.md, 'Faults of the network').
    status_drop_probability: float = 0.0
    status_delay_s: float = 0.0
    command_drop_probability: float = 0.0
    command_delay_s: float = 0.0

    def validate(self, *, n_points: int, n_joints: int, rendered_camera: bool = False) -> None:
        """Raise :class:`ConfigError` naming the first invalid field; features are numbered 1..``n_points``,
        ``joint_torque_scale`` has one entry per joint; with ``rendered_camera`` (camera.mode: rendered) an
        occlusion starts after 0 s: its occluder would hide the marker from the first frame, which must see
        every marker."""
        p = self.camera_drop_probability
        require(finite(p) and 0.0 <= p < 1.0, "faults.camera_drop_probability", p, "a probability in [0, 1)")
        windows("faults.camera_outages_s", self.camera_outages_s, 2)
        windows("faults.occlusions", self.occlusions, 3)
        for i, (k, _, _) in enumerate(self.occlusions):
            require(
                float(k).is_integer() and 1 <= k <= n_points,
                f"faults.occlusions[{i}]",
                self.occlusions[i],
                f"a feature number 1..{n_points} first",
            )
            w = self.occlusions[i]
            rendered_start = "a window starting after 0 s with camera.mode rendered"
            require(not rendered_camera or w[1] > 0, f"faults.occlusions[{i}]", w, rendered_start)
        require(finite(self.force_bias_N), "faults.force_bias_N", self.force_bias_N, "a finite number")
        require(
            finite(self.force_drift_N_per_s), "faults.force_drift_N_per_s", self.force_drift_N_per_s, "a finite number"
        )
        windows("faults.force_dropouts_s", self.force_dropouts_s, 2)
        if self.joint_torque_scale:
            vector("faults.joint_torque_scale", self.joint_torque_scale, n_joints, each=nonnegative)
        for link in ("status", "command"):
            p = getattr(self, f"{link}_drop_probability")
            require(finite(p) and 0.0 <= p < 1.0, f"faults.{link}_drop_probability", p, "a probability in [0, 1)")
            nonnegative(f"faults.{link}_delay_s", getattr(self, f"{link}_delay_s"))
