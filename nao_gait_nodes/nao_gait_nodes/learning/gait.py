"""The ``dmp`` gait: learned primitives played on the robot (thesis "Robot execution", "Model:
Walk2014"). ROS-free; a :class:`~nao_gait_nodes.gaits.gait_api.GaitGenerator` of the gait registry.

At construction the primitives named in ``config/learning.yaml`` ``gait.primitives`` (default the
thesis's scenario: 10 straight steps, 20 sideward steps, a kick) are learned from the generated
Kinect demonstrations (:mod:`.skeleton` -> :mod:`.mapping` -> :func:`.dmp.learn`), or loaded from a
``weights_file`` written by ``learn`` (PoWER), and concatenated by Algorithm 3 (:func:`.dmp.concatenate`)
into one joint-space trajectory of the 12 leg joints.

Played on the existing contract: the plan layout carries the soles and the CoM, and the stabilizer
executes any plan through the leg IK, so the joint angles are turned into that layout by the NAO's
forward kinematics (:meth:`LegKinematics.fk`, torso upright): the lower foot is the support and
stays where it is in the world, the torso and the other foot move by the primitive's angles; the CoM
is the torso plus the model's fixed CoM offset. The stabilizer's IK maps the soles back to the same
leg angles (IK∘FK is the identity on the flat-footed demonstrations; tested), and keeps the robot
balanced. As in the thesis ("Model: Walk2014") Walk2014's feedback is added: its filtered-gyro
offsets on the support ankle, through :class:`nao_gait_nodes.gaits.walk2014.FirstOrderFilter` with the
gains of ``config/walk2014.yaml`` (the pitch gain: ``gait.walk2014_k_ankle_pitch`` in learning.yaml,
the one this gait was measured with, so a change of Walk2014's leaves it alone). Walk2014's FSR switching is not used: the primitives fix the
timing. The walk command is ignored: the primitives are the motion (``set_command`` only records it).
"""
from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np

from nao_gait_nodes import CONFIG_DIR
from nao_gait_nodes.gaits.footsteps import load_config, smooth01
from nao_gait_nodes.gaits.gait_api import Plan, RobotState, standing_plan
from nao_gait_nodes.control.kinematics import LegKinematics
from nao_gait_nodes.gaits.walk2014 import FirstOrderFilter
from . import dmp as D
from . import mapping, skeleton
from .skeleton import learning_config


@functools.lru_cache(maxsize=8)
def _learned(kind: str) -> D.DMP:
    """The primitive learned from the generated demonstration ``kind`` (default configuration)."""
    tk, obs, _ = skeleton.generate(kind)
    grid, q, _ = mapping.map_demonstration(tk, obs)
    return D.learn(q, float(grid[1] - grid[0]), name=kind)


def weights_file_path(weights_file: str) -> Path:
    """gait.weights_file as a path: as given when it exists (absolute, or relative to the working
    directory), else in the package's config directory (where the shipped PoWER weights live)."""
    if not isinstance(weights_file, (str, Path)):
        raise ValueError(f"gait.weights_file must be a file name (an .npz written by `learn`) or null, "
                         f"got {weights_file!r}")
    p = Path(weights_file)
    if p.is_file():
        return p
    q = CONFIG_DIR / p
    if not p.is_absolute() and q.is_file():
        return q
    raise ValueError(f"gait.weights_file {weights_file!r}: no such file (looked in the working directory"
                     f"{'' if p.is_absolute() else ' and in ' + str(CONFIG_DIR)}); an .npz written by `learn`, "
                     "or null for the primitives learned from the demonstrations")


def learned_primitives(names, weights_file: Optional[str] = None) -> List[D.DMP]:
    """The primitives ``names``; weights replaced by those in ``weights_file`` (.npz of ``learn``)."""
    dmps = [_learned(n) for n in names]
    if weights_file:
        data = np.load(weights_file_path(weights_file))
        out = []
        for d in dmps:
            key = f"weights_{d.name}"
            if key in data:
                w = np.asarray(data[key], float)
                if w.shape != d.weights.shape:
                    raise ValueError(f"{weights_file}: {key} has shape {w.shape}, expected {d.weights.shape}")
                d = d.copy_with(w)
            out.append(d)
        dmps = out
    return dmps


