"""Gait registry: the gait is a parameter, nothing else (name -> GaitGenerator)."""
from __future__ import annotations

import importlib

#: name -> (module, class). Each class takes an optional config dict (the
#: YAML defaults of its module are used for missing keys).
GAITS = {
    "zmp_preview": ("nao_gait_nodes.zmp_preview", "ZmpPreviewGait"),
    "lipm3d": ("nao_gait_nodes.lipm3d", "Lipm3dGait"),
    "walk2014": ("nao_gait_nodes.walk2014", "Walk2014Gait"),
    "dmp": ("nao_gait_nodes.learning.gait", "DmpGait"),   # learned primitives (thesis, issue #10)
}


def make_gait(name: str, config: dict | None = None):
    """Build the gait called ``name`` (one of :data:`GAITS`)."""
    try:
        module, cls = GAITS[name]
    except KeyError:
        raise ValueError(f"unknown gait {name!r}; choose one of {sorted(GAITS)}") from None
    return getattr(importlib.import_module(module), cls)(config)
