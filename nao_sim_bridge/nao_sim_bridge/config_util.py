"""Loading the YAML defaults that live beside each package (ROS-free)."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Dict, Optional

import copy
import os

import yaml

#: libyaml's parser where PyYAML was built with it (the same SafeConstructor and resolver as
#: yaml.safe_load, so the same Python objects; tests/test_batch_speed.py checks every config
#: file of the packages), else PyYAML's pure-Python SafeLoader. The pure-Python parser took
#: ~0.1 s of every batch run's set-up (14 files, nao_v6_params.yaml several times).
_SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_CACHE: Dict[tuple, Any] = {}


def read_yaml(path: str | Path) -> Any:
    """``yaml.safe_load`` of a file, parsed once per process per file version (path, mtime,
    size) and returned as a deep copy (callers may change what they get)."""
    path = os.fspath(path)
    st = os.stat(path)
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    if key not in _CACHE:
        with open(path, "r", encoding="utf-8") as f:
            _CACHE[key] = yaml.load(f, Loader=_SAFE_LOADER)
    return copy.deepcopy(_CACHE[key])


def load_yaml(path: str | Path) -> Dict[str, Any]:
    path = Path(path)
    try:
        data = read_yaml(path)
    except FileNotFoundError:
        raise ValueError(f"config file not found: {path}") from None
    except yaml.YAMLError as e:
        raise ValueError(f"config file {path} is not valid YAML: {e}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f"config file {path} must hold a mapping, not {type(data).__name__}")
    return data


def config_path(package_file: str, name: str) -> Path:
    """``config/<name>.yaml`` beside the module whose ``__file__`` is given."""
    return Path(package_file).resolve().parent / "config" / f"{name}.yaml"


#: The key under which a ROS 2 parameter file holds a node's parameters.
ROS_PARAMETERS = "ros__parameters"


def ros_parameters(data: Dict[str, Any], path: str | Path = "<yaml>") -> Dict[str, Any]:
    """The parameters of a ROS 2 parameter file (``--ros-args --params-file``)::

        /**:                      # or the node's name
          ros__parameters: {key: value, ...}

    A flat mapping (a core's config, not a node's) is returned as it is. A file with more
    than one node section is an error: each node of this project has its own file.
    """
    sections = [v for v in data.values() if isinstance(v, dict) and ROS_PARAMETERS in v]
    if not sections:
        return data
    if len(sections) != 1 or len(data) != 1:
        raise ValueError(f"parameter file {path}: expected exactly one node section "
                         f"(`/**:` or the node name) holding `{ROS_PARAMETERS}`, got {sorted(data)}")
    params = sections[0][ROS_PARAMETERS]
    if not isinstance(params, dict):
        raise ValueError(f"parameter file {path}: `{ROS_PARAMETERS}` must hold a mapping")
    return dict(params)


def package_config(package_file: str, name: str) -> Dict[str, Any]:
    """The defaults ``config/<name>.yaml`` of the package whose ``__file__`` is given; a ROS 2
    parameter file (a node's defaults) is unwrapped to its ``ros__parameters``."""
    path = config_path(package_file, name)
    return ros_parameters(load_yaml(path), path)


def parameter_comments(path: str | Path) -> Dict[str, str]:
    """``key: value  # comment`` lines of a parameter file -> {key: comment}, with the
    comment lines that continue it (indented past the key, starting with ``#``) appended.
    The YAML's comments are the parameters' descriptions: one place for both."""
    out: Dict[str, str] = {}
    key, key_col = None, 0
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        stripped = line.lstrip()
        col = len(line) - len(stripped)
        if stripped.startswith("#"):
            if key is not None and col > key_col:
                out[key] = (out[key] + " " + stripped.lstrip("#").strip()).strip()
            continue
        key = None
        head, sep, rest = stripped.partition(":")
        if not sep or head.startswith(("-", "/")) or head == ROS_PARAMETERS:
            continue
        key, key_col = head.strip(), col
        _, hash_, comment = rest.partition(" #")
        out[key] = comment.strip() if hash_ else ""
    return out


def merged(defaults: Dict[str, Any], overrides: Optional[Dict[str, Any]], what: str) -> Dict[str, Any]:
    """``defaults`` updated by ``overrides``; an unknown key is an error naming the known ones."""
    out = dict(defaults)
    for k, v in (overrides or {}).items():
        if k not in defaults:
            raise ValueError(f"unknown {what} parameter {k!r}; known: {sorted(defaults)}")
        out[k] = v
    return out
