"""One case's whole configuration, :class:`Config`: the top-level choices (case name, controller, seed), one
section per part of the cell and the controller, and how the simulator integrates.

:meth:`Config.validate` checks the top-level fields and asks each section to validate its own, passing the
counts that sections depend on (the arm's joints, the camera's features).
"""

import re
from dataclasses import dataclass, field

from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_vsadmit.config.cell import CameraConfig, FaultsConfig, ForceSensorConfig, RobotConfig, SurfaceConfig
from drake_vsadmit.config.checks import finite, positive, require
from drake_vsadmit.config.controller import (
    ASMCConfig,
    AuxiliaryDynamicsConfig,
    ControlConfig,
    LTASMCConfig,
    PVFCConfig,
    SaturationConfig,
)
from drake_vsadmit.config.lcm import LcmConfig
from drake_vsadmit.config.names import CASE_NAME_PATTERN, CONTROLLERS
from drake_vsadmit.config.reference import AdmittanceConfig, TrajectoryConfig

#: The most control ticks one run logs: each is a row of about 1.1 kB of signals (drake_vsadmit.running.signals),
#: held twice while the run is collected, so 10**6 rows (1000 s at 1 kHz) is about 2 GB.
MAX_LOGGED_TICKS = 10**6
#: The most samples any periodic block (camera, force sensor, admittance, controller) takes in one run: as many
#: as the longest run logs control ticks (each sample is a Python event of tens of µs).
MAX_SAMPLES_PER_RUN = MAX_LOGGED_TICKS
#: The most integrator steps a run may be made to take (simulation.duration_s / simulator.max_step_size): each
#: costs tens of µs, so 10**7 is minutes.
MAX_INTEGRATOR_STEPS = 10**7
#: The slowest pace simulator.target_realtime_rate may ask for (besides 0, as fast as possible): a hundredth of
#: real time is the slowest motion anyone watches.
MIN_REALTIME_RATE = 0.01
#: The most camera frames in flight (camera.latency_s / camera.sample_period_s): the latency ring holds one row
#: of about 20 numbers per frame in the discrete state, copied with every context, so 10**5 is about 16 MB a copy.
MAX_FRAMES_IN_FLIGHT = 10**5

