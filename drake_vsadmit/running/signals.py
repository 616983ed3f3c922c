"""The logged signals of a run: the one home of the time-series layout (``timeseries.npz``).

Every signal is logged at the control rate (1 kHz by default) by a Drake logger on a named output port;
:data:`SIGNALS` says for each key its unit, its shape per row and at which instant row k holds it.

**Sample instants.**  Drake's loggers publish at t_k *before* the discrete updates of the same instant.  So a
signal that is the *state* of a discrete block (sensor samples, controller outputs: everything computed in an
update) holds at row k the value that block computed at its last update before t_k ("computed at t_{k-1}":
for the 1 kHz blocks exactly t_{k-1}; a slower camera, e.g. 30 Hz, samples on its own clock n·T_cam, and row k
holds its last frame taken before t_k), while
the plant's state, the time-driven desired trajectory and the reference generator's outputs (computed from
its state and the desired trajectory at t_k) hold the value at t_k.  The first row (t = 0) of a
"t_{k-1}" signal holds the initialization value (the sensors sample at initialization, the controller holds
its start-up torque).  Readers that compare two signals (metrics, the stability check, replay) take this from
here rather than assuming one instant per row.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Row k holds the value at t_k.
AT_T_K = "t_k"
#: Row k holds the value computed at the update at t_{k-1} (row 0: the value set at initialization).
AT_T_K_MINUS_1 = "t_{k-1}"


@dataclass(frozen=True)
class Signal:
    """One time series: its key in ``timeseries.npz``, unit, row shape (n joints, m features, N points),
    sample instant and meaning."""

    key: str
    unit: str
    shape: str
    instant: str
    description: str


#: Every key of ``timeseries.npz``, in file order.
SIGNALS: tuple[Signal, ...] = (
    Signal("t", "s", "()", AT_T_K, "sample time t_k (control period apart)"),
    Signal("q", "rad", "(n,)", AT_T_K, "joint positions of the simulated arm"),
    Signal("v", "rad/s", "(n,)", AT_T_K, "joint velocities of the simulated arm"),
    Signal("tau_cmd", "Nm", "(n,)", AT_T_K_MINUS_1, "torque to the saturation (+ friction compensation; held)"),
    Signal("tau_applied", "Nm", "(n,)", AT_T_K_MINUS_1, "sat(tau_cmd) + tau_d, the torque the plant receives"),
    Signal("s", "px", "(m,)", AT_T_K_MINUS_1, "measured features [u1, v1, ..., uN, vN] (with pixel noise)"),
    Signal("s_true", "px", "(m,)", AT_T_K_MINUS_1, "noise-free projection of the world features"),
    Signal("Z", "m", "(N,)", AT_T_K_MINUS_1, "feature depths in the camera frame"),
    Signal("s_d", "px", "(m,)", AT_T_K, "desired features (projection from the desired camera pose)"),
    Signal("s_r", "px", "(m,)", AT_T_K, "reference features of the vision-admittance model"),
    Signal("F_n", "N", "()", AT_T_K_MINUS_1, "normal contact force, noise-free sample of the force sensor"),
    Signal("F_meas", "N", "()", AT_T_K_MINUS_1, "measured normal force (with sensor noise, bias, drift)"),
    Signal("F_t", "N", "()", AT_T_K_MINUS_1, "magnitude of the contact force along the plane (friction)"),
    Signal("force_valid", "1", "()", AT_T_K_MINUS_1, "1 when the force sensor delivered its sample, 0 in a dropout"),
    Signal("F_d", "N", "()", AT_T_K, "force command"),
    Signal("p_tool", "m", "(3,)", AT_T_K, "tool-tip position in world, forward kinematics of q"),
    Signal("p_d", "m", "(3,)", AT_T_K, "desired tool-tip position in world (eqs. 52-53)"),
    Signal("p_r", "m", "(3,)", AT_T_K, "reference tool-tip position p_d - e_p n of the admittance"),
    Signal("X_WC", "m", "(4, 4)", AT_T_K, "camera pose in world (homogeneous matrix), forward kinematics of q"),
    Signal("k", "px/s²", "(m,)", AT_T_K_MINUS_1, "adaptive gains after the update (NaN for PVFC)"),
    Signal("xi", "px", "(2m,)", AT_T_K_MINUS_1, "auxiliary-dynamics state [ξ′₁; ξ′₂] (zeros without the ADM)"),
    Signal("r", "px/s", "(m,)", AT_T_K_MINUS_1, "sliding variable r = ė_c + Λ e_c (NaN for PVFC)"),
    Signal("e_c", "px", "(m,)", AT_T_K_MINUS_1, "feature error the law drives to zero (e_c; s - s_d for PVFC)"),
    Signal("valid", "1", "(N,)", AT_T_K_MINUS_1, "1 where the feature was seen in the frame s holds, else 0"),
    Signal(
        "feature_age_s", "s", "()", AT_T_K,
        "age t_k - (time the held frame was taken) of the features the controller uses at t_k",
    ),  # fmt: skip
)

#: The keys of ``timeseries.npz`` in file order.
TIMESERIES_KEYS: tuple[str, ...] = tuple(s.key for s in SIGNALS)
#: Signal by key.
SIGNAL: dict[str, Signal] = {s.key: s for s in SIGNALS}
#: Signals logged as something else and converted after the run: the feature age is logged as the held frame's
#: time (a state of the camera) and converted to t - frame time.
LOGGED_AS_FRAME_TIME = ("feature_age_s",)
#: Signals that no logger records: computed from the logged q by forward kinematics after the run.
KINEMATIC_KEYS = ("p_tool", "X_WC")
#: Signals a block may not have -> (the value a run stores for them then, row width as a multiple of the number
#: of features m): the ADM state is identically zero without the ADM; k and r are undefined (NaN) for a law
#: without a sliding variable; a camera without a validity output sees every feature.
MISSING_FILL: dict[str, tuple[float, float]] = {
    "xi": (0.0, 2.0),
    "k": (float("nan"), 1.0),
    "r": (float("nan"), 1.0),
    "valid": (1.0, 0.5),
}
