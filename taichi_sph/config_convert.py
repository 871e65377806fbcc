"""Generic conversion of TOML tables into the frozen config dataclasses.

Keys are checked against the dataclass fields (unknown ones get the nearest valid key as a
suggestion), values against the field types (floats, ints, strings, booleans, fixed-length
tuples, lists of tables, literals, unions) and against each field's ``check`` rule.
"""

import dataclasses
import difflib
import types
import typing
from typing import Any, Literal, get_args, get_origin

from .config import is_finite_number
from .errors import ConfigError


def build(cls: type, table: Any, label: str, prefix: str) -> Any:
    """Instance of dataclass ``cls`` from TOML ``table``, checking keys, types and rules."""
    where = prefix.rstrip(".") or "(top level)"
    if not isinstance(table, dict):
        raise ConfigError(label, where, "must be a table", table)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    for key in table:
        if key not in fields:
            close = difflib.get_close_matches(key, list(fields), n=1)
            raise ConfigError(
                label,
                prefix + key,
                f"unknown key (valid: {', '.join(fields)})",
                suggestion=prefix + close[0] if close else None,
            )
    values = {}
    for name, fld in fields.items():
        key = prefix + name
        if name in table:
            value = _convert(hints[name], table[name], label, key, fld.metadata)
        elif dataclasses.is_dataclass(hints[name]):
            value = build(hints[name], {}, label, key + ".")
        elif fld.default is dataclasses.MISSING:
            raise ConfigError(label, key, "is required")
        else:
            continue
        check = fld.metadata.get("check")
        if check is not None and value is not None and not check(value):
            raise ConfigError(label, key, fld.metadata["rule"], table.get(name))
        values[name] = value
    return cls(**values)


def _describe(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_describe(a) for a in get_args(tp) if a is not type(None))
    if origin is tuple:
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_describe(args[0])}"
        return f"a list of {len(args)} numbers"
    if dataclasses.is_dataclass(tp):
        return "a table"
    return {float: "a number", int: "an integer", str: "a string", bool: "true or false"}.get(
        tp, str(tp)
    )


def _convert(tp: Any, value: Any, label: str, key: str, meta: typing.Mapping) -> Any:
    origin = get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return build(tp, value, label, key + ".")
    if origin in (typing.Union, types.UnionType):
        for option in get_args(tp):
            if option is type(None):
                continue
            try:
                return _convert(option, value, label, key, meta)
            except ConfigError:
                pass
        raise ConfigError(label, key, meta.get("rule") or f"must be {_describe(tp)}", value)
    if origin is tuple:
        args = get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(label, key, f"must be {_describe(tp)}", value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(
                _convert(args[0], item, label, f"{key}.{k}", {}) for k, item in enumerate(value)
            )
        if len(value) != len(args):
            raise ConfigError(label, key, f"must be {_describe(tp)}", value)
        return tuple(_convert(a, item, label, key, {}) for a, item in zip(args, value, strict=True))
    if origin is Literal:
        if value not in get_args(tp):
            close = difflib.get_close_matches(str(value), [str(a) for a in get_args(tp)], n=1)
            raise ConfigError(
                label,
                key,
                f"must be {_describe(tp)}",
                value,
                suggestion=close[0] if close else None,
            )
        return value
    if tp is float:
        if not is_finite_number(value):
            raise ConfigError(label, key, "must be a finite number", value)
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(label, key, "must be an integer", value)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(label, key, "must be a string", value)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(label, key, "must be true or false", value)
        return value
    raise TypeError(f"unsupported config type {tp!r} at {key}")  # a bug in the schema