#: The most camera frames per control tick: the controller reads one (the latest), the others are simulated for
#: nothing, at about 0.5 ms each.  A camera up to 10 times faster than the control loop (or than the paper's
#: 1 kHz camera, PAPER_CAMERA_PERIOD_S, for a slower loop) stays allowed.
MAX_FRAMES_PER_TICK = 10
PAPER_CAMERA_PERIOD_S = 1e-3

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
    """How long a run lasts [s] and Drake's simulator settings."""

    duration_s: float = 20.0
    simulator: SimulatorConfig = field(default_factory=_default_simulator)

    def validate(self) -> None:
        """Raise :class:`ConfigError` naming the first invalid field."""
        positive("simulation.duration_s", self.duration_s)
        sim = self.simulator
        require(
            sim.integration_scheme in GetIntegrationSchemes(),
            "simulation.simulator.integration_scheme",
            sim.integration_scheme,
            f"one of {GetIntegrationSchemes()}",
        )
        require(
            not (sim.use_error_control and sim.integration_scheme in FIXED_STEP_SCHEMES),
            "simulation.simulator.integration_scheme",
            sim.integration_scheme,
            f"an error-controlled scheme (not {list(FIXED_STEP_SCHEMES)}), or set "
            "simulation.simulator.use_error_control: false to run it fixed-step at max_step_size",
        )
        positive("simulation.simulator.accuracy", sim.accuracy)
        positive("simulation.simulator.max_step_size", sim.max_step_size)
        # Every sample instant, noise tick and metric window counts from t = 0.
        require(sim.start_time == 0.0, "simulation.simulator.start_time", sim.start_time, "0 (runs start at t = 0)")
        require(
            finite(sim.target_realtime_rate) and sim.target_realtime_rate >= 0,
            "simulation.simulator.target_realtime_rate",
            sim.target_realtime_rate,
            "a finite number >= 0 (0: as fast as possible)",
        )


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
    #: Only for the two LCM processes (vsadmit cell, vsadmit control).
    lcm: LcmConfig = field(default_factory=LcmConfig)

    def validate(self) -> "Config":
        """Raise :class:`ConfigError` naming the first invalid field; return self when all is well."""
        self._validate_top_level()
        self.robot.validate()
        self.camera.validate()
        n_joints, n_points = len(self.robot.q0_rad), len(self.camera.features_W_m)
        self.surface.validate()
        self.force_sensor.validate()
        self.trajectory.validate()
        self.admittance.validate()
        self.auxiliary_dynamics.validate()
        self.ltasmc.validate()
        self.asmc.validate()
        self.pvfc.validate()
        self.control.validate(n_points=n_points)
        self.saturation.validate(n_joints=n_joints)
        self.faults.validate(n_points=n_points, n_joints=n_joints, rendered_camera=self.camera.mode == "rendered")
        self.simulation.validate()
        self.lcm.validate()
        self._validate_sizes()
        return self

    def _validate_sizes(self) -> None:
        """What every section allows on its own but together is meaningless or does not fit in memory."""
        duration = self.simulation.duration_s
        ticks = duration / self.control.period_s
        require(
            ticks <= MAX_LOGGED_TICKS,
            "simulation.duration_s / control.period_s",
            float(f"{ticks:.4g}"),
            f"at most {MAX_LOGGED_TICKS:,} logged control ticks (about 2 GB of signals)",
        )
        for name, period in (
            ("camera.sample_period_s", self.camera.sample_period_s),
            ("force_sensor.sample_period_s", self.force_sensor.sample_period_s),
            ("admittance.sample_period_s", self.admittance.sample_period_s),
            ("control.period_s", self.control.period_s),
        ):
            require(
                duration / period <= MAX_SAMPLES_PER_RUN,
                name,
                period,
                f"at most {MAX_SAMPLES_PER_RUN:,} samples in the run of simulation.duration_s = {duration:g} s "
                f"(a period >= {duration / MAX_SAMPLES_PER_RUN:.3g} s)",
            )
        # A frame is read once per control tick (the latest delivered one); the others cost a discrete event each,
        # about 0.5 ms of simulation (measured: 0.05 s at camera.sample_period_s = 1e-5 took 6.5 s, 3.9 s at 1e-4),
        # and are never seen: at 1e-7 a 0.05 s run took minutes.
        # (A slower controller keeps the paper's 1 kHz camera: its frames then are as many as in any run.)
        shortest = min(self.control.period_s, PAPER_CAMERA_PERIOD_S) / MAX_FRAMES_PER_TICK
        require(
            self.camera.sample_period_s >= shortest,
            "camera.sample_period_s",
            self.camera.sample_period_s,
            f"a period >= min(control.period_s, {PAPER_CAMERA_PERIOD_S:g} s) / {MAX_FRAMES_PER_TICK} = {shortest:g} s "
            f"(the controller reads one frame per tick; the others are never seen, and each costs about 0.5 ms)",
        )
        sim = self.simulation.simulator
        require(
            duration / sim.max_step_size <= MAX_INTEGRATOR_STEPS,
            "simulation.simulator.max_step_size",
            sim.max_step_size,
            f"at most {MAX_INTEGRATOR_STEPS:,} steps in the run of simulation.duration_s = {duration:g} s (a step >= "
            f"{duration / MAX_INTEGRATOR_STEPS:.3g} s)",
        )
        rate = sim.target_realtime_rate
        require(
            rate == 0 or rate >= MIN_REALTIME_RATE,
            "simulation.simulator.target_realtime_rate",
            rate,
            f"0 (as fast as possible) or a pace >= {MIN_REALTIME_RATE:g} of real time",
        )
        latency = self.camera.latency_s
        require(
            latency < duration,
            "camera.latency_s",
            latency,
            f"less than simulation.duration_s = {duration:g} s (no frame would arrive before the run ends)",
        )
        in_flight = latency / self.camera.sample_period_s
        require(
            in_flight <= MAX_FRAMES_IN_FLIGHT,
            "camera.latency_s",
            latency,
            f"at most {MAX_FRAMES_IN_FLIGHT:,} frames in flight, camera.latency_s / camera.sample_period_s (about "
            f"16 MB of state); this is {in_flight:.4g}",
        )

    def _validate_top_level(self) -> None:
        require(self.controller in CONTROLLERS, "controller", self.controller, f"one of {list(CONTROLLERS)}")
        # Seeds are 32-bit: numpy's SeedSequence splits larger integers into 32-bit words, so 2**32 + k would
        # share noise with shorter seed lists.
        require(isinstance(self.seed, int) and 0 <= self.seed < 2**32, "seed", self.seed, "an integer in [0, 2**32)")
        # The case name names result folders (results/<case>_<controller>): a plain name, no path.
        plain = isinstance(self.case, str) and re.fullmatch(CASE_NAME_PATTERN, self.case) is not None
        require(
            plain and ".." not in self.case,
            "case",
            self.case,
            "a plain name of letters, digits and _ . + - (it names result folders)",
        )

    def admittance_stiffness_N_per_m(self) -> float:
        """K_a = K_e / rho, with K_e the controller's model of the environment (admittance.model_stiffness_N_per_m)."""
        return self.admittance.model_stiffness_N_per_m / self.admittance.rho
