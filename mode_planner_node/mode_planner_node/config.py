"""The planner's YAML defaults (config/mode_planner.yaml) with overrides; ROS-free."""
from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Optional

from nao_sim_bridge.config_util import load_yaml

CONFIG = Path(__file__).resolve().parent / "config" / "mode_planner.yaml"


def _merge(base: dict, over: dict, where: str) -> None:
    for k, v in over.items():
        if k not in base:
            raise ValueError(f"unknown {where} key {k!r}; known: {sorted(base)}")
        if isinstance(base[k], dict) and isinstance(v, dict):
            _merge(base[k], v, f"{where}.{k}")
        else:
            base[k] = copy.deepcopy(v)


def load_config(overrides: Optional[dict] = None) -> dict:
    """config/mode_planner.yaml with ``overrides`` merged in (unknown keys rejected)."""
    cfg = load_yaml(CONFIG)
    if overrides:
        if not isinstance(overrides, dict):
            raise ValueError(f"mode planner config must be a dict, got {type(overrides).__name__}")
        _merge(cfg, overrides, "mode_planner")
    for name in cfg["modes"]:
        if name not in cfg["mode"]:
            raise ValueError(f"mode {name!r} has no settings under `mode`; known: {sorted(cfg['mode'])}")
    if float(cfg["sample_dt_s"]) <= 0 or float(cfg["z0_m"]) <= 0:
        raise ValueError("sample_dt_s and z0_m must be > 0")
    g = cfg.get("jump_min_walk_cost")
    if g is not None and not (isinstance(g, (int, float)) and not isinstance(g, bool) and g >= 0):
        raise ValueError(f"jump_min_walk_cost must be null or a number >= 0, got {g!r}")
    _check_flywheel(cfg)
    _check_cycle_settings(cfg)
    return cfg


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_count(v, minimum: int = 1) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= minimum


def _check_cycle_settings(cfg: dict) -> None:
    """The cycle's transport and cache settings (parallel.py, PlannerContext.share): a bad value is an
    error naming its key at load, not a silent truncation (2.5 processes -> 2), a spin that is
    silently off (NaN, negative) or a TypeError in the first cycle (pendulum_cache_entries null)."""
    if not isinstance(cfg["parallel"], bool):
        raise ValueError(f"parallel must be true or false, got {cfg['parallel']!r}")
    n = cfg["parallel_processes"]
    if n is not None and not _is_count(n):
        raise ValueError(f"parallel_processes must be null (one per mode) or an integer >= 1, got {n!r}")
    for key in ("parallel_cost_memory_cycles", "pendulum_cache_entries"):
        if not _is_count(cfg[key]):
            raise ValueError(f"{key} must be an integer >= 1, got {cfg[key]!r}")
    if not (_is_number(cfg["parallel_spin_s"]) and cfg["parallel_spin_s"] >= 0):
        raise ValueError(f"parallel_spin_s must be a finite number >= 0 [s], got {cfg['parallel_spin_s']!r}")


def _check_flywheel(cfg: dict) -> None:
    """The flywheel settings (eqs. 16-18, both axes) as torque_limits.Flywheel needs them: a bad value
    is an error naming its key, not a wheel that is silently off (a negative torque limit) or NaN."""
    bad = []
    for axis in ("", "roll_"):
        i = cfg[f"flywheel_{axis}inertia_kgm2"]
        if i is not None and not (_is_number(i) and i > 0):
            bad.append(f"flywheel_{axis}inertia_kgm2 must be null (the MJCF's upper body) or > 0 [kg m^2], got {i!r}")
        for key in (f"flywheel_{axis}max_torque_Nm", f"flywheel_{axis}max_angle_rad"):
            v = cfg[key]
            if not (_is_number(v) and v >= 0):
                bad.append(f"{key} must be a number >= 0, got {v!r}")
        key = f"flywheel_{axis}return_hz"
        h = cfg[key]
        if h is not None and not (_is_number(h) and h >= 0):
            bad.append(f"{key} must be null (no return) or a frequency >= 0 [Hz], got {h!r}")
    a = cfg["flywheel_axes"]
    if not (isinstance(a, (list, tuple)) and len(a) == 2 and all(isinstance(x, bool) for x in a)):
        bad.append(f"flywheel_axes must be two booleans [pitch, roll], got {a!r}")
    if bad:
        raise ValueError(f"{len(bad)} bad flywheel setting{'' if len(bad) == 1 else 's'}: " + "; ".join(bad))


_MODEL_CACHE = {}


def model_mass_kg() -> float:
    """Total mass of the MuJoCo NAO (nao_sim_bridge model)."""
    if "m" not in _MODEL_CACHE:
        import mujoco
        import numpy as np
        from nao_sim_bridge.model import MODEL_XML
        _MODEL_CACHE["m"] = float(np.sum(mujoco.MjModel.from_xml_path(str(MODEL_XML)).body_mass))
    return _MODEL_CACHE["m"]
