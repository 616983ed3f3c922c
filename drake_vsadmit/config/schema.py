"""Strict reading of configuration YAML against the typed schema, with messages that name the dotted field.

``pydrake.common.yaml.yaml_load_typed`` does the loading; this module checks the YAML first, so that every way
into a configuration (a case file, ``--set``, a saved run's config.yaml) is refused with one line naming the
field, the value and what is allowed, instead of a message about ``'_'`` or a Python traceback:

- duplicate keys in a mapping are an error (YAML itself would keep the last one silently);
- unknown fields are an error, naming the dotted path and the known fields;
- ``bool`` fields take only true/false, ``int`` fields only integers (not ``true``, not ``1.5``), ``float``
  fields integers, floats or a number written as text (``1e3``, which YAML 1.1 reads as a string), ``str``
  fields only strings; lists are checked element by element (``camera.features_W_m[2][1]``).
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Callable

import yaml


class SchemaError(ValueError):
    """A YAML value does not fit the schema; the message is one line naming the dotted field."""


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing duplicate keys."""


def _construct_mapping(loader: _StrictLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
    seen: dict[object, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise SchemaError(
                f"duplicate key {key!r} at line {key_node.start_mark.line + 1} (first at line {seen[key] + 1})"
            )
        seen[key] = key_node.start_mark.line
    return loader.construct_mapping(node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_yaml(text: str) -> object:
    """Parse YAML text, refusing duplicate keys; syntax errors become a one-line :class:`SchemaError`."""
    try:
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise SchemaError(f"malformed YAML{where}: {problem}") from None


def _fields(schema: type) -> dict[str, object] | None:
    """Field name -> type of a dataclass or of a pydrake struct (``__fields__``); None for other types."""
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if isinstance(fields, tuple) and all(hasattr(f, "name") and hasattr(f, "type") for f in fields):
        return {f.name: f.type for f in fields}
    return None


def _is_number_text(value: object) -> bool:
    if not isinstance(value, str):
        return False
    try:
        float(value)
    except ValueError:
        return False
    return True


_SCALARS: dict[type, tuple[Callable[[object], bool], str]] = {
    bool: (lambda v: isinstance(v, bool), "true or false"),
    int: (lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer"),
    float: (
        lambda v: (isinstance(v, (int, float)) and not isinstance(v, bool)) or _is_number_text(v),
        "a number",
    ),
    str: (lambda v: isinstance(v, str), "a string"),
}


def _fail(path: str, value: object, allowed: str) -> None:
    raise SchemaError(f"{path} = {value!r}; allowed: {allowed}")


def check(value: object, schema: object, path: str = "") -> None:
    """Raise :class:`SchemaError` at the first part of ``value`` (parsed YAML) that does not fit ``schema``."""
    fields = _fields(schema) if isinstance(schema, type) else None
    if fields is not None:
        if value is None:
            return  # an empty section keeps its defaults
        if not isinstance(value, dict):
            _fail(path or "<top level>", value, f"a mapping with the fields {sorted(fields)}")
        unknown = [k for k in value if k not in fields]
        if unknown:
            where = f"{path}." if path else ""
            raise SchemaError(
                f"unknown configuration field {where}{unknown[0]!s}; the fields{' of ' + path if path else ''} are "
                f"{sorted(fields)}"
            )
        for key, item in value.items():
            check(item, fields[key], f"{path}.{key}" if path else str(key))
        return
    origin = typing.get_origin(schema)
    if origin is list:
        (item_type,) = typing.get_args(schema)
        if not isinstance(value, list):
            _fail(path, value, "a list")
        for i, item in enumerate(value):
            check(item, item_type, f"{path}[{i}]")
        return
    if schema in _SCALARS:
        ok, allowed = _SCALARS[schema]
        if not ok(value):
            _fail(path, value, allowed)
        return
    raise TypeError(f"yaml_schema.check: unsupported schema type {schema!r} at {path}")


def plain(value: object) -> object:
    """Python data that YAML can write: numpy arrays and scalars, tuples become lists, floats and ints."""
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy arrays and scalars
        return plain(value.tolist())
    return value


def nest(dotted: str, value: object) -> dict:
    """``nest("a.b.c", 1)`` -> ``{"a": {"b": {"c": 1}}}``."""
    out: object = value
    for part in reversed(dotted.split(".")):
        if not part:
            raise SchemaError(f"malformed configuration key {dotted!r} (an empty part between dots)")
        out = {part: out}
    return out  # type: ignore[return-value]


def merge(base: dict, update: dict) -> dict:
    """Deep merge of nested mappings (``update`` wins)."""
    out = dict(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = value
    return out
