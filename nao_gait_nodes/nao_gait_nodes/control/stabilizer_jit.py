"""Numba kernels of the stabilizer's 0.5 ms step and the leg FK/IK (issue 11).

The readable reference is ``stabilizer.py`` (``Stabilizer.update`` and the ``_*_t`` methods it
calls) and ``kinematics.py`` (``LegKinematics.fk_t``, ``ik_t``). Each kernel here is the same
arithmetic in the same order on plain floats (tuples), so the compiled step gives bit-identical
floats (tests/test_jit_identity.py compares every output of both over walks of each gait):

=====================  =====================================================================
kernel                 reference (equation)
=====================  =====================================================================
``fk``                 ``LegKinematics.fk_t`` (the leg chain of kinematics.py's docstring)
``ik``                 ``LegKinematics.ik_t`` (analytic 5-DoF leg + Newton on the yaw residual)
``hypot``              CPython's ``math.hypot`` (libm's differs in the last bit for ~0.6 %)
``quat_to_rp``         ``stabilizer.quat_to_rp``
``kinematic_error``    ``Stabilizer._kinematic_error_t`` (Δx, CoM relative to the support sole)
``model_zmp``          ``Stabilizer._model_zmp_t``: eq. (3) p_τ = −τ/(m g), saturation, τ_GR, τ_virt
``plain_ik``           ``Stabilizer._plain_ik_t`` (torso from the CoM, soles, swing tilt comp.)
``step``               ``Stabilizer.update`` after its Python prologue: gyro filter, Δx/Δẋ,
                       eq. (1) τ_stab = −k_x Δx − k_v Δẋ, model ZMP, the δc model, IK, ankle offsets
=====================  =====================================================================

The class packs its settings, the kinematics and each reference into float arrays once
(``Stabilizer._jit_pack*``; the layouts are the ``_S_*``/``_R_*``/``_K_*`` indices below) and
calls :func:`step` once per physics step. ``min``/``max`` are CPython's (:func:`_pmin`,
:func:`_pmax`: which argument wins a tie or a NaN), so even those cases agree.
"""
from __future__ import annotations

import math

from nao_sim_bridge.jit import ENABLED, njit  # noqa: F401  (ENABLED: re-exported for the classes)

# ---- kinematics array (LegKinematics._jit_params): per side 0 = left, 1 = right
_K_HIP, _K_AXIS, _K_NX = 0, 6, 12          # + 3 * side: (x, y, z)
_K_L1, _K_L2, _K_FH, _K_REACH, _K_MIN_KNEE, _K_TOL, _K_ITERS, _K_LEAD, _K_COM = 18, 19, 20, 21, 22, 23, 24, 25, 26
K_SIZE = 29
# ---- settings array (Stabilizer._jit_settings)
(_S_Z0, _S_KIN, _S_EVERY, _S_TILT, _S_SWING_MEAS, _S_GV, _S_WRET, _S_DCLIM, _S_HANDOFF, _S_ANKLIM,
 _S_SHARE1, _S_SHARE2, _S_HIPROLL, _S_HRC, _S_FLIGHT, _S_KX, _S_KV, _S_M, _S_G, _S_DT, _S_ALPHA,
 _S_KANKLE, _S_POLY) = (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 17, 19, 20, 21, 22,
                        23, 24)                 # _S_KX, _S_KV: 2 each; _S_POLY: 4 per side
_S_RETHO = 32                                   # virtual_model local_handoff (Stabilizer._return_handoff)
S_SIZE = 33
# ---- reference array (Stabilizer._jit_reference)
(_R_T, _R_COM, _R_COMV, _R_ZMP, _R_LSOLE, _R_RSOLE, _R_SUPPORT, _R_PITCH, _R_ANKOFF, _R_FLIGHT,
 _R_YAW, _R_RTORSO, _R_DOUBLE, _R_FEET, _R_CS, _R_LO, _R_HI, _R_HRC) = (0, 1, 4, 7, 9, 13, 17, 18, 19,
                                                                        21, 22, 23, 32, 33, 34, 36,
                                                                        38, 40)
