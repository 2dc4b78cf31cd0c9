"""Plots of the mode planner push experiments (matplotlib, Agg), like seed 001 Figs. 10-11:

* timeline.png: per experiment (variant c, largest survived and first fallen impulse): the
  reference support (left / right / double / flight) over time, the selected mode per planner
  cycle, and the inclination (torso pitch and roll = z0 Δθ's angle) with the push marked;
* capability_map.png: the largest survived impulse [N s/kg] per experiment (push direction and
  phase) and variant, against ASIMO's 0.58 N s/kg and the 0.6 N s/kg goal.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MODE_Y = {"walk": 0, "run": 1, "hop": 2}


def timeline(path: Path, sweeps, mass_kg: float) -> None:
    picks = [(s["scenario"], lab, r) for s in sweeps if s["variant"] == "c"
             for lab, r in (("survived", s["example"]), ("fell", s["first_fall"])) if r is not None]
    if not picks:
        return
    fig, axes = plt.subplots(3, len(picks), figsize=(4.2 * len(picks), 7), sharex="col", squeeze=False)
    for j, (scen, lab, r) in enumerate(picks):
        t = np.asarray(r["t"])
        push = r["scenario"].get("push")
        J = push["force_N"] if push else None
        imp = (max(abs(v) for v in J) * push["duration_s"]) if push else 0.0
        ax = axes[0, j]
        ax.step(t, r["support"], where="post", lw=1)
        ff = np.asarray(r["foot_force"])
        air = np.all(ff < 0.05 * mass_kg * 9.81, axis=1)
        ax.fill_between(t, -1.2, 1.2, where=air, color="tab:red", alpha=0.3, step="post", label="both feet unloaded")
        ax.set_yticks([-1, 0, 1], ["right", "double", "left"])
        ax.set_title(f"{scen}, (c), {imp:.2f} N s: {lab}", fontsize=9)
        ax = axes[1, j]
        h = r["history"] or []
        ax.step([x["t_s"] for x in h], [MODE_Y[x["selected"]] for x in h], where="post", color="k", lw=1)
        ax.set_yticks(list(MODE_Y.values()), list(MODE_Y))
        ax.set_ylabel("selected mode")
        ax = axes[2, j]
        rpy = np.degrees(np.asarray(r["torso_rpy"]))
        ax.plot(t, rpy[:, 1], label="pitch")
        ax.plot(t, rpy[:, 0], label="roll")
        ax.set_ylabel("inclination [deg]")
        ax.set_xlabel("t [s]")
        for a in axes[:, j]:
            if push:
                a.axvspan(push["t_s"], push["t_s"] + push["duration_s"], color="tab:orange", alpha=0.3)
            if r["fallen"] is not None:
                a.axvline(r["fallen"], color="tab:red", ls="--")
        if j == 0:
            axes[2, 0].legend(fontsize=8)
            axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def capability_map(path: Path, rows) -> None:
    scens = sorted({r["scenario"] for r in rows})
    variants = sorted({r["variant"] for r in rows})
    fig, ax = plt.subplots(figsize=(7, 3.5))
    w = 0.8 / max(len(variants), 1)
    for i, v in enumerate(variants):
        ys = [next((r["impulse_Ns_per_kg"] for r in rows if r["scenario"] == s and r["variant"] == v), 0.0)
              for s in scens]
        ax.bar(np.arange(len(scens)) + i * w, ys, w, label=f"({v})")
    ax.axhline(0.58, color="k", ls="--", lw=1, label="ASIMO forward 0.58 N s/kg")
    ax.axhline(0.6, color="tab:red", ls=":", lw=1, label="goal 0.6 N s/kg")
    ax.set_xticks(np.arange(len(scens)) + 0.4 - w / 2, scens)
    ax.set_ylabel("survived impulse [N s/kg]")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
