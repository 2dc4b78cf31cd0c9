"""ZMP preview control gait (Kajita et al., ICRA 2003), ROS-free.

Cart-table model (thesis slide "Cart-table model (1)"): ``m_c·d̈·(d − p) − m_c·g·h = 0`` as
printed is dimensionally inconsistent; the torque balance about the ZMP of Kajita's cart-table is
``m_c·g·(d − p) − m_c·d̈·h = 0``, i.e. ``p = d − (h/g)·d̈`` (the output equation on the next slide),
which is what is implemented.

Discrete state space (slide "Cart-table model (2)", sampling T_s): the slide writes the left side
as ``[v a j](k+1)``, which is garbled; implemented is Kajita's

    x(k+1) = A x(k) + B u(k),  x = [d, v, a]^T, u = jerk,
    A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],  B = [T³/6, T²/2, T]^T,
    p(k) = C x(k),  C = [1, 0, −h/g].

Optimal preview controller (Katayama et al. 1985 augmented-system form, as in Kajita 2003):

    u(k) = −G_e Σ_{i=0..k} e(i) − G_x x(k) − Σ_{l=1..N} G_r(l) r(k+l),   e = p − r,

with the cost J = Σ Q_e e² + Δxᵀ Q_x Δx + R Δu². The thesis slide prints "+G_e Σ e"; that is the
same law with the error taken as e = r − p. With P the solution of the discrete Riccati equation
of the augmented system Ã = [[1, CA], [0, A]], B̃ = [CB; B], Ĩ = [1, 0, 0, 0]ᵀ, F̃ = [CA; A]:

    G_e = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ P Ĩ,   G_x = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ P F̃,
    G_r(1) = −G_e,   G_r(l) = (R + B̃ᵀPB̃)⁻¹ B̃ᵀ X(l−1),
    X(1) = −Ã_cᵀ P Ĩ,  X(l) = Ã_cᵀ X(l−1),   Ã_c = Ã − B̃ (R + B̃ᵀPB̃)⁻¹ B̃ᵀ P Ã.

End of the reference (thesis slide "Preview controller (3)"): (1) ``reserve``: keep the
reference at its final value for N samples beyond the last step; (2) ``long_horizon``: plan the
reference over a horizon longer than the simulated time (never padded; too short is an error).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np
from scipy.linalg import solve_discrete_are

from nao_gait_nodes.gaits.footsteps import FootstepPlanner, load_config
from nao_gait_nodes.gaits.gait_api import Plan, RobotState

STRATEGIES = ("reserve", "long_horizon")


def cart_table_matrices(T_s: float, h: float, g: float):
    """(A, B, C) of the discrete cart-table model (Kajita 2003 eq. 8-9)."""
    if T_s <= 0 or h <= 0 or g <= 0:
        raise ValueError(f"T_s, h and g must be > 0 (got {T_s}, {h}, {g})")
    A = np.array([[1.0, T_s, T_s * T_s / 2.0], [0.0, 1.0, T_s], [0.0, 0.0, 1.0]])
    B = np.array([[T_s ** 3 / 6.0], [T_s * T_s / 2.0], [T_s]])
    C = np.array([[1.0, 0.0, -h / g]])
    return A, B, C


def cart_table_zmp(d, dd_acc, h: float, g: float):
    """ZMP of the cart-table: p = d − (h/g)·d̈."""
    return np.asarray(d) - (h / g) * np.asarray(dd_acc)


class PreviewController:
    """Gains and stepping of the optimal preview controller for one horizontal axis
    (the same gains serve x and y: the axes are decoupled)."""

    def __init__(self, T_s: float, h: float, g: float, Q_e: float, Q_x: float, R: float, N: int):
        if N < 1 or R <= 0 or Q_e < 0 or Q_x < 0:
            raise ValueError(f"need N >= 1, R > 0, Q_e >= 0, Q_x >= 0 (got N={N}, R={R}, "
                             f"Q_e={Q_e}, Q_x={Q_x})")
        self.T_s, self.h, self.g, self.N = float(T_s), float(h), float(g), int(N)
        A, B, C = cart_table_matrices(T_s, h, g)
        self.A, self.B, self.C = A, B, C
        At = np.zeros((4, 4))
        At[0, 0] = 1.0
        At[0, 1:] = (C @ A)[0]
        At[1:, 1:] = A
        Bt = np.vstack([C @ B, B])
        It = np.array([[1.0], [0.0], [0.0], [0.0]])
        Ft = np.vstack([C @ A, A])
        Qt = np.diag([Q_e, Q_x, Q_x, Q_x])
        P = solve_discrete_are(At, Bt, Qt, np.array([[R]]))
        S = float(R + (Bt.T @ P @ Bt)[0, 0])
        self.G_e = float((Bt.T @ P @ It)[0, 0]) / S
        self.G_x = (Bt.T @ P @ Ft)[0] / S
        Ac = At - Bt @ (Bt.T @ P @ At) / S
        G_r = np.empty(self.N)
        G_r[0] = -self.G_e
        X = -Ac.T @ P @ It
        for l in range(1, self.N):
            G_r[l] = float((Bt.T @ X)[0, 0]) / S
            X = Ac.T @ X
        self.G_r = G_r
        self.P = P

    def control(self, x: np.ndarray, e_sum, r_future: np.ndarray):
        """u(k) = −G_e Σe − G_x x(k) − Σ_{l=1..N} G_r(l) r(k+l). x: (3,) or (3, m) for m axes;
        r_future: (N,) or (N, m)."""
        return -self.G_e * e_sum - self.G_x @ x - self.G_r @ r_future

    def run(self, ref, x0=None, strategy: str = "reserve", n_steps: Optional[int] = None):
        """Track a ZMP reference ``ref`` (n,) or (n, m) from state x0 ((3,) or (3, m)).

        strategy "reserve": n_steps defaults to len(ref); the reference is held at its final
        value for N samples beyond its end. "long_horizon": ``ref`` must reach N samples beyond
        the n_steps simulated (ValueError otherwise). Returns dict of arrays x (n, 3[, m]),
        p (n[, m]), u (n[, m]) at samples k = 0..n−1 (state before u(k))."""
        if strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
        ref = np.asarray(ref, dtype=float)
        squeeze = ref.ndim == 1
        if squeeze:
            ref = ref[:, None]
        n_ref, m = ref.shape
        if strategy == "reserve":
            n = n_ref if n_steps is None else int(n_steps)
            if n > n_ref:
                raise ValueError("reserve: n_steps cannot exceed the reference length")
            ref = np.vstack([ref[:n], np.repeat(ref[n - 1:n], self.N, axis=0)])
        else:
            n = n_ref - self.N if n_steps is None else int(n_steps)
            if n < 1 or n_ref < n + self.N:
                raise ValueError(f"long_horizon: the reference ({n_ref} samples) must reach "
                                 f"N={self.N} samples beyond the {n} simulated ones")
        x = np.zeros((3, m)) if x0 is None else np.array(x0, dtype=float).reshape(3, -1) * np.ones((3, m))
        e_sum = np.zeros(m)
        xs, ps, us = np.empty((n, 3, m)), np.empty((n, m)), np.empty((n, m))
        for k in range(n):
            p = (self.C @ x)[0]
            e_sum = e_sum + (p - ref[k])
            u = self.control(x, e_sum, ref[k + 1:k + 1 + self.N])
            xs[k], ps[k], us[k] = x, p, u
            x = self.A @ x + self.B @ u[None, :]
        if squeeze:
            return {"x": xs[:, :, 0], "p": ps[:, 0], "u": us[:, 0]}
        return {"x": xs, "p": ps, "u": us}


class ZmpPreviewGait:
    """GaitGenerator "zmp_preview": footsteps -> ZMP reference -> preview control -> CoM."""

    name = "zmp_preview"

    def __init__(self, config: Optional[dict] = None):
        self.cfg = load_config("zmp_preview", config)
        c = self.cfg
        self.h = float(c["com_height_m"])
        self.g = float(c["g_mps2"])
        self.T_s = float(c["T_s"])
        self.ctrl = PreviewController(self.T_s, self.h, self.g, float(c["Q_e"]), float(c["Q_x"]),
                                      float(c["R"]), int(c["N"]))
        self.footsteps = FootstepPlanner(c["footsteps"] or None)
        self.omega = math.sqrt(self.g / self.h)
        self._x = None

    def reset(self, state: RobotState, l_sole: np.ndarray, r_sole: np.ndarray) -> None:
        t = float(state.t_s)
        self.footsteps.reset(l_sole, r_sole, t)
        self.footsteps.set_time(t)
        self._x = np.zeros((3, 2))
        self._x[0] = self.footsteps.zmp_reference([t])[0]   # CoM above the initial ZMP reference
        self._e = np.zeros(2)
        # the same model without the virtual accelerations (use_virtual_torque): x - x_nom is the
        # displacement the hand-off has made, bounded by virtual_dcm_limit_m (_fold_virtual)
        self._x_nom, self._e_nom = self._x.copy(), self._e.copy()
        self._k0 = t          # time of sample 0 of the model
        self._k = 0           # model sample index (time = _k0 + _k*T_s)
        self._ground_z = 0.5 * (float(l_sole[2]) + float(r_sole[2]))

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        self.footsteps.set_command(vx, vy, wz)

    def _t(self, k):
        return self._k0 + k * self.T_s

    def _advance(self, x, e, k, n, ref):
        """n preview steps from sample k; ref holds samples k..k+n+N. Returns x, e, per-step (x, u)."""
        N = self.ctrl.N
        xs, us = [], []
        for i in range(n):
            p = (self.ctrl.C @ x)[0]
            e = e + (p - ref[i])
            u = self.ctrl.control(x, e, ref[i + 1:i + 1 + N])
            xs.append(x)
            us.append(u)
            x = self.ctrl.A @ x + self.ctrl.B @ u[None, :]
        return x, e, xs, us

    def _advance_displacement(self, d, n):
        """n steps of the hand-off's model displacement d = x - x_nom (3, 2) under the preview
        servo's state feedback alone, u_d = -G_x d (the reference and the integral error are the
        undisplaced model's; see _advance_handoff). Returns d, per-step (d, u_d)."""
        ds, us = [], []
        for _ in range(n):
            u = -self.ctrl.G_x @ d
            ds.append(d)
            us.append(u)
            d = self.ctrl.A @ d + self.ctrl.B @ u[None, :]
        return d, ds, us

    def _advance_handoff(self, x_nom, e_nom, d, k, n, ref):
        """The folded model x = x_nom + d over n steps, with the servo's integral error Σe kept on
        the undisplaced model (virtual_integral false): by linearity its input is u_nom - G_x d.
        Why: Σe exists to track the ZMP reference without offset; fed with the ZMP the servo makes
        to return a hand-off displacement it overshoots, a DCM displacement ξ comes back through
        -0.89 ξ after 0.16 s (-0.14 ξ without it; tests/test_handoff.py), near the step period, so
        the per-step virtual torques of alternating sign pile up at virtual_dcm_limit_m (docs/walking_notes.md
        "Virtual-torque hand-off per gait"). Returns x, x_nom, e_nom, d, per-step (x, u)."""
        x_nom, e_nom, xs_n, us_n = self._advance(x_nom, e_nom, k, n, ref)
        d, ds, uds = self._advance_displacement(d, n)
        return (x_nom + d, x_nom, e_nom, d, [a + b for a, b in zip(xs_n, ds)],
                [a + b for a, b in zip(us_n, uds)])

    def _fold_virtual(self, a_v: np.ndarray, dt: float) -> None:
        """Honda §III-B: the mean virtual CoM acceleration τ_virt/(m z_0) of the last ``dt`` s
        displaces the model (velocity a_v·dt, position a_v·dt²/2), with the model's DCM
        displacement ξ_d = δc + δċ/ω (against the undisplaced model x_nom) bounded per axis by
        virtual_dcm_limit_m. Without the bound the hand-off runs away: the preview servo answers a
        displacement with a ZMP excursion beyond it (to bring the CoM back on fixed footsteps),
        that ZMP leaves the support polygon, the stabilizer cannot realise it, and the unrealised
        part comes back as more virtual torque (measured, docs/walking_notes.md "Virtual-torque hand-off")."""
        self._x[1] += a_v * dt
        self._x[0] += 0.5 * a_v * dt * dt
        lim = float(self.cfg["virtual_dcm_limit_m"])
        if lim > 0:
            # the displacement (x - x_nom, e - e_nom) evolves on its own under the linear closed
            # loop (the reference cancels), so scaling all of it keeps the model a trajectory of it
            d, de = self._x - self._x_nom, self._e - self._e_nom
            xi = d[0] + d[1] / self.omega
            s = np.where(np.abs(xi) > lim, lim / np.maximum(np.abs(xi), 1e-12), 1.0)
            self._x = self._x_nom + d * s
            self._e = self._e_nom + de * s

    def plan(self, t_s: float, state: RobotState) -> Plan:
        if self._x is None:
            raise ValueError("ZmpPreviewGait.reset() must be called before plan()")
        c = self.cfg
        fp = self.footsteps
        fp.set_time(t_s)
        N = self.ctrl.N
        # commit the model up to the last sample at or before t_s
        n_commit = max(0, int(math.floor((t_s - self._t(self._k)) / self.T_s + 1e-9)))
        if n_commit:
            ks = self._k + np.arange(n_commit + N + 1)
            ref = fp.zmp_reference(self._t(ks))
            if c["use_virtual_torque"] and not c["virtual_integral"]:
                self._x, self._x_nom, self._e_nom, _, _, _ = self._advance_handoff(
                    self._x_nom, self._e_nom, self._x - self._x_nom, self._k, n_commit, ref)
                self._e = self._e_nom.copy()
            else:
                self._x, self._e, _, _ = self._advance(self._x, self._e, self._k, n_commit, ref)
                if c["use_virtual_torque"]:
                    self._x_nom, self._e_nom, _, _ = self._advance(self._x_nom, self._e_nom, self._k, n_commit, ref)
            self._k += n_commit
        pred = getattr(state, "predicted", None) if c["use_virtual_torque"] else None
        if pred is not None and pred.get("virt_acc") is not None:
            self._fold_virtual(np.asarray(pred["virt_acc"], dtype=float)[:2], float(pred.get("virt_dt_s", 0.0)))
        # predicted trajectory from the committed sample on
        n_pred = int(math.ceil(float(c["plan_horizon_s"]) / self.T_s)) + 1
        ks = self._k + np.arange(n_pred + N + 1)
        ref = fp.zmp_reference(self._t(ks))
        if c["use_virtual_torque"] and not c["virtual_integral"]:
            *_, xs, us = self._advance_handoff(self._x_nom.copy(), self._e_nom.copy(), self._x - self._x_nom,
                                               self._k, n_pred, ref)
        else:
            _, _, xs, us = self._advance(self._x.copy(), self._e.copy(), self._k, n_pred, ref)
        # dense samples: exact constant-jerk cubic inside each T_s interval
        dt = float(c["plan_sample_dt_s"])
        sub = max(1, int(round(self.T_s / dt)))
        taus = np.arange(sub) * (self.T_s / sub)
        n = n_pred * sub
        ts = np.empty(n)
        com = np.empty((n, 3))
        vel = np.empty((n, 2))
        acc = np.empty((n, 2))
        # sample r = i*sub + j: interval i (state xs[i], jerk us[i]) at tau_j; whole columns at once,
        # each element by the same operations in the same order as a loop over (i, j) would
        X = np.asarray(xs)                  # (n_pred, 3, 2)
        U = np.asarray(us)                  # (n_pred, 2)
        t_i = self._t(self._k + np.arange(n_pred))
        for j, tau in enumerate(taus):
            ts[j::sub] = t_i + tau
            com[j::sub, :2] = X[:, 0] + X[:, 1] * tau + X[:, 2] * tau ** 2 / 2 + U * tau ** 3 / 6
            vel[j::sub] = X[:, 1] + X[:, 2] * tau + U * tau ** 2 / 2
            acc[j::sub] = X[:, 2] + U * tau
        com[:, 2] = self._ground_z + self.h
        zmp = cart_table_zmp(com[:, :2], acc, self.h, self.g)
        dcm = com[:, :2] + vel / self.omega
        feet = [fp.feet_at(t) for t in ts]
        l = np.array([f[0] for f in feet])
        r = np.array([f[1] for f in feet])
        sup = np.array([f[2] for f in feet], dtype=float)
        return Plan(t_s=ts, com=com, zmp=zmp, dcm=dcm, l_sole=l, r_sole=r, support=sup,
                    com_vel=np.column_stack([vel, np.zeros(n)]), zmp_ref=fp.zmp_reference(ts))
