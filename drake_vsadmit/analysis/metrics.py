"""Metrics of a run, as functions of its time series (definitions also in docs/modelling.md, 'Metrics')."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_vsadmit.config import SURFACE_NORMAL_W, Config
from drake_vsadmit.files.markdown import format_number, md_cell

#: Window of the steady-state metrics [s]: after the t = 3 s transient has died out
#: (docs/modelling.md, 'The t = 3 s switch').
STEADY_WINDOW_S = (5.0, 20.0)
POSITION_TOLERANCE_M = 1e-3
IMAGE_TOLERANCE_PX = 1.0


@dataclass(frozen=True)
class Metric:
    """One metric of ``metrics.json``: its key, a label for tables, its unit and its print format."""

    key: str
    label: str
    unit: str
    fmt: str = "{:.3g}"
    #: A time on the control grid (reported rounded to the control tick, not as 0.9580000000000001).
    on_tick: bool = False

    @property
    def heading(self) -> str:
        """``label [unit]`` (the unit left out for dimensionless metrics)."""
        return f"{self.label} [{self.unit}]" if self.unit else self.label

    def text(self, value: object) -> str:
        return format_number(value, self.fmt)


#: Every metric a run reports, by key: the one home of their names, labels, units and formats.  Definitions
#: are in docs/modelling.md ('Metrics'); the steady window is STEADY_WINDOW_S, the approach [0, hold_end_s].
METRICS: dict[str, Metric] = {
    m.key: m
    for m in (
        Metric("convergence_time_s", "approach convergence, 1 mm", "s", "{:.3f}", on_tick=True),
        Metric("convergence_time_10mm_s", "approach convergence, 10 mm", "s", "{:.3f}", on_tick=True),
        Metric("image_convergence_time_s", "image convergence, 1 px", "s", "{:.3f}", on_tick=True),
        Metric("convergence_time_x_s", "approach convergence of |e_x|, 1 mm", "s", "{:.3f}", on_tick=True),
        Metric("convergence_time_y_s", "approach convergence of |e_y|, 1 mm", "s", "{:.3f}", on_tick=True),
        Metric("convergence_time_z_s", "approach convergence of |e_z|, 1 mm", "s", "{:.3f}", on_tick=True),
        Metric("force_convergence_time_s", "force convergence after the command, 5 %", "s", "{:.3f}", on_tick=True),
        Metric("max_force_error_N", "max |F − F_d|, steady window", "N"),
        Metric("rms_force_error_N", "rms F − F_d, steady window", "N"),
        Metric("final_force_error_N", "final |F − F_d|", "N"),
        Metric("max_tangential_error_m", "max tangential error, steady window", "m"),
        Metric("rms_tangential_error_m", "rms tangential error, steady window", "m"),
        Metric("max_error_vs_reference_m", "max ‖p − p_r‖, steady window", "m"),
        Metric("mean_along_track_error_m", "mean along-track error (+ ahead of p_d), steady window", "m"),
        Metric("rms_tangential_force_N", "rms contact force along the plane (friction), steady window", "N"),
        Metric("min_normal_force_N", "min F_n, steady window", "N"),
        Metric("contact_lost_s", "time out of contact after first contact in the force phase", "s", "{:.3f}"),
        Metric("torque_total_variation_Nm_per_s", "torque total variation", "Nm/s"),
        Metric("torque_power_above_50Hz_Nm2", "torque power above 50 Hz", "Nm²"),
        Metric("max_abs_torque_Nm", "max |τ| commanded", "Nm"),
        Metric("saturated_time_s", "time with a joint's command saturated", "s", "{:.3f}"),
        Metric("max_normal_force_N", "max F_n, whole run", "N"),
        Metric("max_normal_force_time_s", "time of the max F_n", "s", "{:.3f}", on_tick=True),
        Metric("mean_feature_age_s", "mean age of the features the controller used, steady window", "s", "{:.4f}"),
        Metric("steady_window_start_s", "steady window start", "s", "{:.3f}", on_tick=True),
        Metric("steady_window_end_s", "steady window end", "s", "{:.3f}", on_tick=True),
        Metric("joint_limit_margin_rad", "smallest distance to a joint limit", "rad", "{:.3f}"),
        Metric("wall_time_s", "wall time", "s", "{:.2f}"),
        Metric("sim_time_s", "simulated time", "s", "{:.3f}"),
        Metric("realtime_factor", "real-time factor", "", "{:.2f}"),
        Metric("steps", "integrator steps", "", "{:d}"),
    )
}

#: The metrics of the one-table summaries (``vsadmit run``, results/metrics.md).
SUMMARY_METRICS = (
    "convergence_time_s",
    "image_convergence_time_s",
    "max_force_error_N",
    "rms_force_error_N",
    "max_tangential_error_m",
    "rms_tangential_error_m",
    "max_error_vs_reference_m",
    "torque_total_variation_Nm_per_s",
    "max_abs_torque_Nm",
    "saturated_time_s",
    "final_force_error_N",
    "realtime_factor",
)


def round_to_tick(value: float, period_s: float) -> float:
    """A time on the control grid as the nearest multiple of the period, printed digits cleaned (NaN stays)."""
    if not math.isfinite(value):
        return value
    return float(f"{round(value / period_s) * period_s:.12g}")


def metrics_table(rows: dict[str, dict[str, object]], keys: tuple[str, ...] = SUMMARY_METRICS) -> str:
    """A Markdown table of metrics, one column per run (``rows``: run name -> its metrics.json)."""
    names = list(rows)
    lines = ["| metric | " + " | ".join(md_cell(n) for n in names) + " |", "|---|" + "---|" * len(names)]
    for key in keys:
        metric = METRICS[key]
        cells = [metric.text(rows[name].get(key)) for name in names]
        lines.append(f"| {md_cell(metric.heading)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def settling_time(t: np.ndarray, error: np.ndarray, tolerance: float, window: tuple[float, float]) -> float:
    """First time in ``window`` after which ``error`` stays below ``tolerance`` until the window ends.

    NaN if the error is not below the tolerance at the end of the window (or the window is empty).
    """
    mask = (t >= window[0]) & (t < window[1])
    tw, ew = t[mask], error[mask]
    if len(tw) == 0 or not ew[-1] < tolerance:
        return math.nan
    above = np.nonzero(~(ew < tolerance))[0]
    return float(tw[0] if len(above) == 0 else tw[above[-1] + 1])


def feature_rms_error_px(s: np.ndarray, s_ref: np.ndarray) -> np.ndarray:
    """RMS over the points of the per-point pixel distance: sqrt(mean_i (Δu_i² + Δv_i²)) per sample."""
    d = np.asarray(s) - np.asarray(s_ref)
    return np.sqrt(2.0 * np.mean(d**2, axis=1))


def _window(t: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    return (t >= window[0]) & (t <= window[1])


def _max(x: np.ndarray) -> float:
    return float(np.max(x)) if len(x) else math.nan


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else math.nan


def along_track_error(t: np.ndarray, p_tool: np.ndarray, p_d: np.ndarray) -> np.ndarray:
    """(p_tool − p_d) · t̂ per sample [m], t̂ the unit direction of the desired velocity ṗ_d (central
    differences): positive when the tool is ahead of the desired point along the path, negative when it lags;
    0 where p_d does not move."""
    if len(t) < 2:
        return np.zeros(len(t))
    v = np.gradient(p_d, t, axis=0)
    speed = np.linalg.norm(v, axis=1)
    moving = speed > 1e-9
    out = np.zeros(len(t))
    out[moving] = np.einsum("ij,ij->i", p_tool[moving] - p_d[moving], v[moving]) / speed[moving]
    return out


def torque_total_variation(t: np.ndarray, tau: np.ndarray) -> float:
    """Σ_k ||τ_{k+1} - τ_k||₁ / (t_end - t_start) [Nm/s]: chattering as total variation per second."""
    if len(t) < 2:
        return math.nan
    return float(np.sum(np.abs(np.diff(tau, axis=0))) / (t[-1] - t[0]))


def saturated_time(t: np.ndarray, tau_cmd: np.ndarray, tau_min: np.ndarray, tau_max: np.ndarray) -> float:
    """Time [s] during which at least one joint's command lies outside its bounds: each control tick with a
    saturated command counts its interval to the next sample (the command is held over it; the last sample
    counts the median interval)."""
    if len(t) == 0:
        return math.nan
    outside = np.any((tau_cmd > tau_max) | (tau_cmd < tau_min), axis=1)
    dt = np.diff(t, append=t[-1] + (float(np.median(np.diff(t))) if len(t) > 1 else 0.0))
    return float(np.sum(dt[outside]))


def joint_limit_margin_rad(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Smallest distance of any joint to its URDF position limit over the run (negative: violated; NaN for no
    samples)."""
    if len(q) == 0:
        return math.nan
    return float(np.min(np.minimum(q - lower, upper - q)))


