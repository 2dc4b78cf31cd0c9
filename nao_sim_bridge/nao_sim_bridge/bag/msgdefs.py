"""Message definitions and type hashes from the installed ``.msg`` files.

rosbag2 stores, per type, one MCAP schema (encoding ``ros2msg``) whose data is
the *concatenated* message definition: the type's own ``.msg`` text, then for
each dependency (depth first, each type once, the dependencies of one type in
sorted order as rosbag2's ``LocalMessageDefinitionSource`` collects them in a
``std::set``) a newline, a line of 80 ``=``, a line ``MSG: pkg/Type`` and that
type's ``.msg`` text.

The ``.msg`` files are found in ``<prefix>/share/<pkg>/msg/`` for each prefix
of ``$AMENT_PREFIX_PATH`` (the venv and a real ROS install both lay them out so).
The type hash (``RIHS01_...``, REP 2011) is read from the ``.json`` type
description next to the ``.msg``, which rosidl generates at build time.
"""
from __future__ import annotations

import json
import os
import re
from functools import lru_cache
from pathlib import Path
from typing import List, Optional, Tuple

from .errors import BagError

#: Separator line between definitions (rosbag2 / MCAP ``ros2msg`` convention).
SEPARATOR = "=" * 80

PRIMITIVES = frozenset((
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"))

_ARRAY = re.compile(r"\[[^\]]*\]$")
_BOUND = re.compile(r"<=\d+$")


def split_type(type_string: str) -> Tuple[str, str]:
    """``'pkg/msg/Type'`` or ``'pkg/Type'`` -> ``('pkg', 'Type')``; ValueError otherwise."""
    parts = type_string.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"not a ROS 2 message type (pkg/msg/Type): {type_string!r}")


def _prefixes() -> List[Path]:
    env = os.environ.get("AMENT_PREFIX_PATH", "")
    return [Path(p) for p in env.split(os.pathsep) if p]


#: Definitions shipped with this package for types no PyPI wheel installs (tf2_msgs): the
#: recorder writes /tf into bags from these (nao_sim_bridge/bag/tf.py). Used only where no
#: installed package provides the type.
BUNDLED_SHARE = Path(__file__).resolve().parent / "msg"


def _share_dir(pkg: str) -> Optional[Path]:
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(pkg))
    except Exception:  # not installed, or no resource-index marker: scan the prefixes
        for prefix in _prefixes():
            cand = prefix / "share" / pkg
            if (cand / "msg").is_dir():
                return cand
    if (BUNDLED_SHARE / pkg / "msg").is_dir():
        return BUNDLED_SHARE / pkg
    return None


def _interface_file(type_string: str, suffix: str) -> Path:
    pkg, name = split_type(type_string)
    share = _share_dir(pkg)
    path = share / "msg" / f"{name}{suffix}" if share else None
    if path is None or not path.is_file():
        raise BagError(
            f"no {suffix} file for {type_string!r} (looked in share/{pkg}/msg/ under "
            f"AMENT_PREFIX_PATH={os.environ.get('AMENT_PREFIX_PATH', '')!r})")
    return path


@lru_cache(maxsize=None)
def msg_text(type_string: str) -> str:
    """The ``.msg`` file text of one type, as installed."""
    return _interface_file(type_string, ".msg").read_text(encoding="utf-8")


def field_types(text: str, own_pkg: str) -> List[Tuple[str, str]]:
    """``[(field_type, field_name)]`` of a ``.msg`` text; nested types as ``pkg/Type``.

    Constants (``type NAME=value``) are left out; array and string bounds are
    stripped from the type.
    """
    out = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split(None, 1)
        if len(parts) < 2:
            continue
        ftype, rest = parts
        name = rest.split(None, 1)[0]
        if "=" in name or rest.lstrip().startswith("="):
            continue  # constant
        base = _BOUND.sub("", _ARRAY.sub("", ftype))
        if base in PRIMITIVES:
            out.append((base, name))
        elif base == "Header":
            out.append(("std_msgs/Header", name))
        elif "/" in base:
            pkg, typ = split_type(base)
            out.append((f"{pkg}/{typ}", name))
        else:
            out.append((f"{own_pkg}/{base}", name))
    return out


def dependencies(type_string: str) -> List[str]:
    """Direct nested types of a type (``pkg/Type``), sorted, each once."""
    pkg, _ = split_type(type_string)
    return sorted({t for t, _ in field_types(msg_text(type_string), pkg) if "/" in t})


@lru_cache(maxsize=None)
def message_definition(type_string: str) -> str:
    """The concatenated definition rosbag2 stores as the ``ros2msg`` schema."""
    pkg, name = split_type(type_string)
    seen = set()

    def rec(t: str) -> str:
        result = msg_text(t)
        for dep in dependencies(t):
            if dep not in seen:
                seen.add(dep)
                result += "\n" + SEPARATOR + "\n" + f"MSG: {dep}\n" + rec(dep)
        return result

    return rec(f"{pkg}/{name}")


@lru_cache(maxsize=None)
def type_hash(type_string: str) -> str:
    """The REP-2011 type hash ``RIHS01_<hex>`` of a type, or '' where none is installed."""
    pkg, name = split_type(type_string)
    try:
        path = _interface_file(type_string, ".json")
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (BagError, ValueError):
        return ""
    want = f"{pkg}/msg/{name}"
    for entry in doc.get("type_hashes", []):
        if entry.get("type_name") == want:
            return entry.get("hash_string", "")
    return ""


@lru_cache(maxsize=None)
def has_header_first(type_string: str) -> bool:
    """Whether the first field is a ``std_msgs/Header`` (its stamp is the publish time)."""
    pkg, _ = split_type(type_string)
    try:
        fields = field_types(msg_text(type_string), pkg)
    except BagError:
        return False
    return bool(fields) and fields[0][0] == "std_msgs/Header"
