"""Numba-compiled copies of the scalar leg FK/IK of :mod:`nao_gait_nodes.kinematics` (issue 11).

The readable reference is ``kinematics.py`` (``LegKinematics.fk_t``, ``ik_t`` and the helpers
they call). The functions here are the same arithmetic, in the same order, flattened into one
function per call so that the 0.5 ms stabilizer pays one Python->machine-code transition per
FK/IK instead of some twenty Python calls. ``tests/test_kinematics_jit.py`` checks that they
return bit-identical floats to the reference on random and walking poses.

Why Numba (and not a hand-written C extension): it compiles this Python source as it is,
needs no compiler at install time (wheels), and ``cache=True`` stores the machine code next to
this file so later processes load it instead of compiling (the first process pays the JIT
warm-up, measured in benchmarks/bench_speed.py).

``NAO_KINEMATICS_JIT=0`` in the environment (or Numba missing) makes ``LegKinematics`` use the
Python reference instead; the results are the same.
"""
from __future__ import annotations

import math
import os

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba
except ImportError:  # the reference Python then runs instead (same results)
    numba = None

ENABLED = numba is not None and os.environ.get("NAO_KINEMATICS_JIT", "1") != "0"


def _njit(fn):
    if not ENABLED:
        return fn
    # error_model="numpy": a float division never raises ZeroDivisionError from machine code
    # (the reference only divides by non-zero values); no fastmath: IEEE results as in CPython
    return numba.njit(cache=True, error_model="numpy")(fn)


@_njit
def fk(hx, hy, hz, ax, ay, az, l1, l2, fh, q0, q1, q2, q3, q4, q5):
    """kinematics.LegKinematics.fk_t: sole (px, py, pz) and rotation r00..r22 in the torso frame."""
    # _raxis(axis, q0)
    c, s = math.cos(q0), math.sin(q0)
    C = 1.0 - c
    r0, r1, r2 = c + ax * ax * C, ax * ay * C - az * s, ax * az * C + ay * s
    r3, r4, r5 = ay * ax * C + az * s, c + ay * ay * C, ay * az * C - ax * s
    r6, r7, r8 = az * ax * C - ay * s, az * ay * C + ax * s, c + az * az * C
    # _post_rx(q1)
    c, s = math.cos(q1), math.sin(q1)
    r1, r2 = c * r1 + s * r2, -s * r1 + c * r2
    r4, r5 = c * r4 + s * r5, -s * r4 + c * r5
    r7, r8 = c * r7 + s * r8, -s * r7 + c * r8
    # _post_ry(q2)
    c, s = math.cos(q2), math.sin(q2)
    r0, r2 = c * r0 - s * r2, s * r0 + c * r2
    r3, r5 = c * r3 - s * r5, s * r3 + c * r5
    r6, r8 = c * r6 - s * r8, s * r6 + c * r8
    px, py, pz = hx - l1 * r2, hy - l1 * r5, hz - l1 * r8
    # _post_ry(q3)
    c, s = math.cos(q3), math.sin(q3)
    r0, r2 = c * r0 - s * r2, s * r0 + c * r2
    r3, r5 = c * r3 - s * r5, s * r3 + c * r5
    r6, r8 = c * r6 - s * r8, s * r6 + c * r8
    px, py, pz = px - l2 * r2, py - l2 * r5, pz - l2 * r8
    # _post_ry(q4), _post_rx(q5)
    c, s = math.cos(q4), math.sin(q4)
    r0, r2 = c * r0 - s * r2, s * r0 + c * r2
    r3, r5 = c * r3 - s * r5, s * r3 + c * r5
    r6, r8 = c * r6 - s * r8, s * r6 + c * r8
    c, s = math.cos(q5), math.sin(q5)
    r1, r2 = c * r1 + s * r2, -s * r1 + c * r2
    r4, r5 = c * r4 + s * r5, -s * r4 + c * r5
    r7, r8 = c * r7 + s * r8, -s * r7 + c * r8
    return (px - fh * r2, py - fh * r5, pz - fh * r8), (r0, r1, r2, r3, r4, r5, r6, r7, r8)


@_njit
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


