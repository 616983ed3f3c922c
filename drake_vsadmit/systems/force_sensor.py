"""ForceSensor: the wrist force/torque sensor reduced to the normal force on the plane."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialAcceleration, SpatialForce, SpatialVelocity
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from drake_vsadmit.model import kernels
from drake_vsadmit.model.faults import ForceFaults, force_offset_N, in_any_window
from drake_vsadmit.model.laws import contact_force_W, contact_normal_force  # noqa: F401  (this sensor's law)
from drake_vsadmit.model.noise import FORCE_STREAM, FORCE_TANGENTIAL_STREAM, SeededNoise, tick_index


def plane_basis(n_W: np.ndarray) -> np.ndarray:
    """(2, 3): two orthonormal directions t1, t2 along the plane of unit normal n_W (t1 x t2 = n): the tangential
    axes of the sensor's reading.  For n = +z they are world x and y."""
    n = np.asarray(n_W, dtype=float) / np.linalg.norm(n_W)
    seed = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = seed - (seed @ n) * n
    t1 /= np.linalg.norm(t1)
    return np.array([t1, np.cross(n, t1)])


class ForceSensor(LeafSystem):
    """Normal contact force F_n >= 0 [N] that the tool presses on the plane, from a wrist weld's reaction.

    .. pydrake_system::

        name: ForceSensor
        input_ports:
        - reaction_forces
        - body_poses
        - body_spatial_velocities
        - body_spatial_accelerations
        output_ports:
        - F_meas
        - F_n
        - F_t
        - force_valid
        - f_t_meas_W

    The inputs are a MultibodyPlant's ports of the same names.  The weld ``joint_index`` joins the flange
    (parent) to the tool (child body T); its reaction F_TJc on the tool is what a real wrist sensor
    measures.  Like a calibrated sensor with a known payload, the block removes the tool's own weight and
    inertia (mass m, centre of mass p_TcmT): the contact force on the tool is
    f_contact = m (a_WTcm - g) - f_reaction, and F_n = n · f_contact with n the plane normal
    (docs/modelling.md, 'Force sign': e_f = F_d - F_n, the reaction of eq. 1's F_e).  Sampled every ``period_s``
    and held; ``F_meas`` = F_n + sigma N(0, 1) from (seed, tick), ``F_n`` is the noise-free sample (for logs).
    ``F_t`` [N] is the magnitude of the contact force's part along the plane (friction), noise-free, for logs.
    ``f_t_meas_W`` (3) [N, world] is what a 6-axis sensor reads along the plane: the tangential contact force
    f_t = f_contact - (n · f_contact) n plus sigma N(0, 1) on each tangential axis t1, t2 (:func:`plane_basis`;
    its own noise stream, so ``F_meas`` draws what it drew before) and the faults' bias + drift t on each of them;
    the paper's controllers do not read it (``control.friction_compensation: measured_wrench`` does).

    Faults (``faults``, a :class:`~drake_vsadmit.model.faults.ForceFaults`): ``F_meas`` gains bias + drift t (an
    uncalibrated, drifting sensor; ``F_n`` stays the truth), and inside a dropout window the sensor delivers no
    sample: ``F_meas`` holds its last value and ``force_valid`` is 0.

    Tare (``tare_window_s`` = (start, duration), None for off): the sensor sums its readings (``F_meas`` and
    ``f_t_meas_W``, bias and noise included) over the valid samples at t in [start, start + duration), and from
    the first valid sample at or after the window's end subtracts their mean from every
    reading, as an F/T pipeline zeroes its sensor in free motion.  The sums and the offsets are discrete state.
    Left over: the mean noise of the window (sigma / sqrt(samples)) and a drift's d (t - t_mid), t_mid the
    window's middle.
    """

    def __init__(
        self,
        *,
        joint_index: int,
        tool_body_index: int,
        tool_mass_kg: float,
        p_TTcm_T: np.ndarray,
        n_W: np.ndarray,
        period_s: float = 1e-3,
        noise_std_N: float = 0.0,
        seed: int = 0,
        gravity_W: np.ndarray = (0.0, 0.0, -9.81),
        faults: ForceFaults | None = None,
        tare_window_s: tuple[float, float] | None = None,
    ):
        super().__init__()
        if not period_s > 0:
            raise ValueError(f"ForceSensor: period_s must be > 0, got {period_s}")
        if not noise_std_N >= 0:
            raise ValueError(f"ForceSensor: noise_std_N must be >= 0, got {noise_std_N}")
        self._joint = int(joint_index)
        self._body = int(tool_body_index)
        self._mass = float(tool_mass_kg)
        self._p_TTcm_T = np.ascontiguousarray(p_TTcm_T, dtype=float)  # contiguous: what the kernels take
        n = np.asarray(n_W, dtype=float)
        self._n_W = n / np.linalg.norm(n)
        self._g_W = np.ascontiguousarray(gravity_W, dtype=float)
        self._period = float(period_s)
        self._sigma = float(noise_std_N)
        self._noise = SeededNoise(seed, FORCE_STREAM, 1)
        self._noise_t = SeededNoise(seed, FORCE_TANGENTIAL_STREAM, 2)
        self._basis = plane_basis(self._n_W)
        self._bias_dir = self._basis.sum(axis=0)  # the faults' bias on each tangential axis
        if tare_window_s is not None:
            start, duration = (float(x) for x in tare_window_s)
            if not (start >= 0 and duration > 0):
                raise ValueError(f"ForceSensor: tare_window_s needs start >= 0, duration > 0, got {tare_window_s}")
            tare_window_s = (start, duration)
        self._tare_window = tare_window_s
        self._F_buf = np.empty(1)
        self._reaction_port = self.DeclareAbstractInputPort("reaction_forces", AbstractValue.Make([SpatialForce()]))
        self._poses_port = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self._velocities_port = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()])
        )
        self._accelerations_port = self.DeclareAbstractInputPort(
            "body_spatial_accelerations", AbstractValue.Make([SpatialAcceleration()])
        )
        self._faults = faults or ForceFaults()
        self._f_buf = np.empty(3)
        self._meas = self.DeclareDiscreteState(1)
        self._true = self.DeclareDiscreteState(1)
        self._tangential = self.DeclareDiscreteState(1)
        self._valid = self.DeclareDiscreteState(np.ones(1))
        self._t_meas = self.DeclareDiscreteState(3)
        # [sum F_meas, sum f_t_meas_W (3), samples, done (0/1), offset F_meas, offset f_t_meas_W (3)]
        self._tare = self.DeclareDiscreteState(10) if tare_window_s is not None else None
        self.DeclareStateOutputPort("F_meas", self._meas)
        self.DeclareStateOutputPort("F_n", self._true)
        self.DeclareStateOutputPort("F_t", self._tangential)
        self.DeclareStateOutputPort("force_valid", self._valid)
        self.DeclareStateOutputPort("f_t_meas_W", self._t_meas)
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._sample)
        self.DeclareInitializationDiscreteUpdateEvent(self._sample)

    def _tool_inputs(self, context: Context) -> tuple:
        """The four plant inputs reduced to what the kernels take: X_WT (3 x 4), the weld's reaction force,
        p_TTcm_T, ω_WT, A_WT ([α; a]), m, g.  Each Eval converts a whole per-body list to Python, so
        the ports are read once per sample, shared by F_n and F_t."""
        F_TJc_Jc = self._reaction_port.Eval(context)[self._joint]
        X_WT = self._poses_port.Eval(context)[self._body]
        V_WT = self._velocities_port.Eval(context)[self._body]
        A_WT = self._accelerations_port.Eval(context)[self._body]
        # The weld's child frame Jc coincides with the tool body frame T for URDF fixed joints; the force
        # part of a spatial force is the same at every point, only its frame matters.
        return (X_WT.GetAsMatrix34(), F_TJc_Jc.translational(), self._p_TTcm_T, V_WT.rotational(), A_WT.get_coeffs(),
                self._mass, self._g_W)  # fmt: skip

    def normal_force(self, context: Context) -> float:
        """F_n [N] at the context's time, noise-free (the payload-compensated reaction along n):
        contact_normal_force, compiled."""
        return self._read(context)[0]

    def tangential_force_W(self, context: Context) -> np.ndarray:
        """f_contact - (n · f_contact) n [N, world] at the context's time, noise-free (what ``f_t_meas_W``
        samples)."""
        F = self._read(context)[0]
        return self._f_buf - F * self._n_W

    def _read(self, context: Context) -> tuple[float, float]:
        """F_n and F_t from one contact-force evaluation (the four plant inputs read once)."""
        f = self._f_buf
        F = kernels.contact_force(*self._tool_inputs(context), self._n_W, f)
        n = self._n_W
        fn = n[0] * f[0] + n[1] * f[1] + n[2] * f[2]
        return F, math.sqrt(max(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - fn * fn, 0.0))

    def _sample(self, context: Context, discrete_state: DiscreteValues) -> None:
        F, F_t = self._read(context)
        if not np.isfinite(F):
            raise RuntimeError(f"ForceSensor: non-finite force {F} at t = {context.get_time():.4f} s")
        f_t = self._f_buf - F * self._n_W
        F_meas = F
        if self._sigma > 0.0:
            k = tick_index(context.get_time(), self._period)
            F_meas = F + self._sigma * self._noise.sample(k)[0]
            f_t = f_t + self._sigma * (self._noise_t.sample(k) @ self._basis)
        buf = self._F_buf
        faults = self._faults
        if faults.any or self._tare is not None:
            t = context.get_time()
            if in_any_window(t, faults.dropouts_s):
                discrete_state.set_value(self._valid, np.zeros(1))  # F_meas and f_t_meas_W hold their last values
            else:
                if faults.any:
                    offset = force_offset_N(t, faults.bias_N, faults.drift_N_per_s)
                    F_meas = F_meas + offset
                    f_t = f_t + offset * self._bias_dir
                if self._tare is not None:
                    F_meas, f_t = self._apply_tare(context, discrete_state, t, F_meas, f_t)
                buf[0] = F_meas
                discrete_state.set_value(self._meas, buf)
                discrete_state.set_value(self._t_meas, f_t)
                discrete_state.set_value(self._valid, np.ones(1))
        else:
            buf[0] = F_meas
            discrete_state.set_value(self._meas, buf)
            discrete_state.set_value(self._t_meas, f_t)
        buf[0] = F
        discrete_state.set_value(self._true, buf)
        buf[0] = F_t
        discrete_state.set_value(self._tangential, buf)

    def _apply_tare(
        self, context: Context, discrete_state: DiscreteValues, t: float, F_meas: float, f_t: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """Sum the readings inside the tare window; from its end on, subtract their mean (the state holds both)."""
        tare = context.get_discrete_state(self._tare).value().copy()
        start, duration = self._tare_window
        half_tick = 0.5 * self._period
        if tare[5] > 0.5:  # tared
            return F_meas - tare[6], f_t - tare[7:10]
        if start - half_tick <= t < start + duration - half_tick:
            tare[0] += F_meas
            tare[1:4] += f_t
            tare[4] += 1.0
            discrete_state.set_value(self._tare, tare)
            return F_meas, f_t
        if t >= start + duration - half_tick and tare[4] > 0:
            tare[5] = 1.0
            tare[6] = tare[0] / tare[4]
            tare[7:10] = tare[1:4] / tare[4]
            discrete_state.set_value(self._tare, tare)
            return F_meas - tare[6], f_t - tare[7:10]
        return F_meas, f_t
