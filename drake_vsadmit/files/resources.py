"""The data files that ship with drake_vsadmit: the arm URDFs (``urdf/``) and the case files (``cases/``).

Both folders live at the top level of the repository.  ``pyproject.toml`` maps them into the wheel as
``drake_vsadmit/_data/urdf`` and ``drake_vsadmit/_data/cases`` (package data), and this module finds them
through :func:`importlib.resources.files` of the ``drake_vsadmit`` package:

- a normal (wheel) install: ``<site-packages>/drake_vsadmit/_data/<folder>``;
- a source checkout, used directly or through the editable install (``pip install -e .``), where the package
  is the checkout's ``drake_vsadmit/``: the folder beside it, ``<checkout>/<folder>``.  (Setuptools' editable
  finder cannot import a package-dir mapped subpackage that has no ``__init__.py``, so the editable install
  reads the folders in place, which also shows edits to them at once.)

The resources must be files on disk (pip installs wheels unpacked); a zipped install is refused with a clear
message.  This module imports nothing of drake_vsadmit: it raises FileNotFoundError, and
:mod:`drake_vsadmit.config` and :mod:`drake_vsadmit.model.robot` turn that into their ConfigError.
"""

from importlib.resources import files
from pathlib import Path

_PACKAGE = "drake_vsadmit"
URDF = "urdf"
CASES = "cases"
CASE_SUFFIX = ".yaml"


def _candidates(folder: str) -> list[Path]:
    """Where ``folder`` may be, in order: the wheel's package data, then the source checkout's top level."""
    root = files(_PACKAGE)
    if not isinstance(root, Path):
        raise FileNotFoundError(
            f"the {_PACKAGE} package is not a folder on disk ({root!r}); install it unpacked (pip install) to use "
            f"its {folder}/ files"
        )
    candidates = [root / "_data" / folder]
    if (root.parent / "pyproject.toml").is_file():  # a checkout: drake_vsadmit/ beside pyproject.toml
        candidates.append(root.parent / folder)
    return candidates


def data_dir(folder: str) -> Path:
    """The shipped folder ``folder`` ("urdf" or "cases").  If none exists (a broken install), the first place
    looked at is returned, so that a lookup in it fails naming that place; nothing is raised here."""
    candidates = _candidates(folder)
    return next((p for p in candidates if p.is_dir()), candidates[0])


def urdf_dir() -> Path:
    return data_dir(URDF)


def cases_dir() -> Path:
    return data_dir(CASES)


def _file(folder: str, name: str) -> Path:
    directory = data_dir(folder)
    if not name or Path(name).is_absolute():
        raise ValueError(f"{name!r} is not the name of a file in the shipped {folder}/ folder")
    path = directory / name
    if not path.is_file():
        where = "" if directory.is_dir() else " (that folder does not exist: is drake_vsadmit installed with its data?)"
        raise FileNotFoundError(f"no file {name!r} in {directory}{where}")
    return path


def urdf_path(name: str) -> Path:
    """Path of a shipped URDF, e.g. ``urdf_path("sd7_700.urdf")``; FileNotFoundError if there is none."""
    return _file(URDF, name)


def urdf_names() -> list[str]:
    """File names of the shipped URDFs, sorted."""
    directory = urdf_dir()
    return sorted(p.name for p in directory.glob("*.urdf")) if directory.is_dir() else []


def case_names() -> list[str]:
    """Names of the shipped cases (file stems: "case1", ...), sorted."""
    directory = cases_dir()
    return sorted(p.stem for p in directory.glob(f"*{CASE_SUFFIX}")) if directory.is_dir() else []


def case_file(name: str) -> Path:
    """Path of a shipped case file by name, ``"case1"`` or ``"case1.yaml"``; FileNotFoundError naming the
    shipped cases if there is no such case."""
    filename = name if name.endswith(CASE_SUFFIX) else f"{name}{CASE_SUFFIX}"
    try:
        return _file(CASES, filename)
    except FileNotFoundError as e:
        raise FileNotFoundError(f"{e}; shipped cases: {case_names()}") from e
