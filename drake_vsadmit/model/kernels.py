"""The per-tick mathematics of the blocks: compiled when the extension was built, the numpy references otherwise.

The blocks call ``kernels.<name>(...)``; the name is bound, on first use, to one of two implementations with the
same signatures (outputs written into arrays the caller allocated once):

- ``compiled``: the extension ``drake_vsadmit.model._kernels`` (C, ``_kernels.c``), built by ``pip install .``
  when a C compiler is there.  No allocation and no numpy dispatch per call; matrix products are the BLAS calls
  of ``scipy.linalg.cython_blas`` (dgemm, dgemv, ddot) that numpy's ``@`` makes for operands of the same memory
  layout; compiled without fused multiply-adds.
- ``reference``: :mod:`drake_vsadmit.model.reference_kernels`, composed of the tested numpy functions
  (:mod:`drake_vsadmit.geometry.camera`, :mod:`drake_vsadmit.model.laws`, ...).

Both perform the same floating-point operations in the same order, so a simulation gives the same numbers to the
last bit on either (``tests/model/test_kernels.py`` checks each kernel, ``make test`` the regression runs on
both); the compiled form is faster (docs/performance.md).  Its products go through SciPy's BLAS, numpy's through
numpy's own build: loading it checks that the two round alike here (:data:`BLAS_KERNELS`).  The environment
variable ``DRAKE_VSADMIT_KERNELS`` chooses: ``compiled`` (an error if it is not built or cannot be loaded),
``reference``, or unset / ``auto`` (compiled if it can be loaded, else the references, said once per process on
stderr).  The linear solves are numpy's own LAPACK gufuncs on either path (:func:`solve`, :func:`lstsq`), bitwise
what ``np.linalg`` returns.
"""

from __future__ import annotations

import functools
import importlib
import os
import sys
from types import ModuleType

import numpy as np

from drake_vsadmit.config import ConfigError
from drake_vsadmit.model.laws import LAW_INTEGRAL, LAW_LEAKAGE, LAW_STATIC  # noqa: F401  (the codes kernels take)

#: The environment variable that chooses the implementation, and its values.
KERNELS_ENV = "DRAKE_VSADMIT_KERNELS"
CHOICES = ("auto", "compiled", "reference")
#: What both implementations define (tests/model/test_kernels.py checks that they do).
KERNEL_NAMES = (
    "adm_advance", "admittance_step", "all_finite", "camera_measure", "computed_torque", "contact_force",
    "desired_tool_position", "feature_kinematics", "interaction_matrix", "project_with_derivatives", "pvfc_vision",
    "reference_features", "saturate", "saturation_loss", "sliding_mode_law", "translating_camera_features",
    "update_gain",
)  # fmt: skip
_MODULES = {"compiled": "drake_vsadmit.model._kernels", "reference": "drake_vsadmit.model.reference_kernels"}


def implementation(name: str) -> ModuleType:
    """The module of one implementation, ``compiled`` or ``reference`` (ConfigError if the compiled one cannot be
    loaded), whatever the environment chooses: for tests and benchmarks that compare the two."""
    if name != "compiled":
        return importlib.import_module(_MODULES[name])
    try:
        return _load_compiled()
    except ImportError as e:
        raise ConfigError(
            f"{KERNELS_ENV}=compiled, but the compiled kernels cannot be loaded ({e}); reinstall with a C compiler "
            f"(pip install .) or choose {KERNELS_ENV}=reference"
        ) from None


#: The kernels whose products go through BLAS: checked against the references when the compiled form is loaded.
BLAS_KERNELS = ("feature_kinematics", "sliding_mode_law", "computed_torque", "contact_force", "admittance_step")


def disagreements(a: ModuleType, b: ModuleType, arguments: dict[str, tuple]) -> list[str]:
    """The kernels of ``arguments`` (name -> arguments) whose results or outputs differ, to the bit, between the
    implementations a and b (each run on its own copies of the arguments)."""
    differ = []
    for name, args in arguments.items():
        runs = []
        for impl in (a, b):
            copies = tuple(x.copy(order="K") if isinstance(x, np.ndarray) else x for x in args)
            runs.append((getattr(impl, name)(*copies), copies))
        (ra, ca), (rb, cb) = runs
        arrays = [(x, y) for x, y in zip(ca, cb, strict=True) if isinstance(x, np.ndarray)]
        if not (ra == rb and all(np.array_equal(x, y, equal_nan=True) for x, y in arrays)):
            differ.append(name)
    return differ


def _load_compiled() -> ModuleType:
    """The compiled module, refused (ImportError) if its BLAS rounds differently from numpy's on this machine:
    SciPy and NumPy ship separate OpenBLAS builds, and the bitwise promise needs them to agree."""
    compiled, reference = importlib.import_module(_MODULES["compiled"]), implementation("reference")
    examples = reference.example_arguments(np.random.default_rng(0))
    differ = disagreements(compiled, reference, {name: examples[name] for name in BLAS_KERNELS})
    if differ:
        raise ImportError(f"its {', '.join(differ)} round differently from numpy's here (SciPy's and NumPy's BLAS)")
    return compiled


@functools.cache
def _choose() -> ModuleType:
    """The implementation the environment asks for (read here only, once), bound to this module's names."""
    choice = os.environ.get(KERNELS_ENV, "").strip().lower() or "auto"
    if choice not in CHOICES:
        raise ConfigError(f"invalid {KERNELS_ENV}={choice!r}; allowed: {', '.join(CHOICES)}")
    if choice == "auto":
        try:
            module = _load_compiled()
        except ImportError as e:
            print(
                f"drake_vsadmit: the compiled kernels cannot be loaded ({e}); running on the numpy references (the "
                f"same results, slower). For the compiled form reinstall with a C compiler (pip install .); "
                f"{KERNELS_ENV}=reference says this is meant.",
                file=sys.stderr,
            )
            module = implementation("reference")
    else:
        module = implementation(choice)
    globals().update({name: getattr(module, name) for name in KERNEL_NAMES})
    return module


def backend() -> str:
    """``compiled`` or ``reference``: the implementation this process runs on."""
    return "compiled" if _choose().__name__ == _MODULES["compiled"] else "reference"


def __getattr__(name: str):
    if name in KERNEL_NAMES:
        return getattr(_choose(), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(KERNEL_NAMES))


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
    if not _choose().all_finite(x.reshape(-1)):
        return np.linalg.solve(A, b)
    return x


def lstsq(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.lstsq(A, b, rcond=None)[0]`` for a vector b, by the same LAPACK call (gelsd)."""
    if _lapack is None:
        return np.linalg.lstsq(A, b, rcond=None)[0]
    rcond = np.finfo(np.float64).eps * max(A.shape)
    x = _lapack.lstsq(A, b[:, None], rcond, signature="ddd->ddid")[0]
    if not _choose().all_finite(x.reshape(-1)):
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return x[:, 0]
