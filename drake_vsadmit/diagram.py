"""The one builder: a validated :class:`Config` -> a Drake Diagram of Fig. 2, with loggers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, VectorLogSink

from drake_vsadmit.config import Config
from drake_vsadmit.robot import ArmModel, RobotHandles, add_robot_and_surface, intrinsics_of, nominal_task_geometry
from drake_vsadmit.systems import (
    ASMC,
    LTASMC,
    PVFC,
    AuxiliaryDynamics,
    CameraFeatureSensor,
    DesiredTrajectory,
    ForceSensor,
    TorqueSaturation,
    VisionAdmittanceReference,
)


@dataclass
class BuiltDiagram:
    """The diagram and handles to its parts (for tests, notebooks and the simulation driver)."""

    diagram: Diagram
    robot: RobotHandles
    systems: dict[str, LeafSystem]
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)


#: What is logged at the control rate: timeseries name -> (system, output port).  Controller-specific
#: entries (k, xi, r, e_c) are added in build_diagram; :func:`simulate.collect_timeseries` fills the ones a
#: controller does not have (ξ ≡ 0 without the ADM; k, r undefined, NaN, for PVFC, whose e_c is e_s).
LOGGED_SIGNALS = {
    "state": ("plant", "state"),
    "tau_cmd": ("controller", "tau"),
    "tau_applied": ("torque_saturation", "tau_applied"),
    "s": ("camera_feature_sensor", "s"),
    "s_true": ("camera_feature_sensor", "s_true"),
    "Z": ("camera_feature_sensor", "Z"),
    "s_d": ("desired_trajectory", "s_d"),
    "s_r": ("vision_admittance_reference", "s_r"),
    "F_n": ("force_sensor", "F_n"),
    "F_meas": ("force_sensor", "F_meas"),
    "F_d": ("desired_trajectory", "F_d"),
    "p_d": ("desired_trajectory", "p_d"),
    "p_r": ("vision_admittance_reference", "p_r"),
}


def build_diagram(config: Config, log: bool = True) -> BuiltDiagram:
    """Assemble plant, sensors, reference generator, ADM, controller and saturation as in the paper's Fig. 2."""
    config.validate()
    builder = DiagramBuilder()
    robot = add_robot_and_surface(builder, config)
    plant = robot.plant
    n = plant.num_velocities()
    intr = intrinsics_of(config)
    p_WA = np.asarray(config.camera.features_W_m)
    R_WT, X_TC = nominal_task_geometry(config)
    T_ctrl = config.control.period_s

    systems: dict[str, LeafSystem] = {}

    def add(name: str, system: LeafSystem) -> LeafSystem:
        system.set_name(name)
        systems[name] = builder.AddSystem(system)
        return system

    desired = add("desired_trajectory", DesiredTrajectory(config.trajectory, R_WT, X_TC, p_WA, intr))
    camera_body = robot.camera_frame.body()
    camera = add(
        "camera_feature_sensor",
        CameraFeatureSensor(
            int(camera_body.index()),
            robot.camera_frame.GetFixedPoseInBodyFrame(),
            p_WA,
            intr,
            period_s=config.camera.sample_period_s,
            noise_std_px=config.camera.pixel_noise_std_px,
            seed=config.seed,
        ),
    )
    force = add(
        "force_sensor",
        ForceSensor(
            robot.force_sensor_joint_index,
            robot.tool_body_index,
            robot.tool_mass_kg,
            robot.p_BoBcm_B,
            robot.n_W,
            period_s=config.force_sensor.sample_period_s,
            noise_std_N=config.force_sensor.noise_std_N,
            seed=config.seed,
        ),
    )
    a = config.admittance
    reference = add(
        "vision_admittance_reference",
        VisionAdmittanceReference(
            config.admittance_stiffness_N_per_m(),
            a.damping_N_s_per_m,
            a.inertia_kg,
            a.k_p,
            a.k_j,
            R_WT,
            X_TC,
            p_WA,
            intr,
            n_W=robot.n_W,
            period_s=a.sample_period_s,
            mapping=a.feature_mapping,
        ),
    )
    adm_cfg = config.auxiliary_dynamics
    model = ArmModel.from_config(config)
    kind = config.controller
    use_adm = kind in ("ltasmc", "asmc") and config.ltasmc.use_auxiliary_dynamics
    lt = config.ltasmc
    if kind in ("ltasmc", "ltasmc-noadm"):
        controller = LTASMC(
            model, lt.lambda_, lt.phi, lt.mu, lt.k0, adm_cfg.h1, adm_cfg.h2,
            n_W=robot.n_W, period_s=T_ctrl, use_auxiliary_dynamics=use_adm,
        )  # fmt: skip
    elif kind == "asmc":
        controller = ASMC(
            model, lt.lambda_, lt.phi, config.asmc.a, lt.k0, adm_cfg.h1, adm_cfg.h2,
            n_W=robot.n_W, period_s=T_ctrl, use_auxiliary_dynamics=use_adm, law=config.asmc.law,
        )  # fmt: skip
    else:
        pv = config.pvfc
        controller = PVFC(
            model, pv.K_dv, pv.K_pv, pv.K_pf, pv.K_if, n_W=robot.n_W, period_s=T_ctrl, num_features=len(p_WA) * 2
        )
    add("controller", controller)
    sat = config.saturation
    lo = np.asarray(sat.tau_min_Nm) if sat.enabled else np.full(n, -np.inf)
    hi = np.asarray(sat.tau_max_Nm) if sat.enabled else np.full(n, np.inf)
    saturation = add(
        "torque_saturation",
        TorqueSaturation(lo, hi, disturbance_fraction=sat.disturbance_fraction, period_s=T_ctrl, seed=config.seed),
    )

    connect = builder.Connect
    connect(plant.get_body_poses_output_port(), camera.GetInputPort("body_poses"))
    connect(plant.get_reaction_forces_output_port(), force.GetInputPort("reaction_forces"))
    connect(plant.get_body_poses_output_port(), force.GetInputPort("body_poses"))
    connect(plant.get_body_spatial_velocities_output_port(), force.GetInputPort("body_spatial_velocities"))
    connect(plant.get_body_spatial_accelerations_output_port(), force.GetInputPort("body_spatial_accelerations"))
    for name in ("p_d", "p_d_dot", "p_d_ddot", "F_d"):
        connect(desired.GetOutputPort(name), reference.GetInputPort(name))
    connect(force.GetOutputPort("F_meas"), reference.GetInputPort("F_meas"))
    connect(plant.get_state_output_port(robot.arm), controller.GetInputPort("state"))
    connect(camera.GetOutputPort("s"), controller.GetInputPort("s"))
    connect(camera.GetOutputPort("Z"), controller.GetInputPort("Z"))
    connect(force.GetOutputPort("F_meas"), controller.GetInputPort("F_meas"))
    connect(controller.GetOutputPort("tau"), saturation.GetInputPort("tau"))
    connect(saturation.GetOutputPort("tau_applied"), plant.get_actuation_input_port(robot.arm))
    logged = dict(LOGGED_SIGNALS)
    if kind == "pvfc":
        # PVFC tracks the desired features directly with its own force PI (eqs. 56-57); the reference
        # generator stays in the diagram only so that s_r and p_r are logged alike for every controller.
        for name in ("s_d", "s_d_dot", "s_d_ddot", "F_d"):
            connect(desired.GetOutputPort(name), controller.GetInputPort(name))
        logged["e_c"] = ("controller", "e_s")
    else:
        for name in ("s_r", "s_r_dot", "s_r_ddot"):
            connect(reference.GetOutputPort(name), controller.GetInputPort(name))
        logged.update(k=("controller", "k"), r=("controller", "r"), e_c=("controller", "e_c"))
        m = 2 * len(p_WA)
        if use_adm:
            adm = add("auxiliary_dynamics", AuxiliaryDynamics(adm_cfg.h1, adm_cfg.h2, n, period_s=T_ctrl))
            for name in ("xi1", "xi2", "xi1_dot"):
                connect(adm.GetOutputPort(name), controller.GetInputPort(name))
            connect(saturation.GetOutputPort("delta_tau"), adm.GetInputPort("delta_tau"))
            connect(controller.GetOutputPort("feature_accel_map"), adm.GetInputPort("feature_accel_map"))
            logged["xi"] = ("auxiliary_dynamics", "xi")
        else:
            # Without the auxiliary dynamic model, ξ ≡ 0 (Case 2's comparison controller).
            zero = add("zero_auxiliary_state", ConstantVectorSource(np.zeros(m)))
            for name in ("xi1", "xi2", "xi1_dot"):
                connect(zero.get_output_port(), controller.GetInputPort(name))

    loggers: dict[str, VectorLogSink] = {}
    if log:
        for key, (system_name, port_name) in logged.items():
            port: OutputPort = (
                plant.get_state_output_port(robot.arm)
                if system_name == "plant"
                else systems[system_name].GetOutputPort(port_name)
            )
            sink = LogVectorOutput(port, builder, publish_period=T_ctrl)
            sink.set_name(f"log_{key}")
            loggers[key] = sink

    diagram = builder.Build()
    diagram.set_name("vsadmit_" + config.controller)
    return BuiltDiagram(diagram=diagram, robot=robot, systems=systems, loggers=loggers)