def swing_intervals(dz: np.ndarray, low_m: float, high_m: float):
    """Swing phases from the feet's height difference dz = z_left − z_right (torso frame): maximal
    runs with |dz| > low_m and one sign that reach |dz| > high_m somewhere (a real lift, not the
    noise of a standing pose). Returns [(start, end_exclusive, swing_side)] with side 'left' when
    the left foot is the higher one."""
    out = []
    m = len(dz)
    i = 0
    while i < m:
        if abs(dz[i]) > low_m:
            sgn = np.sign(dz[i])
            j = i
            while j < m and abs(dz[j]) > low_m and np.sign(dz[j]) == sgn:
                j += 1
            if np.max(np.abs(dz[i:j])) > high_m:
                out.append((i, j, "left" if sgn > 0 else "right"))
            i = j
        else:
            i += 1
    return out


def joints_to_layout(q: np.ndarray, dt_s: float, kin: LegKinematics, cfg: dict, l0, r0) -> Dict[str, np.ndarray]:
    """Leg angles (m, 12) every dt_s -> torso, CoM and sole poses in the world (see module doc).

    Contact rule: a sole on the ground stays where it landed (no slip); the support sole anchors
    the torso (torso = support sole − its FK); the swing sole follows the FK from the torso, blended
    (smooth step over the swing) from where it lifted off to where the FK puts it, and lands there.
    On noise-free demonstrations this is exactly the FK motion. l0, r0: the sole poses at the start.
    """
    m = len(q)
    hyp = 0.5 * (q[:, 0] + q[:, 6])                         # one HipYawPitch motor for both legs
    if cfg["hip_yaw_pitch"] == "zero":
        hyp = np.zeros(m)
    elif cfg["hip_yaw_pitch"] != "demonstrated":
        raise ValueError(f"gait.hip_yaw_pitch must be 'demonstrated' or 'zero', got {cfg['hip_yaw_pitch']!r}")
    rel = {"left": np.zeros((m, 4)), "right": np.zeros((m, 4))}
    for i in range(m):
        for side, sl in (("left", slice(0, 6)), ("right", slice(6, 12))):
            q6 = q[i, sl].copy()
            q6[0] = hyp[i]
            p, R = kin.fk(side, q6)
            rel[side][i] = [p[0], p[1], p[2], math.atan2(R[1, 0], R[0, 0])]
    z0 = 0.5 * (float(l0[2]) + float(r0[2]))
    # the start: the FK feet's midpoint on the reset soles' midpoint
    mid0 = 0.5 * (np.asarray(l0[:2], float) + np.asarray(r0[:2], float))
    t0xy = mid0 - 0.5 * (rel["left"][0, :2] + rel["right"][0, :2])
    t0z = z0 - 0.5 * (rel["left"][0, 2] + rel["right"][0, 2])
    landed = {s: np.array([t0xy[0] + rel[s][0, 0], t0xy[1] + rel[s][0, 1], z0, rel[s][0, 3]]) for s in rel}
    dz = rel["left"][:, 2] - rel["right"][:, 2]
    swings = swing_intervals(dz, float(cfg["single_support_height_m"]), float(cfg["swing_detect_height_m"]))
    torso = np.zeros((m, 3))
    feet = {"left": np.zeros((m, 4)), "right": np.zeros((m, 4))}
    support = np.zeros(m)
    anchor = "left"
    k_sw = 0
    for i in range(m):
        while k_sw < len(swings) and i >= swings[k_sw][1]:
            k_sw += 1
        cur = swings[k_sw] if k_sw < len(swings) and swings[k_sw][0] <= i else None
        if cur is not None:
            anchor = "right" if cur[2] == "left" else "left"
        aw = landed[anchor]
        torso[i, :2] = aw[:2] - rel[anchor][i, :2]
        torso[i, 2] = aw[2] - rel[anchor][i, 2]
        for side in ("left", "right"):
            if cur is not None and side == cur[2]:
                a, b = cur[0], cur[1]
                target = np.array([torso[i, 0] + rel[side][i, 0], torso[i, 1] + rel[side][i, 1],
                                   max(z0, torso[i, 2] + rel[side][i, 2]), rel[side][i, 3]])
                if i == a:                                 # lift-off: offset from the FK to the landed sole
                    off = landed[side] - target
                    off[2] = 0.0
                    feet["_off_" + side] = off
                w = 1.0 - smooth01(min(1.0, (i - a + 1) / max(1, b - a)))
                feet[side][i] = target + w * feet["_off_" + side]
                if i == b - 1:                             # touchdown: where the FK puts it at the next sample
                    nb = min(b, m - 1)
                    tb = aw[:2] - rel[anchor][nb, :2] + rel[side][nb, :2]
                    landed[side] = np.array([tb[0], tb[1], z0, rel[side][nb, 3]])
            else:
                feet[side][i] = landed[side]
        support[i] = 0.0 if cur is None else (1.0 if cur[2] == "right" else -1.0)
    com = torso + kin.com_offset                             # torso upright: fixed CoM offset
    return {"torso": torso, "com": com, "l_sole": feet["left"], "r_sole": feet["right"], "support": support}