#: The metrics that need the run to cover the approach [0, hold_end_s], the steady window, the force phase.
APPROACH_METRICS = (
    "convergence_time_s",
    "convergence_time_10mm_s",
    "image_convergence_time_s",
    "convergence_time_x_s",
    "convergence_time_y_s",
    "convergence_time_z_s",
)
STEADY_METRICS = (
    "max_force_error_N",
    "rms_force_error_N",
    "max_tangential_error_m",
    "rms_tangential_error_m",
    "max_error_vs_reference_m",
    "mean_along_track_error_m",
    "rms_tangential_force_N",
    "min_normal_force_N",
    "mean_feature_age_s",
    "torque_total_variation_Nm_per_s",
    "torque_power_above_50Hz_Nm2",
    "steady_window_start_s",
    "steady_window_end_s",
)
FORCE_PHASE_METRICS = ("final_force_error_N", "force_convergence_time_s", "contact_lost_s")
#: Key of metrics.json: metric -> why it is null (the run does not cover its window).
NOT_COVERED_KEY = "not_covered"


def uncovered_metrics(
    t_end_s: float, config: Config, steady_window: tuple[float, float] = STEADY_WINDOW_S
) -> dict[str, str]:
    """Metric -> the reason it has no value, for the metrics whose window a run ending at ``t_end_s`` misses.

    A time-to-converge over the approach [0, hold_end_s] needs the whole approach; the steady-window metrics need
    the run to reach into the window (its end is clipped to the run); the force-phase metrics need the force
    command to have started.  Not covered is not the same as "not reached" (NaN: covered, never converged).
    """
    half_tick = 0.5 * config.control.period_s
    out: dict[str, str] = {}
    approach_end = config.trajectory.hold_end_s
    if t_end_s < approach_end - half_tick:
        reason = f"the run ends at {t_end_s:g} s, before the approach window [0, {approach_end:g}] s ends"
        out.update(dict.fromkeys(APPROACH_METRICS, reason))
    if t_end_s <= steady_window[0] + half_tick:
        reason = f"the run ends at {t_end_s:g} s, before the steady window starts at {steady_window[0]:g} s"
        out.update(dict.fromkeys(STEADY_METRICS, reason))
    force_start = config.trajectory.force_start_s
    if t_end_s <= force_start + half_tick:
        reason = f"the run ends at {t_end_s:g} s, before the force command starts at {force_start:g} s"
        out.update(dict.fromkeys(FORCE_PHASE_METRICS, reason))
    return out


