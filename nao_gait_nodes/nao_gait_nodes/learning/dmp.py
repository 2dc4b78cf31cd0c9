"""Dynamic Movement Primitives as the thesis writes them (slides "Dynamic movement primitives",
"Imitation learning", "Temporal scaling", "Primitives concatenation"; Schaal 2006). ROS-free.

One DMP per joint (columns of y), all sharing the canonical system:

* canonical system  ẋ = −α_x x / τ, x(0) = 1; sampled exactly, x_j = exp(−α_x t_j / τ)
  (the slides give only the ODE; its exact solution is used so x is the same at any Δt);
* transformation system  τ² ÿ = α_y (β_y (y_g − y) − τ ẏ) + f,  α_y = 4 β_y (critically damped);
  the slide prints "− τ y(t)" inside the bracket; the damping term is −τ ẏ as in Schaal 2006 and as
  the slides' own Algorithm 2 and stability matrix use it;
* forcing term  f(x) = Σ w_i Ψ_i(x) / Σ Ψ_i(x) · x (y_g − y_0),  Ψ_i(x) = exp(−h_i (x − c_i)²),
  N_bf Gaussians with centres c_i equally spaced in time (so in x: c_i = exp(−α_x t_i / T));
* weights by the thesis's LWR formula  w_i = sᵀ Γ_i f_G / (sᵀ Γ_i s),  s_j = x_j (y_DT − y_D1),
  Γ_i = diag(Ψ_i(x_j)),  f_G = ÿ_D − α_y (β_y (y_DT − y_D) − ẏ_D)  (minimiser of the slide's J_i);
* regeneration by Algorithm 2 (explicit Euler, step Δt):
  ÿ_{j−1} = (α_y (β_y (y_DT − y_{j−1}) − τ ẏ_{j−1}) + f(x_{j−1})) / τ²,
  ẏ_j = ẏ_{j−1} + ÿ_{j−1} Δt,  y_j = y_{j−1} + ẏ_{j−1} Δt.
  The slide's line 3 prints "− f(x_{j−1})": with the slides' own f_G and transformation system
  (+ f) that sign would regenerate a different curve, so + f is implemented (Schaal 2006);
* temporal scaling: the same primitive over τ·(T−1) steps of Δt; the thesis's bounds are checked:
  α_y Δt / 4 < τ (explicit Euler: the iteration matrix has the double eigenvalue 1 − α_y Δt/(2τ))
  and the physical bound 0.5 ≤ τ;
* concatenation by Algorithm 3: from the second primitive on, y_1 = the previous primitive's end,
  ẏ_1 = ÿ_1 = 0, then Algorithm 2.

Where this differs from the maintained ``movement_primitives`` library (Fabisch; Ijspeert et al.
2013 form), used as a cross-check in tests/test_learning_dmp.py: that library scales f by x only
(no (y_g − y_0) factor, which degenerates when the start equals the goal), learns the weights by
one ridge regression over all basis functions instead of N_bf independent LWR fits, integrates
with its own internal step (``int_dt``) and spaces the centres in x differently.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from .skeleton import learning_config


def dmp_config(overrides: Optional[dict] = None) -> dict:
    return learning_config({"dmp": overrides} if overrides else None)["dmp"]


def euler_tau_bound(alpha_y: float, dt_s: float) -> float:
    """The thesis's numerical bound: explicit Euler is stable for τ > α_y Δt / 4."""
    return alpha_y * dt_s / 4.0