def support_zmp_reference(lay: Dict[str, np.ndarray], offset_x_m: float) -> np.ndarray:
    """(m, 2) ZMP reference from the played feet: the support sole's centre (``offset_x_m`` ahead
    of the sole origin) in single support, linear in time between those points in double support,
    the feet's midpoint at the first and last sample (standing)."""
    sup = lay["support"]
    m = len(sup)
    ref = np.full((m, 2), np.nan)
    for side, key in ((1.0, "l_sole"), (-1.0, "r_sole")):
        s = sup == side
        ref[s] = lay[key][s, :2] + np.column_stack([np.cos(lay[key][s, 3]), np.sin(lay[key][s, 3])]) * offset_x_m
    for k in (0, m - 1):
        ref[k] = 0.5 * (lay["l_sole"][k, :2] + lay["r_sole"][k, :2]) + [offset_x_m, 0.0]
    idx = np.arange(m)
    good = np.isfinite(ref[:, 0])
    for a in range(2):
        ref[~good, a] = np.interp(idx[~good], idx[good], ref[good, a])
    return ref


def balanced_com(lay: Dict[str, np.ndarray], dt_s: float, method: str) -> np.ndarray:
    """The CoM the plan asks for (m, 3).

    ``fk``: the primitive's own (torso from the leg angles + the fixed CoM offset).
    ``zmp_preview``: the horizontal CoM re-planned by Kajita's preview control (the zmp_preview
    module's controller and weights, config/zmp_preview.yaml) so that the ZMP follows the played
    support feet (:func:`support_zmp_reference`); the primitives keep the feet and the CoM height.
    Needed because the Kinect noise in the hip angles moves the FK CoM by 1-2 cm off the support
    foot (measured: the ``fk`` CoM falls within 1.2 s)."""
    if method == "fk":
        return lay["com"].copy()
    if method != "zmp_preview":
        raise ValueError(f"gait.balance must be 'fk' or 'zmp_preview', got {method!r}")
    from nao_gait_nodes.gaits.zmp_preview import PreviewController
    zp = load_config("zmp_preview")
    fs = load_config("footsteps")
    Ts = float(zp["T_s"])
    ctrl = PreviewController(Ts, float(zp["com_height_m"]), float(zp["g_mps2"]), float(zp["Q_e"]),
                             float(zp["Q_x"]), float(zp["R"]), int(zp["N"]))
    ref = support_zmp_reference(lay, float(fs["zmp_offset_x_m"]))
    t = np.arange(len(ref)) * dt_s
    tk = np.arange(0.0, t[-1] + 1e-9, Ts)
    rk = np.column_stack([np.interp(tk, t, ref[:, a]) for a in range(2)])
    x0 = np.zeros((3, 2))
    x0[0] = rk[0]
    out = ctrl.run(rk, x0=x0)
    xs = out["x"]                                     # (n, 3, 2): position, velocity, acceleration
    com = lay["com"].copy()
    for a in range(2):
        com[:, a] = np.interp(t, tk, xs[:, 0, a])
    return com