def compute_metrics(
    ts: dict[str, np.ndarray],
    config: Config,
    steady_window: tuple[float, float] = STEADY_WINDOW_S,
) -> dict[str, object]:
    """The metrics of ``vsadmit run``'s metrics.json (without the run statistics).

    A metric whose window the run does not cover is None, and ``metrics[NOT_COVERED_KEY]`` says why
    (:func:`uncovered_metrics`); NaN means covered but not reached (a settling time that never settles).
    """
    t = ts["t"]
    approach = (0.0, config.trajectory.hold_end_s)
    e_pos = np.linalg.norm(ts["p_tool"] - ts["p_d"], axis=1)
    e_img = feature_rms_error_px(ts["s_true"], ts["s_d"])
    w = _window(t, steady_window)
    n = np.array(SURFACE_NORMAL_W)
    d = ts["p_tool"] - ts["p_d"]
    tangential = np.linalg.norm(d - np.outer(d @ n, n), axis=1)
    f_err = ts["F_n"] - ts["F_d"]
    sat = config.saturation
    nj = ts["tau_cmd"].shape[1]
    lo = np.asarray(sat.tau_min_Nm) if sat.enabled else np.full(nj, -np.inf)
    hi = np.asarray(sat.tau_max_Nm) if sat.enabled else np.full(nj, np.inf)
    metrics = {
        "convergence_time_s": settling_time(t, e_pos, POSITION_TOLERANCE_M, approach),
        # The paper does not define its criterion; a looser one shows how much the tolerance matters.
        "convergence_time_10mm_s": settling_time(t, e_pos, 10 * POSITION_TOLERANCE_M, approach),
        "image_convergence_time_s": settling_time(t, e_img, IMAGE_TOLERANCE_PX, approach),
        **{
            f"convergence_time_{axis}_s": settling_time(t, np.abs(d[:, j]), POSITION_TOLERANCE_M, approach)
            for j, axis in enumerate("xyz")
        },
        "max_force_error_N": _max(np.abs(f_err[w])),
        "rms_force_error_N": _rms(f_err[w]),
        "max_tangential_error_m": _max(tangential[w]),
        "rms_tangential_error_m": _rms(tangential[w]),
        "max_error_vs_reference_m": _max(np.linalg.norm(ts["p_tool"][w] - ts["p_r"][w], axis=1)),
        "mean_along_track_error_m": float(np.mean(along_track_error(t, ts["p_tool"], ts["p_d"])[w]))
        if w.any() else math.nan,
        "rms_tangential_force_N": _rms(ts["F_t"][w]) if "F_t" in ts else math.nan,
        "min_normal_force_N": float(np.min(ts["F_n"][w])) if w.any() else math.nan,
        "contact_lost_s": contact_lost_time(t, ts["F_n"], config.trajectory.force_start_s),
        "torque_total_variation_Nm_per_s": torque_total_variation(t[w], ts["tau_cmd"][w]) if w.sum() > 1 else math.nan,
        "max_abs_torque_Nm": float(np.max(np.abs(ts["tau_cmd"]))),
        "saturated_time_s": saturated_time(t, ts["tau_cmd"], lo, hi),
        "max_normal_force_N": float(np.max(ts["F_n"])),
        "max_normal_force_time_s": float(t[int(np.argmax(ts["F_n"]))]),
        # The age of what the controller acted on (the sensor's delivery rule), not latency + T_cam/2 + T_ctrl.
        "mean_feature_age_s": float(np.mean(ts["feature_age_s"][w])) if "feature_age_s" in ts and w.any()
        else math.nan,
        "final_force_error_N": float(abs(f_err[-1])),
        "force_convergence_time_s": force_convergence_time(
            t, ts["F_n"], ts["F_d"], config.trajectory.force_start_s, config.trajectory.force_N
        ),
        "torque_power_above_50Hz_Nm2": torque_power_above(t[w], ts["tau_cmd"][w]) if w.sum() > 3 else math.nan,
        "steady_window_start_s": float(steady_window[0]),
        "steady_window_end_s": float(min(steady_window[1], t[-1])),
    }
    T = config.control.period_s
    metrics = {k: round_to_tick(v, T) if METRICS[k].on_tick else v for k, v in metrics.items()}
    uncovered = uncovered_metrics(float(t[-1]), config, steady_window)
    out: dict[str, object] = {k: (None if k in uncovered else v) for k, v in metrics.items()}
    out[NOT_COVERED_KEY] = uncovered
    return out


