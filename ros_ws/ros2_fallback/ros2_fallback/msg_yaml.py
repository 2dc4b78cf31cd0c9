"""Messages <-> YAML, as rosidl_runtime_py does it for ros2cli (which is absent here).

* :func:`message_to_yaml` prints a message the way ``ros2 topic echo`` does
  (block-style YAML of the fields in declaration order).
* :func:`set_message_fields` fills a message from a dict (``ros2 topic pub``),
  raising :class:`ValueError` naming the bad field.

Imports no rclpy: only the generated message classes and their type metadata.
"""
from __future__ import annotations

import array
import importlib
import time
from collections import OrderedDict
from typing import Any, Mapping

import yaml


def msg_type_class(type_string: str):
    """``'std_msgs/msg/String'`` (or ``'std_msgs/String'``) -> the message class.

    Raises ValueError with a clear message for a malformed or unknown type.
    """
    parts = type_string.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"The passed message type is invalid: {type_string!r} "
                         "(expected pkg/msg/Type)")
    pkg, kind, name = parts
    try:
        module = importlib.import_module(f"{pkg}.{kind}")
        cls = getattr(module, name)
    except (ImportError, AttributeError):
        raise ValueError(f"The message type '{type_string}' is invalid "
                         f"(no {name} in package {pkg}.{kind})") from None
    if not hasattr(cls, "get_fields_and_field_types"):
        raise ValueError(f"{type_string!r} is not a message type")
    return cls