_R_BLEND = 44                                   # w of the swing placement (Stabilizer._swing_blend_weight)
_R_ROLL = 45                                    # the planned torso roll (Reference.torso_roll)
_R_SFF = 46                                     # servo-sag feed-forward: (flag, rad) for LHipRoll, then RHipRoll
R_SIZE = 50                                     # _R_HRC: (flag, rad) for LHipRoll, then RHipRoll
# ---- state array (Stabilizer._jit_state), kept between steps
_X_GYRO, _X_DVF, _X_DXPREV, _X_HAVE_PREV, _X_DC, _X_DCV, _X_N = 0, 3, 5, 7, 8, 10, 12
X_SIZE = 13
# ---- status array written by step: tau_stab, tau_gr, tau_virt, virt_acc, dx, zmp_cmd, dc, dcv
STATUS_KEYS = ("tau_stab", "tau_gr", "tau_virt", "virt_acc", "dx", "zmp_cmd", "dc", "dcv")
# ---- joint index array: left leg slots (6), right leg slots (6), then
#      LAnklePitch, LAnkleRoll, LHipRoll, RAnklePitch, RAnkleRoll, RHipRoll
_J_ANKLE = 12


@njit
def _pmax(a, b):
    """CPython's max(a, b): b only if b > a."""
    return b if b > a else a


@njit
def _pmin(a, b):
    """CPython's min(a, b): b only if b < a."""
    return b if b < a else a


# ---------------------------------------------------------------- 3x3 helpers (kinematics.py)
@njit
def _raxis(x, y, z, a):
    c, s = math.cos(a), math.sin(a)
    C = 1.0 - c
    return (c + x * x * C, x * y * C - z * s, x * z * C + y * s,
            y * x * C + z * s, c + y * y * C, y * z * C - x * s,
            z * x * C - y * s, z * y * C + x * s, c + z * z * C)


@njit
def rpy_t(roll, pitch, yaw):
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
            sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
            -sp, cp * sr, cp * cr)


@njit
def _mat_vec(R, x, y, z):
    return (R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z,
            R[6] * x + R[7] * y + R[8] * z)


@njit
def _mat_t_vec(R, x, y, z):
    return (R[0] * x + R[3] * y + R[6] * z, R[1] * x + R[4] * y + R[7] * z,
            R[2] * x + R[5] * y + R[8] * z)


@njit
def _mat_t_rot_z(R, a):
    c, s = math.cos(a), math.sin(a)
    return (R[0] * c + R[3] * s, -R[0] * s + R[3] * c, R[6],
            R[1] * c + R[4] * s, -R[1] * s + R[4] * c, R[7],
            R[2] * c + R[5] * s, -R[2] * s + R[5] * c, R[8])


@njit
def _post_rx(R, a):
    c, s = math.cos(a), math.sin(a)
    return (R[0], c * R[1] + s * R[2], -s * R[1] + c * R[2],
            R[3], c * R[4] + s * R[5], -s * R[4] + c * R[5],
            R[6], c * R[7] + s * R[8], -s * R[7] + c * R[8])


@njit
def _post_ry(R, a):
    c, s = math.cos(a), math.sin(a)
    return (c * R[0] - s * R[2], R[1], s * R[0] + c * R[2],
            c * R[3] - s * R[5], R[4], s * R[3] + c * R[5],
            c * R[6] - s * R[8], R[7], s * R[6] + c * R[8])


@njit
def _post_rz(R, a):
    c, s = math.cos(a), math.sin(a)
    return (c * R[0] + s * R[1], -s * R[0] + c * R[1], R[2],
            c * R[3] + s * R[4], -s * R[3] + c * R[4], R[5],
            c * R[6] + s * R[7], -s * R[6] + c * R[7], R[8])


