"""Config overrides given on a command line as ``KEY=YAML`` pairs (``--set``, ``--stabilizer-set``, ...).

One parser for every CLI that takes them (the batch runner, the mode planner's experiments and
push trace), so they read alike: the value is YAML (``0.3``, ``true``, ``null``, ``[0, 1]``,
``{a: 1}``), and a dotted key reaches into a nested block (``contact.mu_s=1.0`` is
``{"contact": {"mu_s": 1.0}}``). Unknown keys are not checked here: the config loader they are
handed to rejects them with the list of known keys.
"""
from __future__ import annotations

from typing import Iterable

import yaml


def parse_sets(pairs: Iterable[str], option: str = "--set") -> dict:
    """``["a=1", "b.c=[1, 2]"]`` -> ``{"a": 1, "b": {"c": [1, 2]}}``.

    A pair without ``=``, an empty key or a value that is not YAML is a ``ValueError`` naming
    ``option``; a key given twice keeps the last value (as argparse's repeated options do)."""
    out: dict = {}
    for kv in pairs:
        key, sep, text = str(kv).partition("=")
        path = [p.strip() for p in key.split(".")]
        if not sep or not all(path):
            raise ValueError(f"{option} expects KEY=YAML (KEY may be dotted, a.b), got {kv!r}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ValueError(f"{option} {key}: the value {text!r} is not YAML ({e.__class__.__name__})") from None
        node = out
        for p in path[:-1]:
            nxt = node.get(p)
            if not isinstance(nxt, dict):
                nxt = node[p] = {}
            node = nxt
        node[path[-1]] = value
    return out