@dataclass
class DMP:
    """Learned primitive for n joints: weights (N_bf, n), y0 / goal (n,), demo duration, Δt."""
    weights: np.ndarray
    y0: np.ndarray
    goal: np.ndarray
    duration_s: float
    dt_s: float
    alpha_y: float
    alpha_x: float
    centres: np.ndarray       # c_i in x
    widths: np.ndarray        # h_i
    name: str = ""

    @property
    def beta_y(self) -> float:
        return self.alpha_y / 4.0      # critically damped (thesis)

    @property
    def n_samples(self) -> int:
        return int(round(self.duration_s / self.dt_s)) + 1

    def scale(self) -> np.ndarray:
        """The spatial scaling term (y_g − y_0) of the forcing term."""
        return self.goal - self.y0

    def psi(self, x) -> np.ndarray:
        x = np.asarray(x, float)
        return np.exp(-self.widths * (x[..., None] - self.centres) ** 2)

    def forcing(self, x, weights: Optional[np.ndarray] = None) -> np.ndarray:
        """f(x) (m, n) = Σ w_i Ψ_i / Σ Ψ_i · x (y_g − y_0)."""
        w = self.weights if weights is None else weights
        P = self.psi(x)                                    # (m, N)
        return (P @ w) / P.sum(axis=-1, keepdims=True) * (np.asarray(x, float)[..., None] * self.scale())

    def canonical(self, t_s, tau: float = 1.0) -> np.ndarray:
        """x(t) = exp(−α_x t / τ), the solution of ẋ = −α_x x / τ, x(0) = 1, with t in [s]."""
        return np.exp(-self.alpha_x * np.asarray(t_s, float) / (tau * self.duration_s))

    def copy_with(self, weights: np.ndarray) -> "DMP":
        return DMP(np.array(weights, float), self.y0.copy(), self.goal.copy(), self.duration_s, self.dt_s,
                   self.alpha_y, self.alpha_x, self.centres, self.widths, self.name)

    def to_dict(self) -> dict:
        return {k: np.asarray(getattr(self, k)) for k in ("weights", "y0", "goal", "centres", "widths")} | {
            "duration_s": self.duration_s, "dt_s": self.dt_s, "alpha_y": self.alpha_y, "alpha_x": self.alpha_x,
            "name": self.name}

    @classmethod
    def from_dict(cls, d: dict) -> "DMP":
        return cls(np.asarray(d["weights"], float), np.asarray(d["y0"], float), np.asarray(d["goal"], float),
                   float(d["duration_s"]), float(d["dt_s"]), float(d["alpha_y"]), float(d["alpha_x"]),
                   np.asarray(d["centres"], float), np.asarray(d["widths"], float), str(d.get("name", "")))


def learn(y_demo: np.ndarray, dt_s: float, config: Optional[dict] = None, n_basis: Optional[int] = None,
          name: str = "") -> DMP:
    """Imitation learning (thesis "Calculating the weights"): y_demo (T, n) sampled every dt_s.

    ẏ_D, ÿ_D by central differences (np.gradient); f_G and the LWR weights as the module
    docstring. ``n_basis`` default: ``basis_per_s`` × duration (config)."""
    c = dmp_config(config)
    y = np.asarray(y_demo, float)
    if y.ndim == 1:
        y = y[:, None]
    if len(y) < 3 or not np.all(np.isfinite(y)):
        raise ValueError("a demonstration needs >= 3 finite samples")
    T = len(y)
    dur = (T - 1) * dt_s
    ay, ax = float(c["alpha_y"]), float(c["alpha_x"])
    by = ay / 4.0
    N = int(n_basis or max(2, round(float(c["basis_per_s"]) * dur)))
    t = np.arange(T) * dt_s
    x = np.exp(-ax * t / dur)
    centres = np.exp(-ax * np.linspace(0.0, 1.0, N))
    gap = np.abs(np.diff(centres))
    gap = np.append(gap, gap[-1])
    # Ψ_i and Ψ_{i+1} cross at the midpoint with value `overlap`: h_i = −ln(overlap) / (gap_i / 2)²
    widths = -math.log(float(c["basis_width_overlap"])) / (0.5 * gap) ** 2
    yd = np.gradient(y, dt_s, axis=0)
    ydd = np.gradient(yd, dt_s, axis=0)
    y0, g = y[0].copy(), y[-1].copy()
    fG = ydd - ay * (by * (g - y) - yd)                  # thesis: f_G = ÿ_D − α_y(β_y(y_DT − y_D) − ẏ_D)
    scale = g - y0
    if np.any(np.abs(scale) < 1e-12):
        raise ValueError("the thesis's forcing term needs y_g != y_0 for every joint "
                         f"(joints {np.flatnonzero(np.abs(scale) < 1e-12).tolist()} start where they end)")
    s = x[:, None] * scale                               # s_j = x_j (y_DT − y_D1), per joint
    P = np.exp(-widths * (x[:, None] - centres) ** 2)    # (T, N): Γ_i diagonals
    w = (P.T @ (s * fG)) / (P.T @ (s * s))               # w_i = sᵀΓ_i f_G / sᵀΓ_i s
    return DMP(w, y0, g, dur, float(dt_s), ay, ax, centres, widths, name)