FORCE_TOLERANCE_FRACTION = 0.05
CHATTER_CUTOFF_HZ = 50.0


def torque_power_above(t: np.ndarray, tau: np.ndarray, cutoff_hz: float = CHATTER_CUTOFF_HZ) -> float:
    """Chattering as spectral power: Σ_j mean_t τ_j,hp(t)² [Nm²], τ_hp the part of τ above ``cutoff_hz``.

    Computed with the FFT of each joint's torque on the (uniform) sample grid; by Parseval it is the
    mean-square of the high-pass-filtered torque, summed over joints.
    """
    if len(t) < 4:
        return math.nan
    dt = float(np.median(np.diff(t)))
    X = np.fft.rfft(tau - tau.mean(axis=0), axis=0)
    f = np.fft.rfftfreq(len(t), dt)
    X[f <= cutoff_hz] = 0.0
    hp = np.fft.irfft(X, n=len(t), axis=0)
    return float(np.sum(np.mean(hp**2, axis=0)))


#: A normal force at or below this is "out of contact" (the payload-compensated reading of a free tool is 0 to
#: rounding; 1 mN is 0.1 µm of penetration at 1e4 N/m).
CONTACT_FORCE_THRESHOLD_N = 1e-3


def contact_lost_time(t: np.ndarray, F_n: np.ndarray, start_s: float) -> float:
    """Time [s] with F_n <= CONTACT_FORCE_THRESHOLD_N (the tool off the surface) after the first sample above it
    at or after ``start_s`` (the force command), each sample counting its interval to the next; 0 if contact is
    never made (then the force metrics say so)."""
    touched = np.nonzero((t >= start_s) & (F_n > CONTACT_FORCE_THRESHOLD_N))[0]
    if len(touched) == 0 or len(t) < 2:
        return 0.0
    dt = np.diff(t, append=t[-1])
    k = touched[0]
    return float(np.sum(dt[k:][F_n[k:] <= CONTACT_FORCE_THRESHOLD_N]))


def force_convergence_time(t: np.ndarray, F: np.ndarray, F_d: np.ndarray, start_s: float, F_cmd: float) -> float:
    """Time after the force command starts until |F - F_d| stays below 5 % of the command [s]."""
    err = np.abs(F - F_d)
    settle = settling_time(t, err, FORCE_TOLERANCE_FRACTION * F_cmd, (start_s, float(t[-1]) + 1.0))
    return settle - start_s if math.isfinite(settle) else math.nan
