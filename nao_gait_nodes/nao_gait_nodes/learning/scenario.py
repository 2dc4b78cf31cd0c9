"""The thesis's scenario with the learned primitives ("Robot execution" / "Primitive improvement"):
10 straight steps, 20 sideward steps and a kick, concatenated, in the batch runner; its figures and
the CoM top-view plot. ROS-free.

``python -m nao_gait_nodes.learning.scenario [--weights FILE] [--out DIR]``
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np


def run(weights_file: Optional[str] = None, extra_s: float = 1.5, gait_config: Optional[dict] = None):
    """Batch run of the whole scenario. Returns (log, gait) — the gait for its segment times."""
    from nao_gait_nodes.evaluation.batch import run_scenario
    from .gait import DmpGait
    gc = dict(gait_config or {})
    # no weights_file: the primitives from the demonstrations (the thesis's "before"), not the
    # gait's default (the shipped PoWER weights); a gait_config weights_file is kept
    gc["weights_file"] = str(weights_file) if weights_file else gc.get("weights_file")
    g = DmpGait(gc or None)
    log = run_scenario({"duration_s": g.duration_s + float(g.cfg["start_delay_s"]) + extra_s},
                       {"gait": "dmp", "gait_config": gc})
    return log, g


def figures(log, gait) -> dict:
    """Per segment: CoM displacement (x, y) [m]; whole run: fall time, max |roll|, |pitch| [deg],
    heading change [deg]."""
    t0 = float(gait.cfg["start_delay_s"])
    out = {"fallen_s": log.fallen, "segments": {}}
    edges = [t0]
    for n in gait.segment_samples:
        edges.append(edges[-1] + (n - 1) * gait.dt)
    for name, a, b in zip(gait.segment_names, edges[:-1], edges[1:]):
        ia, ib = (min(int(np.searchsorted(log.t, x)), len(log.t) - 1) for x in (a, b))   # a fall ends the log early
        d = log.com[ib, :2] - log.com[ia, :2]
        out["segments"][name] = {"t_s": [round(a, 3), round(b, 3)], "dx_m": round(float(d[0]), 4),
                                 "dy_m": round(float(d[1]), 4)}
    out["max_roll_deg"] = round(float(np.degrees(np.max(np.abs(log.torso_rpy[:, 0])))), 2)
    out["max_pitch_deg"] = round(float(np.degrees(np.max(np.abs(log.torso_rpy[:, 1])))), 2)
    out["heading_change_deg"] = round(float(np.degrees(log.torso_rpy[-1, 2] - log.torso_rpy[0, 2])), 2)
    out["sim_s"] = round(log.sim_s, 3)
    return out


def com_topview(runs: dict, path: Path, gait) -> Path:
    """CoM top view (thesis "CoM trajectory (top view)"): one line per run, segments marked."""
    from nao_gait_nodes.evaluation.plots import plt, save_figure   # matplotlib on the Agg backend
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for label, log in runs.items():
        ax.plot(log.com[:, 0], log.com[:, 1], lw=1.2, label=label + (f" (fell at {log.fallen:.1f} s)" if log.fallen else ""))
        ax.plot(log.l_sole[::40, 0], log.l_sole[::40, 1], ".", ms=1.5, color="0.6")
        ax.plot(log.r_sole[::40, 0], log.r_sole[::40, 1], ".", ms=1.5, color="0.8")
    t = float(gait.cfg["start_delay_s"])
    first = next(iter(runs.values()))
    for name, n in zip(gait.segment_names, gait.segment_samples):
        i = min(np.searchsorted(first.t, t), len(first.t) - 1)
        ax.annotate(name, first.com[i, :2], fontsize=8)
        t += (n - 1) * gait.dt
    ax.set_xlabel("x [m] (forward)")
    ax.set_ylabel("y [m] (left)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("dmp gait: 10 straight + 20 sideward steps + kick\nCoM top view (soles dotted)", fontsize=9)
    ax.legend(fontsize=7)
    return save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    """Run the thesis's scenario with the learned primitives, print its figures, plot the CoM."""
    import argparse
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument("--weights", action="append", default=[],
                    help="an .npz of improved weights (from `learn`); repeat to compare; the learned-from-"
                         "demonstration primitives are always run first")
    ap.add_argument("--out", default="results/learning", help="output folder (default %(default)s)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    runs, figs = {}, {}
    gait = None
    for label, w in [("from demonstrations", None)] + [(f"PoWER: {Path(w).name}", w) for w in a.weights]:
        print(f"scenario: running {label} ...", flush=True)
        log, gait = run(w)
        runs[label] = log
        figs[label] = figures(log, gait)
        print(f"scenario: {label}: {json.dumps(figs[label])}", flush=True)
    p = com_topview(runs, out / "dmp_com_topview.png", gait)
    (out / "scenario.json").write_text(json.dumps(figs, indent=1))
    print(f"scenario: wrote {p} and {out / 'scenario.json'}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
