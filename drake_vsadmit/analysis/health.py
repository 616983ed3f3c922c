"""The run-health monitor: what makes a run physically meaningless, flagged instead of reported as a result.

Pure functions of a run's configuration and time series.  Each finding is a :class:`HealthWarning` with a stable
``code`` and a one-line message; ``metrics.json`` lists them under ``"warnings"``, the terminal prints them,
and ``--strict`` turns them into a failed run.  The thresholds are stated here, once:

- ``torque_beyond_limits``: the commanded torque exceeds TORQUE_LIMIT_FACTOR times the saturation limit, or,
  without saturation, the actuators' URDF effort limit itself: the controller asks for what no actuator gives.
- ``features_left_image``: the true projection of a feature (from the logged camera pose) left the image while
  the controller still flew on an older frame (a camera slower than the motion).
- ``no_contact_in_force_phase``: after the force command started (plus FORCE_SETTLE_S), the tool touched the
  surface in fewer than MIN_CONTACT_FRACTION of the samples.
- ``force_spikes``: the contact force exceeded FORCE_SPIKE_FACTOR times the force command.
- ``sensor_period_longer_than_run``: a camera or force-sensor period longer than the run: one sample for all.
- ``pixel_noise_not_applied``: pixel noise configured for the rendered camera, whose noise is its detector's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_vsadmit.config import Config
from drake_vsadmit.model.robot import intrinsics_of

TORQUE_LIMIT_FACTOR = 10.0
FORCE_SETTLE_S = 0.5
MIN_CONTACT_FRACTION = 0.5
FORCE_SPIKE_FACTOR = 5.0


@dataclass(frozen=True)
class HealthWarning:
    code: str
    message: str

    def to_dict(self) -> dict[str, str]:
        return {"code": self.code, "message": self.message}


def before_run(config: Config, duration_s: float) -> list[HealthWarning]:
    """What the configuration alone says is meaningless for a run of ``duration_s``."""
    out = []
    cam = config.camera
    if cam.mode == "rendered" and cam.pixel_noise_std_px > 0:
        out.append(
            HealthWarning(
                "pixel_noise_not_applied",
                f"camera.pixel_noise_std_px = {cam.pixel_noise_std_px:g} px is not applied to the rendered camera "
                "(its noise is the detector's own error)",
            )
        )
    sensor, update = "the controller sees one sample", "it updates once, at t = 0"
    for name, period, code, consequence in (
        ("camera.sample_period_s", config.camera.sample_period_s, "sensor_period_longer_than_run", sensor),
        ("force_sensor.sample_period_s", config.force_sensor.sample_period_s, "sensor_period_longer_than_run", sensor),
        ("control.period_s", config.control.period_s, "update_period_longer_than_run", update),
        ("admittance.sample_period_s", config.admittance.sample_period_s, "update_period_longer_than_run", update),
    ):
        if period > duration_s:
            out.append(
                HealthWarning(
                    code, f"{name} = {period:g} s is longer than the run ({duration_s:g} s): {consequence}"
                )
            )
    return out + _tare_warnings(config, duration_s)


def _tare_warnings(config: Config, duration_s: float) -> list[HealthWarning]:
    """A tare window that does not end within the run (no tare at all), or that reaches into the force phase
    (it averages the contact force it should measure, and subtracts it from then on)."""
    tare = config.force_sensor.tare_window_s
    if not tare:
        return []
    start, duration = tare
    end, force_start = start + duration, config.trajectory.force_start_s
    out = []
    if end > duration_s:
        out.append(
            HealthWarning(
                "tare_after_run",
                f"force_sensor.tare_window_s = {list(tare)} ends at {end:g} s, after the run ({duration_s:g} s): the "
                "sensor never tares",
            )
        )
    elif end > force_start:
        out.append(
            HealthWarning(
                "tare_in_contact",
                f"force_sensor.tare_window_s = {list(tare)} ends at {end:g} s, after the force command starts "
                f"(trajectory.force_start_s = {force_start:g} s): it averages the contact force and subtracts it",
            )
        )
    return out


def after_run(ts: dict[str, np.ndarray], config: Config, effort_limit_Nm: np.ndarray) -> list[HealthWarning]:
    """What the time series of a run says is physically meaningless."""
    out: list[HealthWarning] = []
    t = ts["t"]
    if len(t) == 0:
        return out
    tau = np.abs(ts["tau_cmd"])
    sat = config.saturation
    limit = np.abs(np.asarray(sat.tau_max_Nm if sat.enabled else effort_limit_Nm, dtype=float))
    factor = TORQUE_LIMIT_FACTOR if sat.enabled else 1.0
    worst = np.max(tau / (factor * limit), axis=0) if np.all(limit > 0) else np.zeros(1)
    if np.any(worst > 1.0):
        j = int(np.argmax(worst))
        k = int(np.argmax(tau[:, j]))
        what = "saturation limit" if sat.enabled else "actuator effort limit"
        out.append(
            HealthWarning(
                "torque_beyond_limits",
                f"the commanded torque of joint {j + 1} reached {tau[k, j]:.0f} Nm at t = {t[k]:.3f} s, more than "
                f"{factor:g} x its {what} {limit[j]:g} Nm",
            )
        )
    left = _features_outside_image(ts, config)
    if left is not None:
        out.append(HealthWarning("features_left_image", left))
    tr = config.trajectory
    phase = t >= tr.force_start_s + FORCE_SETTLE_S
    if tr.force_N > 0 and np.count_nonzero(phase) > 0:
        touching = np.mean(ts["F_n"][phase] > 0.0)
        if touching < MIN_CONTACT_FRACTION:
            out.append(
                HealthWarning(
                    "no_contact_in_force_phase",
                    f"the tool touched the surface in {100 * touching:.0f} % of the force phase (from "
                    f"{tr.force_start_s + FORCE_SETTLE_S:g} s): the force command {tr.force_N:g} N is never applied",
                )
            )
    if tr.force_N > 0 and np.max(ts["F_n"]) > FORCE_SPIKE_FACTOR * tr.force_N:
        k = int(np.argmax(ts["F_n"]))
        out.append(
            HealthWarning(
                "force_spikes",
                f"the contact force reached {ts['F_n'][k]:.4g} N at t = {t[k]:.3f} s, more than "
                f"{FORCE_SPIKE_FACTOR:g} x the {tr.force_N:g} N command",
            )
        )
    return out


def _features_outside_image(ts: dict[str, np.ndarray], config: Config) -> str | None:
    """The first sample at which the projection from the logged camera pose X_WC leaves the image, if any."""
    if "X_WC" not in ts or len(ts["X_WC"]) == 0:
        return None
    intr = intrinsics_of(config)
    X = np.asarray(ts["X_WC"], dtype=float)
    p_WA = np.asarray(config.camera.features_W_m, dtype=float)
    # p_CP = R_WCᵀ (p_WA - p_WC) for every sample k and point i (points_in_camera, vectorized over k).
    p = np.einsum("kji,kpj->kpi", X[:, :3, :3], p_WA[None, :, :] - X[:, None, :3, 3])
    Z = p[:, :, 2]
    behind = np.any(Z <= 0.0, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intr.focal_length_px * p[:, :, 0] / Z + intr.cx_px
        v = intr.focal_length_px * p[:, :, 1] / Z + intr.cy_px
    outside = behind | np.any((u < 0) | (u > intr.width_px) | (v < 0) | (v > intr.height_px), axis=1)
    if not np.any(outside):
        return None
    k = int(np.argmax(outside))
    if behind[k]:
        return f"a feature went behind the camera at t = {ts['t'][k]:.3f} s"
    return (
        f"a feature left the image at t = {ts['t'][k]:.3f} s (true projection; the controller flew on an older "
        "camera frame)"
    )
