"""Output paths checked before a command runs: a folder that can be written, a file in one; a ConfigError
naming the flag otherwise (exit code 2, nothing run)."""

from __future__ import annotations

from pathlib import Path

from drake_vsadmit.config import ConfigError


def output_folder(path: Path, flag: str, batch: bool = False) -> Path:
    """``path`` as an output folder: not a file, created if new, writable; ConfigError naming it otherwise.
    ``batch``: the folder of many runs (paper, compare, studies), so not the folder of one `vsadmit run`, whose
    files it would mix its own among."""
    from drake_vsadmit.running.run_folder import check_writable, is_run_folder  # noqa: PLC0415

    if path.exists() and not path.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: it is a file; allowed: a folder (new or existing)")
    if batch and path.is_dir() and is_run_folder(path):
        raise ConfigError(
            f"invalid {flag} {str(path)!r}: it is the folder of one `vsadmit run`; allowed: a new folder, or one "
            "this command wrote before"
        )
    return check_writable(path, flag)


def output_file(path: Path, flag: str) -> Path:
    """``path`` as an output file: not a folder, in a folder that can be written; ConfigError naming it otherwise."""
    if path.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: it is a folder; allowed: a file path")
    if path.parent.exists() and not path.parent.is_dir():
        raise ConfigError(f"invalid {flag} {str(path)!r}: {str(path.parent)!r} is a file, not a folder")
    output_folder(path.parent, flag)
    return path