@njit
def _sole_in_torso(sx, sy, sz, syaw, tx, ty, tz, Rt):
    """kinematics.sole_in_torso_t: (position, rotation) of a flat world sole in the torso frame."""
    return _mat_t_vec(Rt, sx - tx, sy - ty, sz - tz), _mat_t_rot_z(Rt, syaw)


# ---------------------------------------------------------------- CPython's hypot
@njit
def _dl_mul(x, y):
    """CPython's dl_mul (Dekker 5.12 with the Veltkamp split): x*y = hi + lo exactly."""
    t = x * 134217729.0
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    return z, p - z + q + xl * yl


@njit
def hypot(a, b):
    """math.hypot(a, b) as CPython 3.11 computes it (Modules/mathmodule.c vector_norm), not
    libm's hypot, which differs from it in the last bit for about 0.6 % of inputs."""
    a, b = abs(a), abs(b)
    mx = _pmax(a, b)
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    if max_e < -1023:            # subnormal: not reached by leg geometry
        return math.hypot(a, b)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    x = a * scale
    hi, lo = _dl_mul(x, x)
    s = csum + hi                # dl_fast_sum(csum, hi)
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    x = b * scale
    hi, lo = _dl_mul(x, x)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _dl_mul(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return h / scale


# ---------------------------------------------------------------- leg FK / IK (kinematics.py)
@njit
def fk(kp, side, q0, q1, q2, q3, q4, q5):
    """LegKinematics.fk_t: sole (position 3-tuple, rotation 9-tuple) in the torso frame."""
    a = _K_AXIS + 3 * side
    h = _K_HIP + 3 * side
    R = _post_ry(_post_rx(_raxis(kp[a], kp[a + 1], kp[a + 2], q0), q1), q2)
    px, py, pz = kp[h], kp[h + 1], kp[h + 2]
    l1, l2, fh = kp[_K_L1], kp[_K_L2], kp[_K_FH]
    px, py, pz = px - l1 * R[2], py - l1 * R[5], pz - l1 * R[8]
    R = _post_ry(R, q3)
    px, py, pz = px - l2 * R[2], py - l2 * R[5], pz - l2 * R[8]
    R = _post_rx(_post_ry(R, q4), q5)
    return (px - fh * R[2], py - fh * R[5], pz - fh * R[8]), R


@njit
def _hip_from_foot(kp, side, p, R):
    h = _K_HIP + 3 * side
    hx, hy, hz = kp[h], kp[h + 1], kp[h + 2]
    fh = kp[_K_FH]
    ax, ay, az = p[0] - hx + R[2] * fh, p[1] - hy + R[5] * fh, p[2] - hz + R[8] * fh
    return (-(R[0] * ax + R[3] * ay + R[6] * az), -(R[1] * ax + R[4] * ay + R[7] * az),
            -(R[2] * ax + R[5] * ay + R[8] * az))


@njit
def _leg_given_q0(kp, side, p, R, q0, clamp, A):
    """LegKinematics._leg_given_q0: (q6, residual, ok); ok = False where it raises ValueError."""
    vx, vy, vz = _hip_from_foot(kp, side, p, R)
    q5 = math.atan2(vy, vz)
    L = math.sqrt(vx * vx + vy * vy + vz * vz)
    l1, l2 = kp[_K_L1], kp[_K_L2]
    if clamp:
        L_max = kp[_K_REACH]
        if L > L_max:
            k = L_max / L
            vx, vy, vz = vx * k, vy * k, vz * k
            L = L_max
    if L > l1 + l2 or L < abs(l1 - l2):
        return (q0, 0.0, 0.0, 0.0, 0.0, q5), 0.0, False
    ck = (l1 * l1 + l2 * l2 - L * L) / (2 * l1 * l2)
    q3 = math.pi - math.acos(_pmax(-1.0, _pmin(1.0, ck)))
    q3 = _pmax(q3, kp[_K_MIN_KNEE])
    cb = (l2 * l2 + L * L - l1 * l1) / (2 * l2 * L)
    beta = math.acos(_pmax(-1.0, _pmin(1.0, cb)))
    q4 = -(math.atan2(vx, hypot(vy, vz)) + beta)
    n00 = A[0] * R[0] + A[3] * R[3] + A[6] * R[6]
    n01 = A[0] * R[1] + A[3] * R[4] + A[6] * R[7]
    n02 = A[0] * R[2] + A[3] * R[5] + A[6] * R[8]
    n11 = A[1] * R[1] + A[4] * R[4] + A[7] * R[7]
    n12 = A[1] * R[2] + A[4] * R[5] + A[7] * R[8]
    n21 = A[2] * R[1] + A[5] * R[4] + A[8] * R[7]
    n22 = A[2] * R[2] + A[5] * R[5] + A[8] * R[8]
    c, s = math.cos(q5), math.sin(q5)
    m01 = n01 * c - n02 * s
    q1 = math.atan2(n21 * c - n22 * s, n11 * c - n12 * s)
    q234 = math.atan2(n01 * s + n02 * c, n00)
    q2 = q234 - q3 - q4
    return (q0, q1, q2, q3, q4, q5), m01, True


@njit
def _residual(kp, side, p, R, A):
    _, vy, vz = _hip_from_foot(kp, side, p, R)
    q5 = math.atan2(vy, vz)
    n01 = A[0] * R[1] + A[3] * R[4] + A[6] * R[7]
    n02 = A[0] * R[2] + A[3] * R[5] + A[6] * R[8]
    return n01 * math.cos(q5) - n02 * math.sin(q5)


@njit
def _hyp_for(kp, side, p, R):
    _, vy, vz = _hip_from_foot(kp, side, p, R)
    q5 = math.atan2(vy, vz)
    c, s = math.cos(q5), -math.sin(q5)
    u0, u1, u2 = R[1] * c + R[2] * s, R[4] * c + R[5] * s, R[7] * c + R[8] * s
    n = _K_NX + 3 * side
    q0 = math.atan2(-u0, kp[n] * u0 + kp[n + 1] * u1 + kp[n + 2] * u2)
    if q0 > math.pi / 2:
        q0 -= math.pi
    elif q0 < -math.pi / 2:
        q0 += math.pi
    return q0


@njit
def ik(kp, pl, Rl, pr, Rr, clamp):
    """LegKinematics.ik_t: (q_left6, q_right6, yaw residual, ok); ok = False where ik_t raises."""
    lead = int(kp[_K_LEAD])
    follow = 1 - lead
    if lead == 0:
        p_l, R_l, p_f, R_f = pl, Rl, pr, Rr
    else:
        p_l, R_l, p_f, R_f = pr, Rr, pl, Rl
    q0 = _hyp_for(kp, lead, p_l, R_l)
    a = _K_AXIS + 3 * lead
    q_lead, _, ok = _leg_given_q0(kp, lead, p_l, R_l, q0, clamp, _raxis(kp[a], kp[a + 1], kp[a + 2], q0))
    delta = 0.0
    a = _K_AXIS + 3 * follow
    A = _raxis(kp[a], kp[a + 1], kp[a + 2], q0)
    qf, res, ok2 = _leg_given_q0(kp, follow, p_f, R_f, q0, clamp, A)
    if ok and ok2 and not abs(res) < kp[_K_TOL]:
        for _ in range(int(kp[_K_ITERS])):
            if abs(res) < kp[_K_TOL]:
                break
            h = 1e-6
            d = (_residual(kp, follow, p_f, _post_rz(R_f, delta + h), A) - res) / h
            if d == 0.0:
                break
            delta -= res / d
            res = _residual(kp, follow, p_f, _post_rz(R_f, delta), A)
        qf, _, ok2 = _leg_given_q0(kp, follow, p_f, _post_rz(R_f, delta), q0, clamp, A)
    if lead == 0:
        return q_lead, qf, delta, ok and ok2
    return qf, q_lead, delta, ok and ok2


# ---------------------------------------------------------------- stabilizer pieces
@njit
def quat_to_rp(q):
    """stabilizer.quat_to_rp: roll and pitch (ZYX Euler) of a wxyz quaternion."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(_pmax(-1.0, _pmin(1.0, 2 * (w * y - z * x))))
    return roll, pitch


@njit
def _leg_fk(kp, ji, side, q):
    o = 6 * side
    return fk(kp, side, q[ji[o]], q[ji[o + 1]], q[ji[o + 2]], q[ji[o + 3]], q[ji[o + 4]], q[ji[o + 5]])


@njit
def kinematic_error(kp, ji, ra, q, roll, pitch, cx, cy):
    """Stabilizer._kinematic_error_t: Δx = measured CoM relative to the support sole(s) − desired."""
    Rt = rpy_t(roll, pitch, ra[_R_YAW])
    ox, oy, oz = kp[_K_COM], kp[_K_COM + 1], kp[_K_COM + 2]
    ex = ey = 0.0
    feet = ra[_R_FEET]
    n = 0
    for side in range(2):
        if (side == 0 and feet < 0.0) or (side == 1 and feet > 0.0):
            continue
        s = _R_LSOLE if side == 0 else _R_RSOLE
        p, _ = _leg_fk(kp, ji, side, q)
        mx, my, _ = _mat_vec(Rt, ox - p[0], oy - p[1], oz - p[2])
        ex += mx - (cx - ra[s])
        ey += my - (cy - ra[s + 1])
        n += 1
    return ex / n, ey / n


@njit
def _clamp(sc, ra, px, py):
    """_ScalarReference.clamp: a world ZMP saturated to the support polygon."""
    feet = ra[_R_FEET]
    if feet != 0.0:                                  # one foot: Stabilizer._clamp_foot
        f = _R_LSOLE if feet > 0.0 else _R_RSOLE
        o = _S_POLY if feet > 0.0 else _S_POLY + 4
        c, s = math.cos(ra[f + 3]), math.sin(ra[f + 3])
        dx, dy = px - ra[f], py - ra[f + 1]
        u, v = c * dx + s * dy, -s * dx + c * dy
        u, v = _pmin(_pmax(u, sc[o]), sc[o + 1]), _pmin(_pmax(v, sc[o + 2]), sc[o + 3])
        return ra[f] + c * u - s * v, ra[f + 1] + s * u + c * v
    c, s = ra[_R_CS], ra[_R_CS + 1]
    u = _pmin(_pmax(c * px + s * py, ra[_R_LO]), ra[_R_HI])
    v = _pmin(_pmax(-s * px + c * py, ra[_R_LO + 1]), ra[_R_HI + 1])
    return c * u - s * v, s * u + c * v


@njit
def model_zmp(sc, ra, t0, t1):
    """Stabilizer._model_zmp_t, §III-B: eq. (3) p_τ = −τ/(m g) about the reference ZMP,
    saturated to the support polygon; τ_GR = −m g (p_sat − p_ref), τ_virt = −(τ_stab − τ_GR)."""
    m, g = sc[_S_M], sc[_S_G]
    mg = m * g
    zx, zy = ra[_R_ZMP], ra[_R_ZMP + 1]
    px, py = _clamp(sc, ra, zx + -t0 / mg, zy + -t1 / mg)
    neg_mg = -m * g
    g0, g1 = neg_mg * (px - zx), neg_mg * (py - zy)
    return g0, g1, -(t0 - g0), -(t1 - g1), px, py


@njit
def plain_ik(sc, kp, ji, ra, cx, cy, use_meas, qm, roll, pitch):
    """Stabilizer._plain_ik_t: (q_left6, q_right6, ok) for the corrected CoM (cx, cy)."""
    Rtor = (ra[_R_RTORSO], ra[_R_RTORSO + 1], ra[_R_RTORSO + 2], ra[_R_RTORSO + 3], ra[_R_RTORSO + 4],
            ra[_R_RTORSO + 5], ra[_R_RTORSO + 6], ra[_R_RTORSO + 7], ra[_R_RTORSO + 8])
    ox, oy, oz = _mat_vec(Rtor, kp[_K_COM], kp[_K_COM + 1], kp[_K_COM + 2])   # torso_for_com_t
    tx, ty, tz = cx - ox, cy - oy, ra[_R_COM + 2] - oz
    L, R = _R_LSOLE, _R_RSOLE
    support = ra[_R_SUPPORT]
    if not use_meas or abs(support) < 0.5:
        pl, Rl = _sole_in_torso(ra[L], ra[L + 1], ra[L + 2], ra[L + 3], tx, ty, tz, Rtor)
        pr, Rr = _sole_in_torso(ra[R], ra[R + 1], ra[R + 2], ra[R + 3], tx, ty, tz, Rtor)
        ql, qr, _, ok = ik(kp, pl, Rl, pr, Rr, True)
        return ql, qr, ok
    sup = 0 if support > 0 else 1
    a, b = (L, R) if sup == 0 else (R, L)           # support sole, swing sole
    p_s, R_s = _sole_in_torso(ra[a], ra[a + 1], ra[a + 2], ra[a + 3], tx, ty, tz, Rtor)
    w = ra[_R_BLEND]
    if w < 1.0:
        tr = ra[_R_ROLL]
        Rt = rpy_t(w * roll if tr == 0.0 else (1.0 - w) * tr + w * roll, (1.0 - w) * ra[_R_PITCH] + w * pitch,
                   ra[_R_YAW])
    else:
        Rt = rpy_t(roll, pitch, ra[_R_YAW])
    if sc[_S_SWING_MEAS] != 0.0:
        p_sup, _ = _leg_fk(kp, ji, sup, qm)
        if w < 1.0:
            p_p = _mat_t_vec(Rtor, ra[a] - tx, ra[a + 1] - ty, ra[a + 2] - tz)
            p_sup = (w * p_sup[0] + (1.0 - w) * p_p[0], w * p_sup[1] + (1.0 - w) * p_p[1],
                     w * p_sup[2] + (1.0 - w) * p_p[2])
    else:
        p_sup = _mat_t_vec(Rt, ra[a] - tx, ra[a + 1] - ty, ra[a + 2] - tz)
    d = _mat_t_vec(Rt, ra[b] - ra[a], ra[b + 1] - ra[a + 1], ra[b + 2] - ra[a + 2])
    p_w = (p_sup[0] + d[0], p_sup[1] + d[1], p_sup[2] + d[2])
    R_w = _mat_t_rot_z(Rt, ra[b + 3])
    if sup == 0:
        ql, qr, _, ok = ik(kp, p_s, R_s, p_w, R_w, True)
    else:
        ql, qr, _, ok = ik(kp, p_w, R_w, p_s, R_s, True)
    return ql, qr, ok


@njit
def handoff_virtual_torque(sc, ra, t0, t1):
    """Stabilizer._handoff_virtual_torque_t: τ_virt = −(τ_stab − τ_GR') about the reference ZMP
    clamped into the support polygon first (virtual_model handoff)."""
    mg = sc[_S_M] * sc[_S_G]
    zx, zy = _clamp(sc, ra, ra[_R_ZMP], ra[_R_ZMP + 1])
    px, py = _clamp(sc, ra, zx - t0 / mg, zy - t1 / mg)
    return -(t0 + mg * (px - zx)), -(t1 + mg * (py - zy))


@njit
def step(sc, kp, ji, ra, x, ik26, t_s, gyro, quat, qpos, fsr, st, out):
    """Stabilizer.update (after its safe-stand / no-reference prologue) for one 0.5 ms step.

    sc settings, kp kinematics, ji joint indices, ra the reference (module docstring layouts);
    x the state (gyro filter, Δẋ filter, previous Δx, δc, δċ, step count) and ik26 the last IK
    targets, both updated in place; st (16) gets the status, out (26) the joint targets.
    Returns False where the Python reference raises (leg target out of reach): the caller then
    runs the reference for its error message."""
    a = sc[_S_ALPHA]
    g0, g1, g2 = x[_X_GYRO], x[_X_GYRO + 1], x[_X_GYRO + 2]
    g0, g1, g2 = g0 + a * (gyro[0] - g0), g1 + a * (gyro[1] - g1), g2 + a * (gyro[2] - g2)
    x[_X_GYRO], x[_X_GYRO + 1], x[_X_GYRO + 2] = g0, g1, g2
    roll, pitch = quat_to_rp(quat)
    if sc[_S_KIN] != 0.0:            # kinematic Δx, Δẋ by filtered difference
        dt_ref = t_s - ra[_R_T]
        dx0, dx1 = kinematic_error(kp, ji, ra, qpos, roll, pitch,
                                   ra[_R_COM] + ra[_R_COMV] * dt_ref, ra[_R_COM + 1] + ra[_R_COMV + 1] * dt_ref)
        if x[_X_HAVE_PREV] == 0.0:
            x[_X_DXPREV], x[_X_DXPREV + 1], x[_X_HAVE_PREV] = dx0, dx1, 1.0
        p0, p1, f0, f1 = x[_X_DXPREV], x[_X_DXPREV + 1], x[_X_DVF], x[_X_DVF + 1]
        dt = sc[_S_DT]
        dv0, dv1 = f0 + a * ((dx0 - p0) / dt - f0), f1 + a * ((dx1 - p1) / dt - f1)
        x[_X_DVF], x[_X_DVF + 1] = dv0, dv1
        x[_X_DXPREV], x[_X_DXPREV + 1] = dx0, dx1
    else:                            # inclination error (eq. 1 geometry, Δx ≈ z_0 Δθ)
        z0 = sc[_S_Z0]
        dx0, dx1 = z0 * (pitch - ra[_R_PITCH]), -z0 * (roll - ra[_R_ROLL])
        dv0, dv1 = z0 * g1, -z0 * g0
    dc0, dc1, dcv0, dcv1 = x[_X_DC], x[_X_DC + 1], x[_X_DCV], x[_X_DCV + 1]
    dx0, dx1 = dx0 - dc0, dx1 - dc1
    dv0, dv1 = dv0 - dcv0, dv1 - dcv1
    kx0, kx1, kv0, kv1 = sc[_S_KX], sc[_S_KX + 1], sc[_S_KV], sc[_S_KV + 1]
    t0, t1 = -kx0 * dx0 - kv0 * dv0, -kx1 * dx1 - kv1 * dv1           # eq. (1)
    tg0, tg1, tv0, tv1, ps0, ps1 = model_zmp(sc, ra, t0, t1)
    if sc[_S_HANDOFF] != 0.0:
        tv0, tv1 = handoff_virtual_torque(sc, ra, t0, t1)
    airborne = False
    if ra[_R_FLIGHT] != 0.0:         # Stabilizer.feet_unloaded
        lim = sc[_S_FLIGHT]
        sl = 0.0
        sr = 0.0
        for i in range(4):
            sl += fsr[i]
            sr += fsr[4 + i]
        airborne = sl < lim and sr < lim
    if airborne:
        tg0, tg1 = 0.0, 0.0
        tv0, tv1 = -t0, -t1
        ps0, ps1 = ra[_R_ZMP], ra[_R_ZMP + 1]
    # desired-model correction: δc̈ = g_v τ_virt/(m z0) − 2 w δċ − w² δc
    mz = sc[_S_M] * sc[_S_Z0]
    va0, va1 = sc[_S_GV] * tv0 / mz, sc[_S_GV] * tv1 / mz
    w = sc[_S_WRET]
    w2, ww = 2 * w, w * w
    dt, lim = sc[_S_DT], sc[_S_DCLIM]
    if sc[_S_HANDOFF] != 0.0:
        w2 = ww = 0.0
        vl0, vl1 = 0.0, 0.0
    else:
        vl0, vl1 = va0, va1
    if sc[_S_RETHO] != 0.0:          # local_handoff: the pull-back's part of δc̈ is handed on
        va0, va1 = w2 * dcv0 + ww * dc0, w2 * dcv1 + ww * dc1
    dcv0, dcv1 = dcv0 + (vl0 - w2 * dcv0 - ww * dc0) * dt, dcv1 + (vl1 - w2 * dcv1 - ww * dc1) * dt
    dc0 = _pmin(_pmax(dc0 + dcv0 * dt, -lim), lim)
    dc1 = _pmin(_pmax(dc1 + dcv1 * dt, -lim), lim)
    x[_X_DC], x[_X_DC + 1], x[_X_DCV], x[_X_DCV + 1] = dc0, dc1, dcv0, dcv1
    n = x[_X_N]
    if n % sc[_S_EVERY] == 0.0:
        dt_ref = t_s - ra[_R_T]
        cx = ra[_R_COM] + ra[_R_COMV] * dt_ref + dc0
        cy = ra[_R_COM + 1] + ra[_R_COMV + 1] * dt_ref + dc1
        ql, qr, ok = plain_ik(sc, kp, ji, ra, cx, cy, sc[_S_TILT] != 0.0, qpos, roll, pitch)
        if not ok:
            return False
        for i in range(6):
            ik26[ji[i]] = ql[i]
            ik26[ji[6 + i]] = qr[i]
    x[_X_N] = n + 1
    for i in range(26):
        out[i] = ik26[i]
    # ankle torque offsets (τ_GR) on the support foot / feet
    K, lim = sc[_S_KANKLE], sc[_S_ANKLIM]
    double = ra[_R_DOUBLE] != 0.0
    share = sc[_S_SHARE2] if double else sc[_S_SHARE1]
    d_pitch = _pmin(_pmax(-share * tg0 / K, -lim), lim)
    d_roll = _pmin(_pmax(share * tg1 / K, -lim), lim)
    hr = sc[_S_HIPROLL]
    support_side = 0 if ra[_R_SUPPORT] > 0 else 1
    if not airborne:
        for side in range(2):
            if not double and side != support_side:
                continue
            j = _J_ANKLE + 3 * side
            out[ji[j]] += d_pitch
            out[ji[j + 1]] += d_roll
            if not double and hr != 0.0:
                out[ji[j + 2]] += hr if side == 0 else -hr
        if sc[_S_HRC] != 0.0:
            for side in range(2):
                if ra[_R_HRC + 2 * side] != 0.0:
                    out[ji[_J_ANKLE + 3 * side + 2]] += ra[_R_HRC + 2 * side + 1]
        for side in range(2):        # the servo-sag feed-forward (Stabilizer._servo_sag), set by the caller
            if ra[_R_SFF + 2 * side] != 0.0:
                out[ji[_J_ANKLE + 3 * side + 2]] += ra[_R_SFF + 2 * side + 1]
        if not double:               # the gait's own support-ankle feedback (Plan.ankle_offset)
            j = _J_ANKLE + 3 * support_side
            out[ji[j]] += ra[_R_ANKOFF]
            out[ji[j + 1]] += ra[_R_ANKOFF + 1]
    st[0], st[1], st[2], st[3], st[4], st[5] = t0, t1, tg0, tg1, tv0, tv1
    st[6], st[7], st[8], st[9], st[10], st[11] = va0, va1, dx0, dx1, ps0, ps1
    st[12], st[13], st[14], st[15] = dc0, dc1, dcv0, dcv1
    return True
