"""Configuration in and out of YAML: the shipped case files, loading a case over the paper's defaults (checked
against the schema, then by :meth:`Config.validate`), writing the resolved configuration, and dotted-path changes
(``--set``)."""

import copy
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from drake_vsadmit.config import schema as yaml_schema
from drake_vsadmit.config.case import Config
from drake_vsadmit.config.checks import ConfigError
from drake_vsadmit.files import resources

#: Folder of the shipped case files (the repository's ``cases/``; in a wheel install, its package data).
CASES_DIR = resources.cases_dir()


def case_path(case: str | int) -> Path:
    """Path of a shipped case file: ``1`` or ``"case1"`` -> ``cases/case1.yaml``; other strings are paths."""
    name = str(case)
    if not name.strip():
        raise ConfigError(f"invalid --case {name!r}: allowed: a case number (1, 2, 3), a case name or a YAML path")
    if name.isdigit():
        name = f"case{name}"
    try:
        return resources.case_file(f"{name}.yaml")  # exactly cases/<name>.yaml, as a file name
    except (FileNotFoundError, ValueError):
        pass
    path = Path(name)
    if path.exists():
        return path
    candidate = CASES_DIR / f"{name}.yaml"
    raise ConfigError(
        f"unknown case {case!r}: neither {candidate} nor {path} exists; shipped cases: {resources.case_names()}"
    )


#: The largest case file read [bytes]: a configuration is a few kB; a device such as /dev/zero never ends.
MAX_CASE_FILE_BYTES = 1 << 20


def _read_case_text(filename: str | Path) -> str:
    path = Path(filename)
    if path.is_dir():
        raise ConfigError(f"invalid configuration file {str(path)!r}: it is a directory; allowed: a YAML file")
    try:
        with path.open("rb") as f:
            data = f.read(MAX_CASE_FILE_BYTES + 1)
        if len(data) > MAX_CASE_FILE_BYTES:
            raise ConfigError(
                f"invalid configuration file {str(path)!r}: larger than {MAX_CASE_FILE_BYTES >> 20} MiB; allowed: a "
                "YAML file of a configuration"
            )
        return data.decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"invalid configuration file {str(path)!r}: no such file") from None
    except UnicodeDecodeError:
        raise ConfigError(f"invalid configuration file {str(path)!r}: not a text (UTF-8 YAML) file") from None
    except OSError as e:
        raise ConfigError(f"invalid configuration file {str(path)!r}: {e.strerror}") from None


def _load_typed(data: object, defaults: Config, where: str) -> Config:
    """Parsed YAML data over ``defaults``: checked against the schema first (one-line errors naming the dotted
    field), then loaded by Drake's ``yaml_load_typed``."""
    try:
        yaml_schema.check(data, Config)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid configuration{where}: {e}") from None
    if data is None or data == {}:
        return copy.deepcopy(defaults)
    try:
        return yaml_load_typed(schema=Config, data=yaml.safe_dump(data), defaults=defaults)
    except (RuntimeError, ValueError) as e:  # what the schema check could not foresee
        raise ConfigError(f"invalid configuration{where}: {str(e).splitlines()[0]}") from None


def load_config(filename: str | Path | None = None, data: str | None = None) -> Config:
    """Load a :class:`Config` from a YAML file or string over the paper's defaults, and validate it.

    Duplicate keys, unknown fields and values of the wrong type are refused with one line naming the field."""
    if filename is not None:
        text, where = _read_case_text(filename), f" in {filename}"
    else:
        text, where = (data or ""), ""
    try:
        parsed = yaml_schema.load_yaml(text)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid configuration{where}: {e}") from None
    return _load_typed(parsed, Config(), where).validate()


def dump_config(config: Config) -> str:
    """The resolved configuration as YAML (what ``vsadmit run`` writes to ``config.yaml``)."""
    return yaml_dump_typed(config)


def replace(config: Config, **changes: object) -> Config:
    """A copy of ``config`` with dotted-path changes, e.g. ``replace(c, **{"admittance.rho": 1.0})``, typed and
    validated like a YAML file (values may also be YAML text, as ``--set`` gives them)."""
    nested: dict = {}
    for dotted, value in changes.items():
        try:
            nested = yaml_schema.merge(nested, yaml_schema.nest(dotted, yaml_schema.plain(value)))
        except yaml_schema.SchemaError as e:
            raise ConfigError(f"invalid configuration: {e}") from None
    # yaml_load_typed starts from a deep copy of its defaults, so ``config`` itself is never changed.
    return _load_typed(nested, config, "").validate()


def parse_override(item: str) -> tuple[str, object]:
    """``KEY=VALUE`` of ``--set``: a dotted configuration key and a YAML value (typed by :func:`replace`)."""
    if "=" not in item:
        raise ConfigError(f"invalid --set {item!r}: expected KEY=VALUE (a dotted key, a YAML value)")
    key, value = item.split("=", 1)
    try:
        return key.strip(), yaml_schema.load_yaml(value)
    except yaml_schema.SchemaError as e:
        raise ConfigError(f"invalid --set {item!r}: {e}") from None


def resolve_config(case: str | int, changes: dict[str, object] | None = None, overrides: list[str] = ()) -> Config:
    """The configuration of a case (number, name or YAML path) with dotted-path changes and ``--set`` items."""
    config = load_config(case_path(case))
    all_changes = dict(changes or {})
    for item in overrides:
        key, value = parse_override(item)
        if key in all_changes:  # which of two values was meant is a guess: refused, not the last one taken
            raise ConfigError(
                f"invalid --set {item!r}: {key} is already set (by a flag such as --rho, --duration, --seed or "
                "--controller, or by an earlier --set); allowed: each field once"
            )
        all_changes[key] = value
    return replace(config, **all_changes) if all_changes else config
