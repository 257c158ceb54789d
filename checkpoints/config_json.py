"""Frozen config dataclasses to JSON and back, driven by the fields' type hints.

    to_json(LeagueConfig(...))            -> dict of JSON values
    from_json(LeagueConfig, obj)          -> LeagueConfig (ValueError naming the field)

Enums travel as their values, tuples as lists, paths as strings, nested configs as objects;
`X | None` takes None or an X, `X | Y` the first of them that reads the value. A key the class
does not have is an error; a missing key takes the field's default, or the value given in
`missing` (how a file written before a field existed is read back as what it meant; for a
nested config, `missing` holds a dict of its own missing values under the field's name).
"""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from pathlib import Path


def to_json(config) -> dict:
    if not dataclasses.is_dataclass(config):
        raise TypeError(f"to_json takes a dataclass instance, got {type(config).__name__}")
    return {f.name: _value_to_json(getattr(config, f.name)) for f in dataclasses.fields(config)}


def _value_to_json(value):
    if dataclasses.is_dataclass(value):
        return to_json(value)
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (tuple, list)):
        return [_value_to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _value_to_json(v) for k, v in value.items()}
    return value


def from_json(cls, obj: dict, missing: dict | None = None):
    """An instance of dataclass `cls` from `obj`; `missing` gives values (JSON form) for keys
    that `obj` lacks, before the fields' defaults."""
    if not isinstance(obj, dict):
        raise ValueError(f"{cls.__name__}: expected a JSON object, got {type(obj).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(obj) - names)
    if unknown:
        raise ValueError(f"{cls.__name__} has no field(s) {unknown}")
    missing = dict(missing or {})
    nested = {k: missing.pop(k) for k in list(missing) if dataclasses.is_dataclass(hints.get(k))}
    values = {**missing, **obj}
    kwargs = {}
    for name in names & set(values):
        try:
            if name in nested and isinstance(values[name], dict):
                kwargs[name] = from_json(hints[name], values[name], nested[name])
            else:
                kwargs[name] = _value_from_json(hints[name], values[name])
        except (TypeError, ValueError, KeyError) as exc:
            raise ValueError(f"{cls.__name__}.{name}: {exc}") from None
    return cls(**kwargs)


def _value_from_json(hint, value):
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _value_from_json(inner[0], value)
        for kind in inner:  # e.g. float | tuple[float, ...]: the first that reads the value
            try:
                return _value_from_json(kind, value)
            except (TypeError, ValueError):
                continue
        raise TypeError(f"expected one of {' | '.join(map(str, inner))}, got {value!r}")
    if dataclasses.is_dataclass(hint):
        return from_json(hint, value)
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return hint(value)
    if hint is Path:
        return Path(value)
    if origin is tuple:
        if not isinstance(value, list):
            raise TypeError(f"expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_value_from_json(args[0], v) for v in value)
        if len(args) != len(value):
            raise ValueError(f"expected {len(args)} items, got {len(value)}")
        return tuple(_value_from_json(a, v) for a, v in zip(args, value))
    if origin is dict or hint is dict:
        return dict(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TypeError(f"expected a number, got {value!r}")
        return float(value)
    if hint in (int, bool, str):
        if not isinstance(value, hint) or (hint is int and isinstance(value, bool)):
            raise TypeError(f"expected {hint.__name__}, got {value!r}")
        return value
    return value