@_njit
def hypot(a, b):
    """math.hypot(a, b) exactly as CPython 3.11 computes it (Modules/mathmodule.c vector_norm),
    not libm's hypot, which differs from it in the last bit for about 0.6 % of inputs."""
    a, b = abs(a), abs(b)
    mx = max(a, b)
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    if max_e < -1023:            # subnormal max: not reached by leg geometry; libm instead
        return math.hypot(a, b)
    scale = math.ldexp(1.0, -max_e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for x in (a, b):
        x *= scale
        hi, lo = _dl_mul(x, x)
        s = csum + hi            # dl_fast_sum(csum, hi)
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


@_njit
def _hip_from_foot(hip, fh, p, R):
    hx, hy, hz = hip
    ax, ay, az = p[0] - hx + R[2] * fh, p[1] - hy + R[5] * fh, p[2] - hz + R[8] * fh
    return (-(R[0] * ax + R[3] * ay + R[6] * az), -(R[1] * ax + R[4] * ay + R[7] * az),
            -(R[2] * ax + R[5] * ay + R[8] * az))


@_njit
def _raxis(n, a):
    c, s = math.cos(a), math.sin(a)
    x, y, z = n
    C = 1.0 - c
    return (c + x * x * C, x * y * C - z * s, x * z * C + y * s,
            y * x * C + z * s, c + y * y * C, y * z * C - x * s,
            z * x * C - y * s, z * y * C + x * s, c + z * z * C)


@_njit
def _post_rz(R, a):
    c, s = math.cos(a), math.sin(a)
    return (c * R[0] + s * R[1], -s * R[0] + c * R[1], R[2],
            c * R[3] + s * R[4], -s * R[3] + c * R[4], R[5],
            c * R[6] + s * R[7], -s * R[6] + c * R[7], R[8])


@_njit
def _leg_given_q0(hip, fh, l1, l2, reach_max, min_knee, p, R, q0, clamp, A):
    """kinematics.LegKinematics._leg_given_q0; ok = False where the reference raises ValueError."""
    vx, vy, vz = _hip_from_foot(hip, fh, p, R)
    q5 = math.atan2(vy, vz)
    L = math.sqrt(vx * vx + vy * vy + vz * vz)
    if clamp:
        if L > reach_max:
            k = reach_max / L
            vx, vy, vz = vx * k, vy * k, vz * k
            L = reach_max
    if L > l1 + l2 or L < abs(l1 - l2):
        return (q0, 0.0, 0.0, 0.0, 0.0, q5), 0.0, False
    ck = (l1 * l1 + l2 * l2 - L * L) / (2 * l1 * l2)
    q3 = math.pi - math.acos(max(-1.0, min(1.0, ck)))
    q3 = max(q3, min_knee)
    cb = (l2 * l2 + L * L - l1 * l1) / (2 * l2 * L)
    beta = math.acos(max(-1.0, min(1.0, cb)))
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


@_njit
def _residual(hip, fh, p, R, A):
    _, vy, vz = _hip_from_foot(hip, fh, p, R)
    q5 = math.atan2(vy, vz)
    n01 = A[0] * R[1] + A[3] * R[4] + A[6] * R[7]
    n02 = A[0] * R[2] + A[3] * R[5] + A[6] * R[8]
    return n01 * math.cos(q5) - n02 * math.sin(q5)


@_njit
def ik(hip_lead, axis_lead, nx_lead, hip_follow, axis_follow, l1, l2, fh, reach_max, min_knee,
       tol, iters, pl, Rl, pf, Rf, clamp):
    """kinematics.LegKinematics.ik_t with the leader's pose (pl, Rl) and the follower's (pf, Rf).

    Returns (q_lead, q_follow, yaw residual delta, ok); ok = False where the reference raises
    ValueError (target out of reach; the caller then runs the reference for its message)."""
    # _hyp_for_t(lead)
    _, vy, vz = _hip_from_foot(hip_lead, fh, pl, Rl)
    q5 = math.atan2(vy, vz)
    c, s = math.cos(q5), -math.sin(q5)
    u0, u1, u2 = Rl[1] * c + Rl[2] * s, Rl[4] * c + Rl[5] * s, Rl[7] * c + Rl[8] * s
    q0 = math.atan2(-u0, nx_lead[0] * u0 + nx_lead[1] * u1 + nx_lead[2] * u2)
    if q0 > math.pi / 2:
        q0 -= math.pi
    elif q0 < -math.pi / 2:
        q0 += math.pi
    q_lead, _, ok = _leg_given_q0(hip_lead, fh, l1, l2, reach_max, min_knee, pl, Rl, q0, clamp,
                                  _raxis(axis_lead, q0))
    delta = 0.0
    A = _raxis(axis_follow, q0)
    qf, res, ok2 = _leg_given_q0(hip_follow, fh, l1, l2, reach_max, min_knee, pf, Rf, q0, clamp, A)
    if not (ok and ok2):
        return q_lead, qf, delta, False
    if abs(res) < tol:
        return q_lead, qf, delta, True
    for _ in range(iters):
        if abs(res) < tol:
            break
        h = 1e-6
        d = (_residual(hip_follow, fh, pf, _post_rz(Rf, delta + h), A) - res) / h
        if d == 0.0:
            break
        delta -= res / d
        res = _residual(hip_follow, fh, pf, _post_rz(Rf, delta), A)
    qf, _, ok2 = _leg_given_q0(hip_follow, fh, l1, l2, reach_max, min_knee, pf, _post_rz(Rf, delta),
                               q0, clamp, A)
    return q_lead, qf, delta, ok2
