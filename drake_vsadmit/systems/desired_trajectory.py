"""DesiredTrajectory: the task of Section 5.2 as signals of time."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, Context, LeafSystem, ValueProducer

from drake_vsadmit.config import TrajectoryConfig
from drake_vsadmit.geometry.camera import PinholeIntrinsics
from drake_vsadmit.geometry.trajectory import desired_force
from drake_vsadmit.model import kernels
from drake_vsadmit.model.laws import pack_path


class DesiredTrajectory(LeafSystem):
    """The desired tool path, force command and desired image features, as functions of time.

    .. pydrake_system::

        name: DesiredTrajectory
        output_ports:
        - p_d
        - p_d_dot
        - p_d_ddot
        - F_d
        - s_d
        - s_d_dot
        - s_d_ddot
        - Z_d

    p_d, ṗ_d, p̈_d (3 each; m, m/s, m/s², world): eqs. (52)-(53) with the hold between them
    (:func:`drake_vsadmit.geometry.trajectory.desired_tool_position`).  F_d (1, N): 0 before the force
    start, the command after.  s_d, ṡ_d, s̈_d (2N each; px, px/s, px/s²) and Z_d (N, m): the projections
    of the world features seen from the desired camera pose, which is the tool pose (p_d, R_WT) composed
    with the fixed camera mount X_TC; the tool orientation R_WT is held constant (docs/modelling.md, 'Orientation').

    Args:
        cfg: the trajectory parameters.
        R_WT: tool orientation held along the task (3 x 3).
        X_TC: camera pose in the tool-tip frame.
        p_WA: world feature points (N x 3, m).
        intrinsics: the camera's pinhole parameters.
    """

    def __init__(
        self,
        *,
        cfg: TrajectoryConfig,
        R_WT: np.ndarray,
        X_TC: RigidTransform,
        p_WA: np.ndarray,
        intrinsics: PinholeIntrinsics,
    ):
        super().__init__()
        self._cfg = cfg
        self._R_WT = np.asarray(R_WT, dtype=float)
        self._R_WC = self._R_WT @ X_TC.rotation().matrix()
        self._p_TC_W = self._R_WT @ X_TC.translation()
        self._p_WA = np.ascontiguousarray(np.asarray(p_WA, dtype=float).reshape(-1, 3))
        self._intr = intrinsics
        m = 2 * len(self._p_WA)
        # desired_tool_position and features_of_translating_camera, compiled; their parameters packed once.
        self._path = pack_path(cfg)
        self._camera = (intrinsics.focal_length_px, intrinsics.cx_px, intrinsics.cy_px)
        # The outputs are a function of time alone: one cache entry, computed once per time and sliced by the
        # ports, holds [p_d; ṗ_d; p̈_d; s_d; ṡ_d; s̈_d; Z_d].
        ends = np.cumsum([0, 3, 3, 3, m, m, m, m // 2])
        self._slices = [slice(int(a), int(b)) for a, b in zip(ends[:-1], ends[1:], strict=True)]
        size = int(ends[-1])
        self._values = self.DeclareCacheEntry(
            "desired values [p_d; p_d_dot; p_d_ddot; s_d; s_d_dot; s_d_ddot; Z_d]",
            ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(size)), calc=self._calc_values),
            prerequisites_of_calc={self.time_ticket()},
        )
        deps = {self._values.ticket()}
        for i, name in enumerate(("p_d", "p_d_dot", "p_d_ddot")):
            self.DeclareVectorOutputPort(name, 3, self._make_calc(i), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("F_d", 1, self._calc_force, prerequisites_of_calc={self.time_ticket()})
        for i, name in enumerate(("s_d", "s_d_dot", "s_d_ddot")):
            self.DeclareVectorOutputPort(name, m, self._make_calc(3 + i), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("Z_d", m // 2, self._make_calc(6), prerequisites_of_calc=deps)

    @property
    def R_WC(self) -> np.ndarray:
        """The camera orientation held along the task."""
        return self._R_WC

    def _fill(self, t: float, out: np.ndarray) -> None:
        """[p_d; ṗ_d; p̈_d; s_d; ṡ_d; s̈_d; Z_d] at time t into ``out`` (a pure function of t)."""
        p, v, a, s, sd, sdd, Z = (out[rows] for rows in self._slices)
        kernels.desired_tool_position(t, self._path, p, v, a)
        kernels.translating_camera_features(self._R_WC, p + self._p_TC_W, v, a, self._p_WA, *self._camera, s, sd,
                                            sdd, Z)  # fmt: skip

    def _calc_values(self, context: Context, value: AbstractValue) -> None:
        self._fill(context.get_time(), value.get_mutable_value())

    def features_at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """s_d, ṡ_d, s̈_d, Z_d at time t (what the ports output)."""
        out = np.zeros(self._slices[-1].stop)
        self._fill(float(t), out)
        return tuple(out[rows].copy() for rows in self._slices[3:])

    def _make_calc(self, i: int):
        rows = self._slices[i]

        def calc(context: Context, output: BasicVector) -> None:
            output.SetFromVector(self._values.Eval(context)[rows])

        return calc

    def _calc_force(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, desired_force(context.get_time(), self._cfg))
