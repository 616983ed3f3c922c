"""Files written so that nothing is half-written: JSON made safe once, every write atomic.

Every file the package writes goes through here: the content is written to a temporary file in the same
folder and renamed over the target (``os.replace`` is atomic on POSIX and Windows), so a reader, or a run
interrupted midway, sees either the old file or the new one, never a truncated one.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np


def json_safe(x: object) -> object:
    """Plain JSON data: dataclasses become dicts, arrays lists, numpy scalars Python ones, and non-finite
    floats (NaN, ±inf) ``None`` (JSON has no NaN)."""
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return {f.name: json_safe(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, dict):
        return {str(k): json_safe(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return [json_safe(v) for v in x.tolist()]
    if isinstance(x, (list, tuple)):
        return [json_safe(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, Path):
        return str(x)
    return x


def write_atomic(path: Path | str, write: Callable[[IO[bytes]], None]) -> Path:
    """Call ``write(f)`` on a temporary binary file beside ``path``, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    # mkstemp makes the file private (0600); a result file gets the permissions any new file would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(e, OSError) and e.filename is None:  # a failed write() (ENOSPC, EIO) names no file: name it
            raise OSError(e.errno, e.strerror or str(e), str(path)) from e
        raise
    return path


def write_text_atomic(path: Path | str, text: str) -> Path:
    """``path.write_text(text)``, atomically (UTF-8)."""
    return write_atomic(path, lambda f: f.write(text.encode("utf-8")))


def write_json_atomic(path: Path | str, data: object, indent: int | None = 2) -> Path:
    """``data`` made :func:`json_safe`, as JSON with a final newline, atomically."""
    return write_text_atomic(path, json.dumps(json_safe(data), indent=indent, allow_nan=False) + "\n")


def savez_atomic(path: Path | str, arrays: dict[str, np.ndarray]) -> Path:
    """``numpy.savez_compressed(path, **arrays)``, atomically."""
    return write_atomic(path, lambda f: np.savez_compressed(f, **arrays))
