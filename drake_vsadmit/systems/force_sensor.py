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
from drake_vsadmit.model.noise import FORCE_STREAM, SeededNoise, tick_index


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

    The inputs are a MultibodyPlant's ports of the same names.  The weld ``joint_index`` joins the flange
    (parent) to the tool (child body T); its reaction F_TJc on the tool is what a real wrist sensor
    measures.  Like a calibrated sensor with a known payload, the block removes the tool's own weight and
    inertia (mass m, centre of mass p_TcmT): the contact force on the tool is
    f_contact = m (a_WTcm - g) - f_reaction, and F_n = n · f_contact with n the plane normal
    (docs/modelling.md, 'Force sign': e_f = F_d - F_n, the reaction of eq. 1's F_e).  Sampled every ``period_s``
    and held; ``F_meas`` = F_n + sigma N(0, 1) from (seed, tick), ``F_n`` is the noise-free sample (for logs).
    ``F_t`` [N] is the magnitude of the contact force's part along the plane (friction), noise-free, for logs.

    Faults (``faults``, a :class:`~drake_vsadmit.model.faults.ForceFaults`): ``F_meas`` gains bias + drift t (an
    uncalibrated, drifting sensor; ``F_n`` stays the truth), and inside a dropout window the sensor delivers no
    sample: ``F_meas`` holds its last value and ``force_valid`` is 0.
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
        self.DeclareStateOutputPort("F_meas", self._meas)
        self.DeclareStateOutputPort("F_n", self._true)
        self.DeclareStateOutputPort("F_t", self._tangential)
        self.DeclareStateOutputPort("force_valid", self._valid)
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
        F_meas = F
        if self._sigma > 0.0:
            F_meas = F + self._sigma * self._noise.sample(tick_index(context.get_time(), self._period))[0]
        buf = self._F_buf
        faults = self._faults
        if faults.any:
            t = context.get_time()
            if in_any_window(t, faults.dropouts_s):
                discrete_state.set_value(self._valid, np.zeros(1))  # F_meas holds its last value
            else:
                buf[0] = F_meas + force_offset_N(t, faults.bias_N, faults.drift_N_per_s)
                discrete_state.set_value(self._meas, buf)
                discrete_state.set_value(self._valid, np.ones(1))
        else:
            buf[0] = F_meas
            discrete_state.set_value(self._meas, buf)
        buf[0] = F
        discrete_state.set_value(self._true, buf)
        buf[0] = F_t
        discrete_state.set_value(self._tangential, buf)
