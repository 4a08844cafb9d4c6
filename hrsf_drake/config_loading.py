"""Loading typed configuration dataclasses from YAML, with errors that name the field.

Drake's `yaml_load_typed` does the loading (it rejects unknown keys and wrong types), but its messages
do not always say where in a nested scenario the problem is. `load_typed` first walks the YAML against
the dataclass schema and reports the dotted path of an unknown key or a value of the wrong type, then
loads with Drake, then runs the dataclasses' own `validate()` (ranges, consistency).

YAML is read with a safe loader only.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed


class ConfigError(ValueError):
    """A configuration file or text that does not fit its schema; the message names the field."""


def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp))


def _check(value, tp, path: str) -> None:
    """Raises ConfigError if `value` (plain YAML data) cannot be loaded as type `tp`."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                _check(value, arg, path)
                return
            except ConfigError as e:
                errors.append(str(e))
        raise ConfigError(errors[0] if len(errors) == 1 else
                          f"{path}: {value!r} fits none of {[_type_name(a) for a in args]}")
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping of {tp.__name__} fields, got {value!r}")
        hints = typing.get_type_hints(tp)
        names = [f.name for f in dataclasses.fields(tp)]
        for key, item in value.items():
            child = f"{path}.{key}" if path else str(key)
            if key not in names:
                raise ConfigError(f"{child}: unknown field; {tp.__name__} has the fields {names}")
            _check(item, hints[key], child)
        return
    if origin in (list, tuple):
        if not isinstance(value, list):
            raise ConfigError(f"{path}: expected a list, got {value!r}")
        (item_type, *_) = typing.get_args(tp) or (typing.Any,)
        for i, item in enumerate(value):
            _check(item, item_type, f"{path}[{i}]")
        return
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a mapping, got {value!r}")
        _, item_type = typing.get_args(tp)
        for key, item in value.items():
            _check(item, item_type, f"{path}.{key}")
        return
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
    elif tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")


def _validate(obj, path: str = "") -> None:
    """Runs `validate()` of `obj` and of every nested dataclass, prefixing errors with the path."""
    for field in dataclasses.fields(obj):
        value = getattr(obj, field.name)
        child = f"{path}.{field.name}" if path else field.name
        if dataclasses.is_dataclass(value):
            _validate(value, child)
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if dataclasses.is_dataclass(item):
                    _validate(item, f"{child}[{i}]")
    if hasattr(obj, "validate"):
        try:
            obj.validate()
        except ConfigError as e:
            raise ConfigError(f"{path}.{e}" if path else str(e)) from None


def read_yaml(path: str | Path, what: str, error: type[Exception] = ConfigError):
    """The YAML in file `path` (yaml.safe_load: no tags that build objects). `error` (ConfigError by
    default), its message starting with the path, if the file cannot be read ("cannot read `what`")
    or is not valid YAML."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except OSError as e:
        raise error(f"{path}: cannot read {what}: {e.strerror}") from None
    except yaml.YAMLError as e:
        raise error(f"{path}: invalid YAML: {e}") from None


def load_typed(schema, *, filename: str | Path | None = None, child_name: str | None = None,
               text: str | None = None, defaults=None):
    """Loads `schema` from a YAML file (optionally one named child of it) and/or a YAML text.

    The text is applied on top of the file, the file on top of `defaults` (a new `schema()` if None).
    The result is validated. Any problem raises ConfigError naming the source and the field.
    """
    result = defaults if defaults is not None else schema()
    sources = []
    if filename is not None:
        filename = Path(filename)
        data = read_yaml(filename, "the scenario file")
        if child_name is not None:
            if not isinstance(data, dict) or child_name not in data:
                known = sorted(data) if isinstance(data, dict) else []
                raise ConfigError(f"{filename}: no scenario named {child_name!r}; it has {known}")
            data = data[child_name]
        sources.append((str(filename) + (f" [{child_name}]" if child_name else ""), data))
    elif child_name is not None:
        raise ConfigError(f"a scenario name ({child_name!r}) needs a scenario file")
    if text:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ConfigError(f"scenario text: invalid YAML: {e}") from None
        sources.append(("scenario text", data))
    for origin, data in sources:
        if data is None:
            continue
        try:
            _check(data, schema, "")
        except ConfigError as e:
            raise ConfigError(f"{origin}: {e}") from None
        try:
            result = yaml_load_typed(schema=schema, data=yaml.safe_dump(data), defaults=result)
        except (RuntimeError, ValueError, TypeError) as e:
            raise ConfigError(f"{origin}: {e}") from None
    _validate(result)
    return result


def finite_positive(value: float) -> bool:
    """Whether `value` is a finite number > 0 (for `require`)."""
    return math.isfinite(value) and value > 0


def require(condition: bool, field: str, message: str) -> None:
    """For `validate()` methods: raises ConfigError("field: message") unless `condition`."""
    if not condition:
        raise ConfigError(f"{field}: {message}")


def add_scenario_arguments(parser, *, default_file: str | Path, default_name: str,
                           quick_name: str, what: str = "scenario") -> None:
    """The command-line options that choose a named configuration: --scenario_file,
    --scenario_name (default `default_name`, or `quick_name` with the script's --quick) and
    --scenario_text; `chosen_scenario_name` resolves the name after parsing."""
    parser.add_argument("--scenario_file", default=str(default_file),
                        help=f"YAML file of named {what}s (default: %(default)s)")
    parser.add_argument("--scenario_name", default=None,
                        help=f"{what} in the file (default: {default_name!r}, "
                             f"{quick_name!r} with --quick)")
    parser.add_argument("--scenario_text", default="",
                        help=f"YAML applied on top of the named {what}")
    parser.set_defaults(scenario_default_name=default_name, scenario_quick_name=quick_name)


def chosen_scenario_name(args) -> str:
    """The --scenario_name given, else the quick or the default name (`add_scenario_arguments`)."""
    if args.scenario_name:
        return args.scenario_name
    return args.scenario_quick_name if args.quick else args.scenario_default_name
