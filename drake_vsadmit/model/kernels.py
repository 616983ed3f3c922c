"""The per-tick mathematics of the blocks, compiled (C, ``drake_vsadmit/model/_kernels.c``): the same arithmetic as
the numpy functions, without numpy's per-call overhead on 3- to 8-element arrays.

Each kernel mirrors a numpy function that stays the tested reference (``tests/test_kernels.py`` compares the
two for exact equality): :mod:`drake_vsadmit.geometry.camera`, :mod:`drake_vsadmit.geometry.trajectory`,
``ArmModel.evaluate``, the control laws of :mod:`drake_vsadmit.systems.ltasmc` and
:mod:`drake_vsadmit.systems.pvfc`, the force sensor, the auxiliary dynamics and the saturation.  They perform the
same floating-point operations in the same order (compiled without fused multiply-adds), and every matrix
product is the BLAS call (dgemm, dgemv or ddot of ``scipy.linalg.cython_blas``) that numba's ``np.dot`` makes for
operands of that memory layout, which gives numpy's ``@``'s bits: a simulation gives the same numbers to the
last bit.  The linear solves are not compiled: the blocks call numpy's own LAPACK gufuncs (:func:`solve`,
:func:`lstsq`), bitwise what ``np.linalg`` returns.

Kernels write into arrays the caller allocated once (no per-tick allocation, no boxing of results) and check
their arguments: float64, contiguous, the layout each one names (row-major C, or column-major F as pydrake
returns Eigen matrices), outputs writable; a mismatch raises TypeError naming the argument.  The extension is
built when the package is installed (``setup.py``; gcc and numpy's headers): nothing is compiled at run time.
The kernels were numba functions before (issue 8); C replaced them because numba's runtime (LLVM) added about
150 MB to every process and 15-50 s of compilation to the first run after an install.
"""

from __future__ import annotations

import numpy as np

from drake_vsadmit.model._kernels import (  # noqa: F401  (re-exported: the blocks call drake_vsadmit.model.kernels.<name>)
    LAW_INTEGRAL,
    LAW_LEAKAGE,
    LAW_STATIC,
    adm_advance,
    admittance_step,
    all_finite,
    camera_measure,
    computed_torque,
    contact_force,
    desired_tool_position,
    feature_kinematics,
    interaction_matrix,
    project_with_derivatives,
    pvfc_vision,
    reference_features,
    saturate,
    saturation_loss,
    sliding_mode_law,
    translating_camera_features,
    update_gain,
)

try:  # numpy's own LAPACK gufuncs: what np.linalg.solve / lstsq call, without their Python-side checks
    from numpy.linalg import _umath_linalg as _lapack
except ImportError:  # pragma: no cover - a numpy without the private module: the public functions
    _lapack = None

# ----------------------------------------------------------------------------------------------------------
# Linear algebra: numpy's gufuncs (bitwise np.linalg), checked like np.linalg


def solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(A, b)`` for a square A and a vector or matrix b, by the same LAPACK call.

    A singular A gives what ``np.linalg.solve`` gives (LinAlgError): a non-finite result of the gufunc is
    handed to the public function to raise or return.
    """
    if _lapack is None:
        return np.linalg.solve(A, b)
    x = (_lapack.solve1 if b.ndim == 1 else _lapack.solve)(A, b, signature="dd->d")
    if not all_finite(x.reshape(-1)):
        return np.linalg.solve(A, b)
    return x


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.lstsq(A, b, rcond=None)[0]`` for a vector b, by the same LAPACK call (gelsd)."""
    if _lapack is None:
        return np.linalg.lstsq(A, b, rcond=None)[0]
    rcond = np.finfo(np.float64).eps * max(A.shape)
    x = _lapack.lstsq(A, b[:, None], rcond, signature="ddd->ddid")[0]
    if not all_finite(x.reshape(-1)):
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return x[:, 0]
