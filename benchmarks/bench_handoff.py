"""Honda's virtual-torque hand-off against the stabilizer's local pull-back, per gait (issue 8 item 2).

Variants: ``local`` (stabilizer.virtual_model local: δc integrated in the stabilizer, 1.5 Hz
pull-back) and ``handoff_G`` (virtual_model handoff, virtual_torque_gain G: τ_virt/(m z0) handed to
the state manager's prediction; zmp_preview folds it into its model, walk2014 into its next foothold,
both with use_virtual_torque).
Tests per variant (the scenario runner's specs and figures, batch mode, commanded at t = 0):
``fast``   20 s at the thesis's forward speed (scenarios forward_thesis),
``push``   the 0.8 N s lateral push at 10 s while walking forward (scenarios push; rejection time
           metrics.disturbance_rejection_time, DESIGN §7),
``slow``   20 s at 0.15 m/s forward.
Usage: python3 benchmarks/bench_handoff.py [--gaits zmp_preview ...] [--variants local handoff_1.0 ...]
[--tests fast push slow fwd10 fwd20 side sway] [--jobs 2] [--stabilizer JSON]; variant handoff_0.25_dcm0 sets
zmp_preview.virtual_dcm_limit_m to 0 (unbounded); the suffix _nofold (handoff_1.0_nofold) hands on without
the gait's fold (use_virtual_torque false: zmp_preview's model and walk2014's footholds ignore virt_acc);
``local_handoff`` keeps the local δc and its pull-back and hands on what the pull-back returns (the gait folds it)."""
from __future__ import annotations

import argparse
import copy
import json
import sys
from typing import Optional
from concurrent.futures import ProcessPoolExecutor

from nao_gait_nodes.evaluation import scenarios as S

GAITS = ("zmp_preview", "lipm3d", "walk2014")
VARIANTS = ("local", "local_handoff", "handoff_1.0", "handoff_0.5", "handoff_0.25")
TESTS = {"fast": ("forward_thesis", None), "push": ("push", None), "slow": ("forward", 0.15),
         # further commands (not in the default set): 0.10 and 0.20 m/s forward, the thesis's sideward
         "fwd10": ("forward", 0.10), "fwd20": ("forward", 0.20), "side": ("sideward_thesis", None),
         # the thesis's CoM swinging offset run (T = 0.2 s, scenarios sway)
         "sway": ("sway", None)}
DEFAULT_TESTS = ("fast", "push", "slow")


def variant_config(gait: str, variant: str) -> tuple:
    """(gait_config overrides, stabilizer overrides) of a variant; explicit in both directions so
    the figures do not depend on the defaults of the day."""
    folds = gait in ("zmp_preview", "walk2014")       # the gaits with a use_virtual_torque fold
    if variant == "local":
        return ({"use_virtual_torque": False} if folds else {}), {"virtual_model": "local"}
    if variant == "local_handoff":                   # the pull-back kept, what it returns handed on
        return ({"use_virtual_torque": True} if folds else {}), {"virtual_model": "local_handoff"}
    nofold = variant.endswith("_nofold")             # handoff_G_nofold: the hand-off with nobody folding it
    variant = variant[:-len("_nofold")] if nofold else variant
    parts = variant.split("_")
    if parts[0] != "handoff" or len(parts) not in (2, 3) or (len(parts) == 3 and not parts[2].startswith("dcm")):
        raise ValueError(f"variant must be local, local_handoff or handoff_<gain>[_dcm<limit m>][_nofold], got {variant!r}")
    g = float(parts[1])
    gc = {"use_virtual_torque": not nofold} if folds else {}
    if len(parts) == 3 and gait == "zmp_preview":     # zmp_preview.virtual_dcm_limit_m (0 = unbounded)
        gc["virtual_dcm_limit_m"] = float(parts[2][3:])
    return gc, {"virtual_model": "handoff", "virtual_torque_gain": g}


def spec_of(gait: str, variant: str, test: str, cfg: dict, stabilizer_extra: Optional[dict] = None) -> S.RunSpec:
    name, speed = TESTS[test]
    spec = S.make_spec(gait, name, cfg, speed=speed)
    g, s = variant_config(gait, variant)
    spec.config = copy.deepcopy(spec.config)
    spec.config["gait_config"] = dict(spec.config.get("gait_config") or {}, **g)
    spec.config["stabilizer"] = dict(s, **(stabilizer_extra or {}))
    return spec


def one(task):
    gait, variant, test, cfg, extra = task
    r = S.run_batch(spec_of(gait, variant, test, cfg, extra), cfg)
    f = r.figures
    return gait, variant, test, f


def fmt(test: str, f: dict) -> str:
    fell = f.get("fall_time_s")
    sp = f.get("speed_mps")
    s = f"fell {fell:.2f} s" if fell is not None else "no fall"
    if sp is not None:
        s += f", {100 * sp:.2f} cm/s"
    if test == "push":
        rt = f.get("rejection_time_s")
        s += ", reject " + ("n/a" if rt is None else f"{rt:.2f} s")
    if test != "push" and f.get("drift_cm_per_m") is not None:
        s += f", drift {f['drift_cm_per_m']:.2f} cm/m"
    if test == "sway" and f.get("com_swing_median_m") is not None:
        s += (f", CoM swing {1000 * f['com_swing_median_m']:.2f} / {1000 * f['com_swing_max_m']:.2f} mm"
              f" (median / max), cycle {f['gait_cycle_s']:.3f} s")
    return s


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--gaits", nargs="+", default=list(GAITS), choices=list(GAITS))
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS))
    ap.add_argument("--tests", nargs="+", default=list(DEFAULT_TESTS), choices=list(TESTS))
    ap.add_argument("--jobs", type=int, default=2, help="parallel batch runs (the machine is shared)")
    ap.add_argument("--stabilizer", type=json.loads, default={},
                    help='further stabilizer overrides for every variant, JSON, e.g. \'{"swing_tilt_compensation": false}\'')
    a = ap.parse_args(argv)
    if not isinstance(a.stabilizer, dict):
        ap.error("--stabilizer must be a JSON object")
    cfg = S.runner_config()
    tasks = [(g, v, t, cfg, a.stabilizer) for g in a.gaits for v in a.variants for t in a.tests]
    with ProcessPoolExecutor(max_workers=a.jobs) as ex:
        for gait, variant, test, f in ex.map(one, tasks):
            print(f"{gait:12s} {variant:13s} {test:5s} {fmt(test, f)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