def type_string_of(msg_or_cls) -> str:
    """``std_msgs.msg.String`` -> ``'std_msgs/msg/String'``."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    pkg, kind = cls.__module__.split(".")[:2]
    return f"{pkg}/{kind}/{cls.__name__}"


def _is_message(value) -> bool:
    return hasattr(value, "get_fields_and_field_types") and not isinstance(value, type)


def _convert_value(value, truncate_length, no_arr, no_str):
    if _is_message(value):
        return message_to_ordereddict(value, truncate_length=truncate_length,
                                      no_arr=no_arr, no_str=no_str)
    if isinstance(value, (bytes, bytearray)):
        # as rosidl_runtime_py: bytes print as a string of their code points ("\x01")
        if truncate_length is not None and len(value) > truncate_length:
            return "".join(chr(c) for c in value[:truncate_length]) + "..."
        return "".join(chr(c) for c in value)
    if isinstance(value, array.array) or hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        if no_arr:
            return f"<sequence type: {type(value).__name__}, length: {len(value)}>"
        if truncate_length is not None and len(value) > truncate_length:
            value = list(value[:truncate_length]) + ["..."]
        return [_convert_value(v, truncate_length, no_arr, no_str) for v in value]
    if isinstance(value, str):
        if no_str:
            return f"<string length: {len(value)}>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
    return value


def message_to_ordereddict(msg, *, truncate_length: int | None = None,
                           no_arr: bool = False, no_str: bool = False) -> "OrderedDict[str, Any]":
    """The fields of ``msg`` (recursively) as an OrderedDict of plain Python values."""
    out: "OrderedDict[str, Any]" = OrderedDict()
    for name in msg.get_fields_and_field_types():
        out[name] = _convert_value(getattr(msg, name), truncate_length, no_arr, no_str)
    return out


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(
    OrderedDict, lambda dumper, data: dumper.represent_mapping("tag:yaml.org,2002:map",
                                                               data.items()))


def value_to_yaml(value, *, truncate_length: int | None = None, no_arr: bool = False,
                  no_str: bool = False, flow_style: bool = False) -> str:
    """YAML of a field that is not a message (``ros2 topic echo --field``): a sequence of
    messages (DiagnosticArray ``status``), an array, a number or a string."""
    data = _convert_value(value, truncate_length, no_arr, no_str)
    text = yaml.dump(data, Dumper=_Dumper, allow_unicode=True, width=2 ** 31 - 1,
                     default_flow_style=flow_style, sort_keys=False)
    return text[:-4] if text.endswith("...\n") else text


def message_to_yaml(msg, *, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False, flow_style: bool = False) -> str:
    """The YAML text ``ros2 topic echo`` prints for ``msg`` (without the ``---``)."""
    data = message_to_ordereddict(msg, truncate_length=truncate_length, no_arr=no_arr,
                                  no_str=no_str)
    return yaml.dump(data, Dumper=_Dumper, allow_unicode=True, width=2 ** 31 - 1,
                     default_flow_style=flow_style, sort_keys=False)


def _slot_types(msg) -> dict:
    return dict(zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES))


def _class_of_namespaced(t):
    module = importlib.import_module(".".join(t.namespaces))
    return getattr(module, t.name)


def _now_stamp(cls):
    ns = time.time_ns()
    return cls(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _coerce_primitive(type_name: str, value, where: str):
    """Convert a YAML scalar to what the generated setter accepts for ``type_name``."""
    if type_name in ("float", "double"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"field {where!r} expects a number ({type_name}), got {value!r}")
        return float(value)
    if type_name == "boolean":
        if not isinstance(value, bool):
            raise ValueError(f"field {where!r} expects a boolean, got {value!r}")
        return value
    if type_name in ("string", "wstring"):
        if isinstance(value, (dict, list)):
            raise ValueError(f"field {where!r} expects a string, got {value!r}")
        return value if isinstance(value, str) else str(value)
    if type_name in ("octet", "char") and isinstance(value, int):
        return bytes([value]) if type_name == "octet" else value
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"field {where!r} expects an integer ({type_name}), got {value!r}")
    return value


def _value_for(slot, value, where: str):
    from rosidl_parser import definition as d
    if isinstance(slot, d.NamespacedType):
        cls = _class_of_namespaced(slot)
        if value == "now" and type_string_of(cls) == "builtin_interfaces/msg/Time":
            return _now_stamp(cls)
        if not isinstance(value, Mapping):
            raise ValueError(f"field {where!r} is a message ({type_string_of(cls)}); "
                             f"give a mapping, got {value!r}")
        sub = cls()
        set_message_fields(sub, value, _prefix=where + ".")
        return sub
    if isinstance(slot, d.AbstractNestedType):
        if not isinstance(value, (list, tuple)):
            raise ValueError(f"field {where!r} is a sequence; give a list, got {value!r}")
        if isinstance(slot, d.Array) and len(value) != slot.size:
            raise ValueError(f"field {where!r} is an array of {slot.size}, got {len(value)} values")
        if isinstance(slot, d.BoundedSequence) and len(value) > slot.maximum_size:
            raise ValueError(f"field {where!r} holds at most {slot.maximum_size} values, "
                             f"got {len(value)}")
        return [_value_for(slot.value_type, v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(slot, d.AbstractGenericString):
        return _coerce_primitive("string", value, where)
    if isinstance(slot, d.BasicType):
        return _coerce_primitive(slot.typename, value, where)
    return value


def set_message_fields(msg, values: Mapping, _prefix: str = ""):
    """Fill ``msg`` from the mapping ``values`` (field name -> value, nested dicts for
    nested messages, lists for sequences). Unknown field or wrong value: ValueError."""
    if not isinstance(values, Mapping):
        raise ValueError(f"the message values must be a YAML mapping "
                         f"(e.g. \"{{data: hello}}\"), got {values!r}")
    slots = _slot_types(msg)
    for key, value in values.items():
        where = f"{_prefix}{key}"
        if key not in slots:
            raise ValueError(f"{type_string_of(msg)} has no field {where!r} "
                             f"(fields: {', '.join(slots) or 'none'})")
        converted = _value_for(slots[key], value, where)
        try:
            setattr(msg, key, converted)
        except (AssertionError, TypeError, ValueError) as exc:
            raise ValueError(f"bad value for field {where!r}: {value!r} ({exc})") from None
    return msg


def yaml_to_values(text: str):
    """Parse the YAML argument of ``ros2 topic pub`` (empty -> {})."""
    try:
        values = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        raise ValueError(f"the values are not valid YAML: {exc}") from None
    return {} if values is None else values
