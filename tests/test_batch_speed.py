"""Issue 11's speed changes keep results exactly as they were (behaviour, never wall-clock time).

* ``config_util.read_yaml`` (libyaml parser, parsed once per process) returns the same objects
  as ``yaml.safe_load`` for every YAML file of the packages, and a copy callers may change.
* ``NaoSim``'s FSR split with its precomputed first Newton step equals the plain two-step loop.
* the servo torque-speed line in one pass equals its per-column form.

The whole batch runner before/after a change: ``benchmarks/batch_identity.py`` (every gait).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from nao_sim_bridge.config_util import read_yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("nao_sim_bridge", "nao_gait_nodes", "mode_planner_node")


def _package_yaml_files():
    out = []
    for pkg in PACKAGES:
        out += sorted(p for p in (ROOT / pkg).rglob("*.yaml") if ".venv" not in p.parts)
    return out


def test_read_yaml_equals_safe_load():
    files = _package_yaml_files()
    assert len(files) > 10
    for p in files:
        with open(p, encoding="utf-8") as f:
            want = yaml.safe_load(f)
        assert read_yaml(p) == want, p
        assert read_yaml(p) == want, p          # the cached copy too


def test_read_yaml_returns_a_copy(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("a: {b: [1, 2]}\n")
    first = read_yaml(p)
    first["a"]["b"].append(3)
    assert read_yaml(p) == {"a": {"b": [1, 2]}}
    p.write_text("a: {b: [5]}\nextra: 1\n")    # a changed file is read again
    assert read_yaml(p) == {"a": {"b": [5]}, "extra": 1}


def _plain_cell_forces(sim, side):
    """The FSR split as it was before issue 11: two full Newton steps from (0.5, 0.5), each from
    the step's own constants (the fast path takes the first step's from the per-foot cache)."""
    F, x, y = sim.contact_wrench(side)
    if F <= 0.0:
        return (0.0, 0.0, 0.0, 0.0)
    u = v = 0.5
    for _ in range(2):
        qx, qy, aux, auy, avx, avy, det = sim._newton_step_consts(sim._cells_t[side], u, v)
        ex, ey = x - qx, y - qy
        u += (ex * avy - avx * ey) / det
        v += (aux * ey - ex * auy) / det
    u = min(max(u, 0.0), 1.0)
    v = min(max(v, 0.0), 1.0)
    fmax = sim.fsr_max_N
    return (min(F * u * v, fmax), min(F * u * (1 - v), fmax),
            min(F * (1 - u) * v, fmax), min(F * (1 - u) * (1 - v), fmax))


def test_fsr_split_equals_plain_newton_loop():
    from nao_sim_bridge.sim import NaoSim
    sim = NaoSim()
    q = sim.keyframe_positions("standing")
    n_loaded = 0
    for k in range(300):                 # sway the legs so the CoP moves over the soles
        tq = q.copy()
        tq[[9, 15]] += 0.08 * np.sin(0.05 * k)     # hip rolls
        sim.set_targets(tq)
        sim.step(2)
        for side in ("left", "right"):
            got = sim._cell_forces(side)
            assert got == _plain_cell_forces(sim, side)
            n_loaded += got[0] + got[3] > 0
    assert n_loaded > 100


def test_servo_line_equals_plain_formula():
    """The torque-speed line in one (nu, 2) pass gives the force range of the per-column form."""
    from nao_sim_bridge.sim import NaoSim
    sim = NaoSim()
    q = sim.keyframe_positions("standing")
    for k in range(200):
        sim.set_targets(q + 0.3 * np.sin(0.03 * k + np.arange(26)))
        w = sim.data.qvel[sim._act_dof] * sim._inv_vmax
        lo = np.maximum(np.minimum(w + 1.0, 1.0), 0.0) * sim._neg_effort
        hi = np.maximum(np.minimum(1.0 - w, 1.0), 0.0) * sim._effort
        sim.step(1)
        fr = sim.model.actuator_forcerange
        assert np.array_equal(fr[:, 0], lo) and np.array_equal(fr[:, 1], hi)
    assert np.any(sim.model.actuator_forcerange[:, 1] < sim._effort)     # the line was active