class DmpGait:
    """GaitGenerator "dmp": the concatenated primitives as a plan (see the module docstring)."""

    name = "dmp"

    def __init__(self, config: Optional[dict] = None):
        self.cfg = learning_config({"gait": config} if config else None)["gait"]
        c = self.cfg
        self.kin = LegKinematics()
        self.dmps = learned_primitives(tuple(c["primitives"]), c["weights_file"])
        self.dt = float(c["dt_s"])
        tau = c["tau"]
        if isinstance(tau, dict):
            unknown = set(tau) - set(skeleton.DEMOS)
            if unknown:
                raise ValueError(f"gait.tau names unknown primitives {sorted(unknown)}; known: {skeleton.DEMOS}")
            tau = [float(tau.get(n, 1.0)) for n in c["primitives"]]
        segs = D.concatenate(self.dmps, tau=tau, dt_s=self.dt)
        self.segment_names = [d.name for d in self.dmps]
        self.segment_samples = [len(s) for s in segs]
        self.q = np.concatenate([segs[0]] + [s[1:] for s in segs[1:]])
        self.duration_s = (len(self.q) - 1) * self.dt
        w = load_config("walk2014")
        self._w14 = w
        self.k_c = math.sqrt(float(c["g_mps2"]) / float(c["com_height_m"]))
        self.gyro_filter = FirstOrderFilter(w["gyro_omega_c_radps"], w["gyro_dt_s"], "exact", y0=np.zeros(2))
        self._layout = None
        self._t0 = None
        self._t_last = None
        self.command = np.zeros(3)

    def reset(self, state: RobotState, l_sole: np.ndarray, r_sole: np.ndarray) -> None:
        l_sole = np.asarray(l_sole, float).reshape(-1)
        r_sole = np.asarray(r_sole, float).reshape(-1)
        if l_sole.shape != (4,) or r_sole.shape != (4,):
            raise ValueError("reset: l_sole and r_sole must be (x, y, z, yaw)")
        lay = joints_to_layout(self.q, self.dt, self.kin, self.cfg, l_sole, r_sole)
        lay["com_fk"] = lay["com"]
        lay["com"] = balanced_com(lay, self.dt, self.cfg["balance"])
        t = np.arange(len(self.q)) * self.dt
        vel = np.gradient(lay["com"][:, :2], t, axis=0)
        acc = np.gradient(vel, t, axis=0)
        lay["com_vel"] = np.column_stack([vel, np.gradient(lay["com"][:, 2], t)])
        lay["zmp"] = lay["com"][:, :2] - acc / self.k_c ** 2      # LIPM relation p = c − c̈/k_c², as walk2014
        lay["dcm"] = lay["com"][:, :2] + vel / self.k_c
        self._layout = lay
        self._t0 = float(state.t_s) + float(self.cfg["start_delay_s"])
        self._stand = (l_sole, r_sole)
        self._t_last = None
        self.gyro_filter.reset(np.zeros(2))

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        self.command = np.array([vx, vy, wz], float)     # recorded only: the primitives are the motion

    @property
    def layout(self) -> Dict[str, np.ndarray]:
        """The whole played trajectory (torso, com, soles, support, zmp, dcm) from t0 on, every dt_s."""
        return self._layout

    def plan(self, t_s: float, state: RobotState) -> Plan:
        if self._layout is None:
            raise ValueError("plan() called before reset()")
        c, w = self.cfg, self._w14
        t_s = float(t_s)
        dt_f = None if self._t_last is None or t_s <= self._t_last else t_s - self._t_last
        self._t_last = t_s
        gyro = np.zeros(2) if state is None else np.asarray(state.gyro, float).reshape(-1)[:2]
        g_f = np.asarray(self.gyro_filter.update(gyro, dt_f))
        if c["walk2014_feedback"]:
            off = np.clip([c["walk2014_k_ankle_pitch"] * g_f[1], w["k_ankle_roll"] * g_f[0]],
                          -w["max_ankle_offset_rad"], w["max_ankle_offset_rad"])
        else:
            off = np.zeros(2)
        pdt = float(c["plan_dt_s"])
        n = max(int(round(float(c["horizon_s"]) / pdt)), 3)
        t = t_s + np.arange(n) * pdt
        lay = self._layout
        if t_s < self._t0 - 1e-12:
            p = standing_plan(t_s, c["horizon_s"], pdt, lay["com"][0, :2], c["com_height_m"], *self._stand)
            p.ankle_offset[:] = off
            return p
        k = (t - self._t0) / self.dt
        k = np.clip(k, 0.0, len(self.q) - 1.0)
        k0 = np.floor(k).astype(int)
        k1 = np.minimum(k0 + 1, len(self.q) - 1)
        a = (k - k0)[:, None]
        lerp = lambda x: x[k0] * (1 - a) + x[k1] * a
        sup = lay["support"][np.rint(k).astype(int)]
        return Plan(t_s=t, com=lerp(lay["com"]), zmp=lerp(lay["zmp"]), dcm=lerp(lay["dcm"]),
                    l_sole=lerp(lay["l_sole"]), r_sole=lerp(lay["r_sole"]), support=sup,
                    com_vel=np.where(np.asarray(k)[:, None] >= len(self.q) - 1, 0.0, lerp(lay["com_vel"])),
                    ankle_offset=np.tile(off, (n, 1)))