def check_tau(tau: float, alpha_y: float, dt_s: float, tau_min: float) -> None:
    """Raise ValueError outside the thesis's bounds α_y Δt / 4 < τ and τ_min (0.5) ≤ τ."""
    b = euler_tau_bound(alpha_y, dt_s)
    if not tau > b:
        raise ValueError(f"tau = {tau} violates the explicit-Euler bound alpha_y*dt/4 = {b:.4f} < tau")
    if tau < tau_min:
        raise ValueError(f"tau = {tau} is below the physical execution bound {tau_min} <= tau")


def regenerate(dmp: DMP, tau: float = 1.0, dt_s: Optional[float] = None, y_start: Optional[np.ndarray] = None,
               weights: Optional[np.ndarray] = None, enforce_bounds: bool = True,
               tau_min: Optional[float] = None) -> np.ndarray:
    """Algorithm 2 (explicit Euler): (m, n) positions, m = round(τ (T−1)) + 1 samples every Δt.

    y_start: Algorithm 3's initial value (the previous primitive's end); default y_D1.
    enforce_bounds: raise outside the thesis's τ bounds (off only to show the divergence)."""
    dt = float(dt_s or dmp.dt_s)
    if enforce_bounds:
        check_tau(tau, dmp.alpha_y, dt, float(dmp_config()["tau_min"] if tau_min is None else tau_min))
    m = int(round(tau * dmp.duration_s / dt)) + 1
    x = dmp.canonical(np.arange(m) * dt, tau)
    f = dmp.forcing(x, weights)
    ay, by = dmp.alpha_y, dmp.beta_y
    n = len(dmp.goal)
    y = np.empty((m, n))
    y[0] = dmp.y0 if y_start is None else np.asarray(y_start, float)
    yd = np.zeros(n)
    g = dmp.goal
    with np.errstate(over="ignore", invalid="ignore"):
        for j in range(1, m):
            ydd = (ay * (by * (g - y[j - 1]) - tau * yd) + f[j - 1]) / tau ** 2
            y[j] = y[j - 1] + yd * dt                   # y_j = y_{j−1} + ẏ_{j−1} Δt
            yd = yd + ydd * dt                          # ẏ_j = ẏ_{j−1} + ÿ_{j−1} Δt
    return y


def concatenate(dmps: Sequence[DMP], tau=1.0, dt_s: Optional[float] = None,
                weights: Optional[Sequence[Optional[np.ndarray]]] = None, y_start=None) -> List[np.ndarray]:
    """Algorithm 3: each primitive from the second on starts at the previous one's end value
    (ẏ = ÿ = 0). ``tau``: one temporal scaling for all, or one per primitive. Returns the list of
    regenerated segments; the first sample of segment k+1 equals the last of segment k."""
    taus = [float(tau)] * len(dmps) if np.ndim(tau) == 0 else [float(t) for t in tau]
    if len(taus) != len(dmps):
        raise ValueError(f"{len(taus)} tau values for {len(dmps)} primitives")
    out = []
    prev = y_start
    for k, d in enumerate(dmps):
        w = None if weights is None else weights[k]
        seg = regenerate(d, taus[k], dt_s, y_start=prev, weights=w)
        out.append(seg)
        prev = seg[-1]
    return out
