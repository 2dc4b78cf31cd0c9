"""Numba kernels of the mode planner's per-sample loops (issue 9 part F: the planner cycle time).

The readable reference is the NumPy/Python code they repeat, and ``cycle_cache: false`` keeps
using it (the tests' and the bench's reference); the fast cycle (``cycle_cache: true``) calls
these kernels. Each kernel does the same IEEE double arithmetic in the same order as its
reference (no ``fastmath``, no fused multiply-add: Numba emits none without it), so the results
are identical bit for bit (tests/test_mode_planner_cores.py compares them on random inputs, and
benchmarks/bench_mode_planner.py checks every cycle against ``cycle_cache: false``):

========================  ======================================================================
kernel                    reference (equation)
========================  ======================================================================
``flywheel_axis``         ``torque_limits.Flywheel.distribute`` of one axis, eqs. (16-18): the
                          sample-by-sample recursion with the angle-limit braking (its free runs
                          and parked stretches are shortcuts of this same loop)
``skeleton_arrays``       ``modes.timeline_skeleton`` after its per-step bounds: sample times,
                          the two-piece CoM height (z, z_dd, exact double integration), flight
                          samples, contact, walking double-support mask and ZMP blend weight
``timeline_poses``        ``modes.build_timeline``'s pose-dependent part for one or stacked candidates:
                          desired ZMP and support boxes of every sample (NaN in flight)
``transition_rows``       ``ltvip.transition``, eq. (6): phi(k, j) = A[k-1] ... A[j] (ltvip._products)
``row_weights``           ``ltvip.divergent_row_weights``, eq. (9): c[i] = v_q^T phi(k_end, i+1) B[i]
                          by the backward pass; both give ``cyclic_factors`` (eqs. 7-9, 13) of the
                          exact (time-varying) pendulum of every new timing
``support_limit``         ``torque_limits.limit_support``, eq. (15): the ZMP of the required torque
                          saturated to the support box (NumPy's clip: NaN-propagating max, then
                          min), zero torque in flight
``cyclic_residual``       after eq. (9)'s and (13)'s products (NumPy's BLAS): the rest of
                          ``cyclic_gait.solve_cyclic`` (eqs. 10, 12, 14), eq. (15), the flywheel
                          and the squared residual of eq. (19) (``planner._Problem._residual``)
                          and its cost J (the sum: ``pairwise_sum``)
``pairwise_sum``          ``np.sum`` of a contiguous array: NumPy's pairwise summation
``timing_arrays``         a timing's ``cyclic_gait.template_torque``, ``zmp_torque_factor``,
                          eq. (15)'s m (g + z_dd) and flight mask, and the held virtual torque
                          (``planner._Timing.build``)
========================  ======================================================================

``NAO_JIT=0`` (nao_sim_bridge.jit): these functions are plain Python (same numbers, slower than
NumPy), so the planner's fast cycle then uses its NumPy code (planner._Problem._jit); the tests
still compare them.
"""
from __future__ import annotations

import math

import numpy as np

from nao_sim_bridge.jit import ENABLED, njit  # noqa: F401  (ENABLED: re-exported)


@njit
def _np_clip(x, lo, hi):
    """np.clip(x, lo, hi) of one float: NumPy's _NPY_MIN(_NPY_MAX(x, lo), hi), where each keeps a
    NaN first argument and otherwise takes ``a > b ? a : b`` (``a < b ? a : b``)."""
    m = x if (math.isnan(x) or x > lo) else lo
    return m if (math.isnan(m) or m < hi) else hi


@njit
def flywheel_axis(r, inertia, max_torque, max_angle, dt, q, qd, tw, th, thd, ax, negate):
    """Eqs. (16-18) on axis ``ax`` of the residual ``r`` (n, 2) into the (n, 2) outputs tw, th, thd
    from (q, qd) = (theta0, theta_d0), with this axis' inertia and limits. The residual is clipped
    to +-max_torque (NumPy's clip) and, for the roll column (``negate``: Flywheel._SIGN -1), negated
    into the wheel coordinate; then the sample loop of Flywheel._brake_step: take the torque while
    the wheel can still stop inside +-max_angle at full torque, else brake at full torque (stop, do
    not reverse); the wheel's torque goes back to the column's sign at the end. A wheel at rest
    without residual stays there (distribute's shortcut: tw = the clipped residual)."""
    n = r.shape[0]
    col = np.empty(n)
    for k in range(n):
        col[k] = _np_clip(r[k, ax], -max_torque, max_torque)
        if negate:
            col[k] = -col[k]
    if q == 0.0 and qd == 0.0:
        rest = True
        for k in range(n):
            if col[k] != 0.0:
                rest = False
                break
        if rest:
            for k in range(n):
                tw[k, ax] = -col[k] if negate else col[k]
            return
    two_a = 2 * (max_torque / inertia)
    for k in range(n):
        u = col[k]
        qd1 = qd - u / inertia * dt
        q1 = q + qd1 * dt
        if abs(q1 + qd1 * abs(qd1) / two_a) > max_angle:
            if qd != 0:
                u = max_torque * (1.0 if qd > 0 else -1.0)
            else:
                u = 0.0
            qd1 = qd - u / inertia * dt
            if qd != 0 and (qd1 > 0) != (qd > 0):
                u = qd * inertia / dt
                qd1 = 0.0
            q1 = q + qd1 * dt
        tw[k, ax] = -u if negate else u
        q, qd = q1, qd1
        th[k, ax] = q
        thd[k, ax] = qd


@njit
def skeleton_arrays(t_now, dt, g, z0, z_dd_max, z_now, zd_now, k_bounds, t_start, T, n_flight, ds_ratio,
                    t, z, z_dd, contact, step_of, ds, a):
    """modes.timeline_skeleton's sample arrays (filled in place; ``z_dd_max`` NaN: unbounded;
    ``ds_ratio`` <= 0: no walking double support) and its end state (z_end, v_end). Per step i
    over [k_bounds[i], k_bounds[i+1]): support [ka, kf) with the two-piece z_dd of
    modes.two_piece_height, flight [kf, kb) ballistic; the double integration is NumPy's cumsum
    written out (sequential sums, the same roundings)."""
    n = t.shape[0]
    for k in range(n):
        t[k] = t_now + dt * float(k)
    zc, vc = z_now, zd_now
    for i in range(k_bounds.shape[0] - 1):
        ka, kb = k_bounds[i], k_bounds[i + 1]
        n_fl = n_flight[i]
        kf = kb - n_fl
        for k in range(ka, kb):
            step_of[k] = i
        v_to = 0.5 * g * n_fl * dt if n_fl else 0.0
        m = kf - ka
        if m > 0:
            Ts = m * dt
            # modes.two_piece_height(zc, vc, z0, v_to, Ts)
            h = 0.5 * Ts
            s = (v_to - vc) / h
            a1 = ((z0 - zc - 2.0 * vc * h) / (h * h) - 0.5 * s)
            a2 = s - a1
            if not math.isnan(z_dd_max):          # np.clip(., -zmax, zmax)
                lo, hi = -z_dd_max, z_dd_max
                a1 = lo if a1 < lo else (hi if a1 > hi else a1)
                a2 = lo if a2 < lo else (hi if a2 > hi else a2)
            half = 0.5 * m
            S = 0.0             # cumsum(zdd * dt)
            R = 0.0             # cumsum(vv[:-1] * dt + 0.5 * zdd * dt * dt)
            for j in range(m):
                zdd = a1 if j < half else a2
                z_dd[ka + j] = zdd
                z[ka + j] = zc + R if j > 0 else zc + 0.0
                vv = vc + S if j > 0 else vc + 0.0
                S = S + zdd * dt if j > 0 else zdd * dt
                term = vv * dt + 0.5 * zdd * dt * dt
                R = R + term if j > 0 else term
            zc, vc = zc + R, vc + S
        if kb > kf:
            for j in range(kb - kf):
                tj = float(j) * dt
                z_dd[kf + j] = -g
                z[kf + j] = zc + vc * tj - 0.5 * g * tj * tj
            T_fl = (kb - kf) * dt
            zc, vc = zc + vc * T_fl - 0.5 * g * T_fl * T_fl, vc - g * T_fl
        r_ds = ds_ratio[i]
        if r_ds > 0:
            T_ds = r_ds * T[i]
            for k in range(ka, kb):
                tau = t[k] - t_start[i]
                ds[k] = tau < T_ds
                x = tau / T_ds
                a[k] = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)     # np.clip(., 0, 1)
                contact[k] = 2 if ds[k] else 1
        else:
            for k in range(ka, kb):
                contact[k] = 1
        for k in range(kf, kb):
            contact[k] = 0
    return zc, vc


@njit
def timeline_poses(k_bounds, k_flight, has_ds, ds, a, pose, zmp_from, side, other_pose, zoff_x,
                   sole_box, p, lo, hi):
    """modes.build_timeline's desired ZMP ``p`` and support boxes ``lo``/``hi`` (C, n, 2), in place,
    of C candidates' step poses (C, S, 2) and ZMP start points (C, S, 2) with the same sides (S,),
    the other foot at t_now. ``sole_box``: modes.foot_box's offsets (x0, x1, left y0, left y1,
    right y0, right y1), margin applied."""
    heel_x, toe_x = sole_box[0], sole_box[1]
    for c in range(pose.shape[0]):
        prev_x, prev_y, prev_side = other_pose[0], other_pose[1], -side[0]
        for i in range(k_bounds.shape[0] - 1):
            ka, kb, kf = k_bounds[i], k_bounds[i + 1], k_flight[i]
            px, py = pose[c, i, 0], pose[c, i, 1]
            tx, ty = px + zoff_x, py + 0.0
            if side[i] > 0:
                y0, y1 = sole_box[2], sole_box[3]
            else:
                y0, y1 = sole_box[4], sole_box[5]
            blo_x, blo_y, bhi_x, bhi_y = px + heel_x, py + y0, px + toe_x, py + y1
            if has_ds[i]:
                fx, fy = zmp_from[c, i, 0], zmp_from[c, i, 1]
                if prev_side > 0:
                    oy0, oy1 = sole_box[2], sole_box[3]
                else:
                    oy0, oy1 = sole_box[4], sole_box[5]
                olo_x, olo_y, ohi_x, ohi_y = prev_x + heel_x, prev_y + oy0, prev_x + toe_x, prev_y + oy1
                dx, dy = tx - fx, ty - fy
                for k in range(ka, kb):
                    p[c, k, 0] = fx + a[k] * dx
                    p[c, k, 1] = fy + a[k] * dy
                    if ds[k]:
                        lo[c, k, 0] = min(blo_x, olo_x)
                        lo[c, k, 1] = min(blo_y, olo_y)
                        hi[c, k, 0] = max(bhi_x, ohi_x)
                        hi[c, k, 1] = max(bhi_y, ohi_y)
                    else:
                        lo[c, k, 0], lo[c, k, 1], hi[c, k, 0], hi[c, k, 1] = blo_x, blo_y, bhi_x, bhi_y
            else:
                for k in range(ka, kb):
                    p[c, k, 0], p[c, k, 1] = tx, ty
                    lo[c, k, 0], lo[c, k, 1], hi[c, k, 0], hi[c, k, 1] = blo_x, blo_y, bhi_x, bhi_y
            for k in range(kf, kb):
                lo[c, k, 0] = np.nan
                lo[c, k, 1] = np.nan
                hi[c, k, 0] = np.nan
                hi[c, k, 1] = np.nan
            prev_x, prev_y, prev_side = px, py, side[i]


@njit
def transition_rows(a, k, j):
    """ltvip.transition(A, k, j) of A as rows (n, 4) = (a00, a01, a10, a11): the same products."""
    p00, p01, p10, p11 = 1.0, 0.0, 0.0, 1.0
    for i in range(j, k):
        a00, a01, a10, a11 = a[i, 0], a[i, 1], a[i, 2], a[i, 3]
        p00, p01, p10, p11 = (a00 * p00 + a01 * p10, a00 * p01 + a01 * p11,
                              a10 * p00 + a11 * p10, a10 * p01 + a11 * p11)
    out = np.empty((2, 2))
    out[0, 0], out[0, 1], out[1, 0], out[1, 1] = p00, p01, p10, p11
    return out


@njit
def row_weights(a, b, g0, g1, k_end, k_start):
    """ltvip.divergent_row_weights(A, B, v_q = (g0, g1), k_end, k_start) of A as rows (n, 4)."""
    c = np.zeros(a.shape[0])
    for i in range(k_end - 1, k_start - 1, -1):
        a00, a01, a10, a11 = a[i, 0], a[i, 1], a[i, 2], a[i, 3]
        b0, b1 = b[i, 0], b[i, 1]
        c[i] = g0 * b0 + g1 * b1
        g0, g1 = g0 * a00 + g1 * a10, g0 * a01 + g1 * a11
    return c


@njit
def support_limit(tau_req, f, air, box_lo, box_hi, tau, p):
    """Eq. (15) on (C, n, 2) arrays in place: p = clip(-tau_req / f, lo, hi), tau = -f p; in
    flight (``air``) p = NaN and tau = 0 (``f`` = m (g + z_dd) per sample)."""
    for c in range(tau_req.shape[0]):
        for k in range(tau_req.shape[1]):
            if air[k]:
                for j in range(2):
                    p[c, k, j] = np.nan
                    tau[c, k, j] = 0.0
                continue
            fk = f[k]
            for j in range(2):
                pk = _np_clip(-tau_req[c, k, j] / fk, box_lo[c, k, j], box_hi[c, k, j])
                p[c, k, j] = pk
                tau[c, k, j] = -fk * pk


@njit
def _pairwise_block(a, lo, n):
    """NumPy's pairwise_sum of a[lo:lo + n] for n <= 128 (no split)."""
    if n < 8:
        res = -0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit
def pairwise_sum(a, lo, n):
    """NumPy's sum of the n doubles a[lo:lo + n] of a flat array (numpy/_core/src/umath/loops_utils.h.src,
    pairwise_sum: below 8 a running sum, up to 128 eight running sums combined as a tree, above that
    the sum of the two halves, the first rounded down to a multiple of 8), so np.sum(x) of a contiguous
    x bit for bit (tested; the reduction adds it to +0.0, so a sum of -0.0 is +0.0). The halving is
    NumPy's recursion written with a stack (a recursive function loaded from Numba's cache crashed)."""
    if n <= 128:
        return 0.0 + _pairwise_block(a, lo, n)        # (np.add.reduce starts from its identity, +0.0)
    st_lo = np.empty(128, np.int64)
    st_n = np.empty(128, np.int64)
    st_join = np.empty(128, np.bool_)
    vals = np.empty(128)
    sp, vp = 1, 0
    st_lo[0], st_n[0], st_join[0] = lo, n, False
    while sp > 0:
        sp -= 1
        l, m, join = st_lo[sp], st_n[sp], st_join[sp]
        if join:                                    # both halves summed: left + right
            vp -= 1
            right = vals[vp]
            vals[vp - 1] = vals[vp - 1] + right
        elif m <= 128:
            vals[vp] = _pairwise_block(a, l, m)
            vp += 1
        else:
            m2 = m // 2
            m2 -= m2 % 8
            st_lo[sp], st_n[sp], st_join[sp] = l, m, True            # then join
            st_lo[sp + 1], st_n[sp + 1], st_join[sp + 1] = l + m2, m - m2, False   # right second
            st_lo[sp + 2], st_n[sp + 2], st_join[sp + 2] = l, m2, False            # left first
            sp += 3
    return 0.0 + vals[0]


@njit
def cyclic_residual(tau_des, q_u_ce, q_free, s_c0, s_ce, lambda_q, q_tmpl, tau_virt, tau_tmpl, k_c0,
                    f, air, box_lo, box_hi, fw, axes, negate, dt, theta0, theta_d0, dcm, out, J):
    """Eqs. (10, 12, 14, 15-19) of C candidates (C, n, 2) of one timing, in place, once eq. (9)'s
    q_u[k_ce] and eq. (13)'s free DCM q_free (C, 2) are known: the target DCM (R_z = I: a
    division by 1 - lambda_q) and alpha into ``dcm`` (2, C, 2), and into ``out`` (7, C, n, 2, zeros)
    tau_req, the support limit's torque and ZMP, the flywheel of the residual (``fw`` (2, 3): per
    axis inertia, max torque, max angle; ``axes`` the wheels in use, ``negate`` the roll column's
    sign; an axis with inertia or max torque <= 0 takes nothing) with its angle and rate, and
    err2 = (tau_req - tau_ground - tau_wheel)^2 per sample and axis; J (C,) = 1/2 sum err2 dt (eq. 19,
    NumPy's sum: :func:`pairwise_sum`). The operations of cyclic_gait.solve_cyclic / target_dcm,
    torque_limits.limit_support and planner._Problem._residual in their order."""
    C = tau_des.shape[0]
    n = tau_des.shape[1]
    q_target, alpha = dcm[0], dcm[1]
    tau_req, tau_gr, p_gr, tw, th, thd, err2 = out[0], out[1], out[2], out[3], out[4], out[5], out[6]
    for c in range(C):
        for j in range(2):
            qt = (q_u_ce[c, j] - s_ce[c, j] + s_c0[c, j]) / (1.0 - lambda_q)
            q_target[c, j] = qt
            alpha[c, j] = (qt - q_free[c, j]) / q_tmpl[j] if abs(q_tmpl[j]) > 1e-12 else 0.0
        for k in range(n):
            for j in range(2):
                if k < k_c0:
                    tau_req[c, k, j] = tau_virt[k, j] + tau_des[c, k, j] + alpha[c, j] * tau_tmpl[k, j]
                else:
                    tau_req[c, k, j] = tau_des[c, k, j]
    support_limit(tau_req, f, air, box_lo, box_hi, tau_gr, p_gr)
    res = tau_req - tau_gr
    for c in range(C):
        for ax in range(2):
            if not axes[ax]:
                continue
            if fw[ax, 0] > 0 and fw[ax, 1] > 0:
                flywheel_axis(res[c], fw[ax, 0], fw[ax, 1], fw[ax, 2], dt, theta0[ax], theta_d0[ax], tw[c], th[c],
                              thd[c], ax, negate[ax])
            elif negate[ax]:                      # (distribute negates the roll column even when it is idle)
                for k in range(n):
                    tw[c, k, ax] = -tw[c, k, ax]
        for k in range(n):
            for j in range(2):
                e = res[c, k, j] - tw[c, k, j]
                err2[c, k, j] = e * e
        J[c] = 0.5 * pairwise_sum(err2[c].ravel(), 0, 2 * n) * dt


@njit
def timing_arrays(contact, z_dd, m, g, k_c0, w_single, n_virt, tau_virt_vec, tmpl, zmp_fac, f, air, tau_virt):
    """The per-timing arrays of planner._Timing, in place, from the model's contact and z_dd (n,):
    cyclic_gait.template_torque (eq. 12's shape: weight 1 in double support, ``w_single`` in single,
    0 in flight and from k_c0 on, times -m (g + z_dd)), cyclic_gait.zmp_torque_factor -m (g + z_dd)
    (n, 1), f = m (g + z_dd) and the flight mask of eq. (15), and the virtual torque held over the
    first ``n_virt`` samples (at most k_c0). The same operations in the same order as the references."""
    n = z_dd.shape[0]
    for k in range(n):
        gz = g + z_dd[k]
        neg = -m * gz
        c = contact[k]
        w = 0.0
        if k < k_c0:
            w = 1.0 if c == 2 else (w_single if c == 1 else 0.0)
        col = neg * w
        tmpl[k, 0] = col
        tmpl[k, 1] = col
        zmp_fac[k, 0] = neg
        f[k] = m * gz
        air[k] = c == 0
        if k < n_virt and k < k_c0:
            tau_virt[k, 0] = tau_virt_vec[0]
            tau_virt[k, 1] = tau_virt_vec[1]
        else:
            tau_virt[k, 0] = 0.0
            tau_virt[k, 1] = 0.0


# ---- the wrappers the fast cycle calls (same arguments and results as their references)

def wheel_params(flywheel):
    """(params (2, 3): per axis inertia, max torque, max angle; axes (2,) bool; negate (2,) bool) of a
    torque_limits.Flywheel, the kernels' form of its per-axis settings and column signs."""
    fw = np.array([[flywheel._axis(v, ax) for v in (flywheel.inertia_kgm2, flywheel.max_torque_Nm,
                                                    flywheel.max_angle_rad)] for ax in range(2)], float)
    return (fw, np.array([bool(a) for a in flywheel.axes]),
            np.array([flywheel._SIGN[ax] != 1.0 for ax in range(2)]))


def timing_terms(contact, z_dd, mass_kg: float, g_mps2: float, k_c0: int, single_support_weight: float,
                 n_virt: int, tau_virt_vec):
    """(tau_template (n, 2), zmp_torque (n, 1), f = m (g + z_dd) (n,), air (n,) bool, tau_virt (n, 2)) by
    :func:`timing_arrays`: cyclic_gait.template_torque and zmp_torque_factor, eq. (15)'s normal force
    factor and flight mask, and planner._Timing's held virtual torque, bit for bit."""
    z_dd = np.ascontiguousarray(z_dd, dtype=float)
    n = z_dd.shape[0]
    tmpl, zfac, f, tv = np.empty((n, 2)), np.empty((n, 1)), np.empty(n), np.empty((n, 2))
    air = np.empty(n, dtype=np.bool_)
    timing_arrays(np.ascontiguousarray(contact, dtype=np.int64), z_dd, float(mass_kg), float(g_mps2), int(k_c0),
                  float(single_support_weight), int(n_virt), np.asarray(tau_virt_vec, float), tmpl, zfac, f, air, tv)
    return tmpl, zfac, f, air, tv


def distribute(flywheel, tau_residual, dt_s: float, theta0=(0.0, 0.0), theta_d0=(0.0, 0.0)):
    """torque_limits.Flywheel.distribute (no return to upright) by :func:`flywheel_axis`: same
    results bit for bit."""
    r = np.ascontiguousarray(np.asarray(tau_residual, float))
    n = len(r)
    tw = np.zeros((n, 2)); th = np.zeros((n, 2)); thd = np.zeros((n, 2))
    fw, axes, negate = wheel_params(flywheel)
    for ax in range(2):
        if not axes[ax]:
            continue
        I, tmax, amax = fw[ax]
        if I > 0 and tmax > 0:
            flywheel_axis(r, float(I), float(tmax), float(amax), float(dt_s), float(theta0[ax]), float(theta_d0[ax]),
                          tw, th, thd, ax, bool(negate[ax]))
        elif negate[ax]:
            tw[:, ax] = -tw[:, ax]
    return tw, th, thd


def timeline_skeleton(steps, limits: dict, t_now: float, z_now: float, zd_now: float, cfg: dict):
    """modes.timeline_skeleton by :func:`skeleton_arrays` (same TimelineSkeleton bit for bit)."""
    from .modes import TimelineSkeleton
    dt = float(cfg["sample_dt_s"])
    S = len(steps)
    k_bounds = [0]
    n_flight, ds_ratio, t_start, T = [0] * S, [0.0] * S, [0.0] * S, [0.0] * S
    for i, s in enumerate(steps):
        ka = k_bounds[-1]
        kb = max(ka + 1, int(round((s.t_start + s.T - t_now) / dt)))      # s.t_end
        k_bounds.append(kb)
        lim = limits[s.mode]
        n_fl = int(round(lim.flight_s / dt)) if lim.flight_s > 0 else 0     # lim.jumps
        n_flight[i] = min(n_fl, kb - ka - 1) if kb - ka > 1 else 0
        r_ds = lim.double_support_ratio if s.ds_ratio is None else s.ds_ratio
        if lim.name == "walk" and r_ds > 0:
            ds_ratio[i] = r_ds
        t_start[i], T[i] = s.t_start, s.T
    n = k_bounds[-1]
    zmax = cfg.get("max_height_accel_mps2")
    t, z, z_dd, a = np.zeros((4, n))              # (a, ds: zero outside the walking double supports)
    contact, step_of = np.empty((2, n), dtype=int)
    ds = np.zeros(n, dtype=bool)
    kb_arr = np.array(k_bounds, dtype=np.int64)
    n_flight = np.array(n_flight, dtype=np.int64)
    ds_ratio = np.array(ds_ratio)
    zc, vc = skeleton_arrays(float(t_now), dt, float(cfg["g_mps2"]), float(cfg["z0_m"]),
                             math.nan if zmax is None else float(zmax), float(z_now), float(zd_now), kb_arr,
                             np.array(t_start, float), np.array(T, float), n_flight, ds_ratio, t, z, z_dd, contact,
                             step_of, ds, a)
    parts = []
    for i in range(S):
        ka, kb = k_bounds[i], k_bounds[i + 1]
        if ds_ratio[i] > 0:
            parts.append((ka, kb, kb - int(n_flight[i]), ds[ka:kb], a[ka:kb, None]))
        else:
            parts.append((ka, kb, kb - int(n_flight[i]), None, None))
    sk = TimelineSkeleton(k_start=kb_arr, t=t, z=z, z_dd=z_dd, contact=contact, step_of=step_of,
                          z_end=float(zc), v_end=float(vc), parts=parts)
    sk.kernel_args = (kb_arr, kb_arr[1:] - n_flight, ds_ratio > 0, ds, a)   # for build_timeline below
    return sk


def sole_box(sole: dict, margin: float) -> np.ndarray:
    """modes.foot_box's offsets (x0, x1, left y0, left y1, right y0, right y1) for :func:`timeline_poses`."""
    return np.array([sole["heel_x"] + margin, sole["toe_x"] - margin, sole["inner_y"] + margin,
                     sole["outer_y"] - margin, -sole["outer_y"] + margin, -sole["inner_y"] - margin])


def timeline_poses_many(candidates, sk, cfg: dict, box: np.ndarray, other_pose):
    """(p_des, box_lo, box_hi), each (C, n, 2) in C order, of C candidates (their steps over the
    timing of ``sk``, from :func:`timeline_skeleton` above; ``box``: :func:`sole_box`): what
    modes.build_timeline gives each, bit for bit. The candidates must step with the same feet."""
    sides = [s.side for s in candidates[0]]
    if any([s.side for s in c] != sides for c in candidates):
        raise ValueError("stacked candidates need one timing and one foot order")
    n, C, S = len(sk.t), len(candidates), len(sides)
    p, lo, hi = np.empty((C, n, 2)), np.empty((C, n, 2)), np.empty((C, n, 2))
    kb_arr, kf, has_ds, ds, a = sk.kernel_args
    pose = np.array([[s.pose for s in c] for c in candidates], float).reshape(C, S, 2)
    zf = np.array([[s.zmp_from for s in c] for c in candidates], float).reshape(C, S, 2)
    timeline_poses(kb_arr, kf, has_ds, ds, a, pose, zf, np.array(sides, dtype=np.int64),
                   np.asarray(other_pose, float), float(cfg["zmp_offset_x_m"]), box, p, lo, hi)
    return p, lo, hi


def build_timeline(steps, sk, cfg: dict, box: np.ndarray, other_pose):
    """modes.build_timeline(steps, ..., skeleton=sk) by :func:`timeline_poses` (``sk``: from
    :func:`timeline_skeleton` above; ``box``: :func:`sole_box`); same Timeline bit for bit."""
    from .modes import Timeline
    p, lo, hi = timeline_poses_many([steps], sk, cfg, box, other_pose)
    return Timeline(t=sk.t, z=sk.z, z_dd=sk.z_dd, p_des=p[0], box_lo=lo[0], box_hi=hi[0], contact=sk.contact,
                    step_of=sk.step_of, k_start=sk.k_start, z_end=sk.z_end, v_end=sk.v_end)


def cyclic_factors(A, B, k_c0: int, k_ce: int):
    """cyclic_gait.cyclic_factors by :func:`transition_rows` and :func:`row_weights` (the DCM
    split's eigen-decomposition and v_q^T phi(k_c0, 0) stay NumPy's): same factors bit for bit."""
    from .cyclic_gait import CyclicFactors
    from .ltvip import dcm_decomposition
    a = np.ascontiguousarray(np.asarray(A, float).reshape(-1, 4))
    b = np.ascontiguousarray(np.asarray(B, float))
    dcm = dcm_decomposition(transition_rows(a, k_ce, k_c0))                         # eq. (7)
    v_q = dcm.v_q
    g0, g1 = float(v_q[0]), float(v_q[1])
    c_cyc = row_weights(a, b, g0, g1, k_ce, k_c0)                                   # eq. (9) weights
    c_tgt = row_weights(a, b, g0, g1, k_c0, 0)[:k_c0]                               # eq. (13) weights
    gq = v_q @ transition_rows(a, k_c0, 0)                                          # v_q^T phi(k_c0, 0)
    return CyclicFactors(dcm.lambda_q, v_q, c_cyc, c_tgt, gq)


def limit_support(tau_req, z_dd, box_lo, box_hi, contact, mass_kg: float, g_mps2: float):
    """torque_limits.limit_support by :func:`support_limit` (same results bit for bit); the boxes
    have tau_req's shape, (n, 2) or (C, n, 2)."""
    f = mass_kg * (g_mps2 + np.asarray(z_dd, float))
    air = np.asarray(contact) == 0
    # C order (a copy only where a gather left another layout: one compiled signature, same values)
    t, lo, hi = (np.ascontiguousarray(x, dtype=float) for x in (tau_req, box_lo, box_hi))
    if not t.shape == lo.shape == hi.shape:
        raise ValueError(f"limit_support: tau_req {t.shape} and the boxes {lo.shape}, {hi.shape} differ in shape")
    tau, p = np.empty(t.shape), np.empty(t.shape)
    if t.ndim == 2:
        support_limit(t[None], f, air, lo[None], hi[None], tau[None], p[None])
    else:
        support_limit(t, f, air, lo, hi, tau, p)
    return tau, p


def warm_up(cfg: dict, limits: dict, box: np.ndarray) -> None:
    """Call every kernel once on a small problem of the planner's own types, so that Numba loads
    (or, in a fresh clone, compiles: ~5 s once, then cached in __pycache__) its machine code when
    the PlannerContext is built, not in the first 20 ms cycle (loading from the cache: ~0.5 s)."""
    from .ltvip import discretize
    from .modes import Step, nominal_steps
    from .torque_limits import Flywheel
    first = Step(side=-1, pose=np.array([0.0, -0.05]), t_start=0.0, T=0.3, mode="walk", zmp_from=np.zeros(2))
    names = list(limits)
    steps = nominal_steps(first, 4, np.zeros(2), [names[0]] + [names[-1]] * 3, limits, cfg)
    sk = timeline_skeleton(steps, limits, 0.05, float(cfg["z0_m"]), 0.0, cfg)
    tl = build_timeline(steps, sk, cfg, box, np.array([0.0, 0.05]))
    n = len(sk.t)
    A, B = discretize(sk.z, sk.z_dd, 5.0, float(cfg["sample_dt_s"]), float(cfg["g_mps2"]))
    try:
        cyclic_factors(A, B, int(sk.k_start[2]), n)
    except (ValueError, np.linalg.LinAlgError):
        pass
    tau = np.zeros((n, 2))
    limit_support(tau, sk.z_dd, tl.box_lo, tl.box_hi, sk.contact, 5.0, float(cfg["g_mps2"]))
    limit_support(tau[None], sk.z_dd, tl.box_lo[None], tl.box_hi[None], sk.contact, 5.0, float(cfg["g_mps2"]))
    distribute(Flywheel(0.05, 1.0, 0.2, (True, True)), np.ones((n, 2)), float(cfg["sample_dt_s"]))
    z2, z3 = np.zeros((1, 2)), np.zeros((1, n, 2))
    cyclic_residual(z3, z2, z2, z2, z2, 2.0, np.ones(2), np.zeros((2, 2)), np.zeros((2, 2)), 2,
                    np.ones(n), sk.contact == 0, z3 - 1.0, z3 + 1.0, np.array([[0.05, 1.0, 0.2], [0.05, 1.0, 0.2]]),
                    np.array([True, False]), np.array([False, True]), 0.01, np.zeros(2), np.zeros(2),
                    np.empty((2, 1, 2)), np.zeros((7, 1, n, 2)), np.empty(1))


def cyclic_cost(tm, tau_des, s_c0, s_ce, flywheel, dt_s: float, theta0, theta_d0, box_lo, box_hi,
                mass_kg: float, g_mps2: float, wheel=None, parts: bool = True):
    """What planner._Problem computes after the timeline, for one candidate (tau_des (n, 2), s_c0,
    s_ce (2,)) or stacked ones ((C, n, 2), (C, 2)): (J (C,), CyclicSolution, tau_ground, ZMP,
    tau_wheel, theta, theta_dot), the candidate axis dropped for one. Eq. (9)'s and (13)'s
    products are NumPy's (solve_cyclic's expressions on the same arrays), the rest is
    :func:`cyclic_residual`; J = 1/2 sum err2 dt by NumPy's sum: the same numbers as
    solve_cyclic + limit_support + _residual, bit for bit. ``tm`` (planner._Timing) keeps the
    kernel's per-timing arguments (``tm.jit_args``, made here if the timing has none); flywheel, dt
    and the wheel's start state are the cycle's (``wheel``: :func:`wheel_args` of them, made once a
    cycle). ``parts`` False: J alone (the rest None)."""
    f, t, k_c0, k_ce = tm.fac, tm.terms, tm.k_c0, tm.k_ce
    q_u_ce = f.c_cyc[k_c0:k_ce] @ tau_des[..., k_c0:k_ce, :]            # eq. (9), as solve_cyclic
    if f.lambda_q == 1.0:
        raise np.linalg.LinAlgError("Singular matrix")                   # what target_dcm raises
    q_free = t.q_x0_virt + f.c_tgt @ tau_des[..., :k_c0, :]
    one = tau_des.ndim == 2
    shape = (1,) + tau_des.shape if one else tau_des.shape
    C = shape[0]
    # (writable C-order views or copies of the same values: one compiled signature)
    td = np.ascontiguousarray(tau_des).reshape(shape)
    q_u2 = np.ascontiguousarray(q_u_ce, dtype=float).reshape(C, 2)
    qf2 = np.ascontiguousarray(q_free, dtype=float).reshape(C, 2)
    s0 = np.ascontiguousarray(s_c0, dtype=float).reshape(C, 2)
    se = np.ascontiguousarray(s_ce, dtype=float).reshape(C, 2)
    lo = np.ascontiguousarray(box_lo, dtype=float).reshape(shape)
    hi = np.ascontiguousarray(box_hi, dtype=float).reshape(shape)
    if tm.jit_args is None:          # what does not change within the timing (planner._Timing.build makes it)
        tm.jit_args = timing_args(tm, mass_kg, g_mps2)
    if wheel is None:
        wheel = wheel_args(flywheel, dt_s, theta0, theta_d0)
    dcm, out, J = np.empty((2, C, 2)), np.zeros((7,) + shape), np.empty(C)
    cyclic_residual(td, q_u2, qf2, s0, se, *tm.jit_args, lo, hi, *wheel, dcm, out, J)
    return cyclic_outputs(tm, J, dcm, out, qf2, one, parts)


def cyclic_cost_stacked(tm, tau_des, s_c0, s_ce, box_lo, box_hi, wheel):
    """:func:`cyclic_cost` of C candidates given in the kernel's own form: tau_des, box_lo, box_hi
    (C, n, 2) and s_c0, s_ce (C, 2), all C-order float arrays, ``tm.jit_args`` made, ``wheel`` from
    :func:`wheel_args` (the planner's single candidates, as a stack of one: no conversions).
    Returns the kernel's outputs (J (C,), dcm, out, q_free; :func:`cyclic_outputs` makes
    cyclic_cost's result of them)."""
    f, k_c0, k_ce = tm.fac, tm.k_c0, tm.k_ce
    q_u_ce = f.c_cyc[k_c0:k_ce] @ tau_des[..., k_c0:k_ce, :]            # eq. (9), as solve_cyclic
    if f.lambda_q == 1.0:
        raise np.linalg.LinAlgError("Singular matrix")                   # what target_dcm raises
    q_free = tm.terms.q_x0_virt + f.c_tgt @ tau_des[..., :k_c0, :]
    C = tau_des.shape[0]
    dcm, out, J = np.empty((2, C, 2)), np.zeros((7,) + tau_des.shape), np.empty(C)
    cyclic_residual(tau_des, q_u_ce, q_free, s_c0, s_ce, *tm.jit_args, box_lo, box_hi, *wheel, dcm, out, J)
    return J, dcm, out, q_free


def cyclic_outputs(tm, J, dcm, out, qf2, one: bool, parts: bool):
    """cyclic_cost's result from the kernel's outputs (the candidate axis dropped for ``one``)."""
    f = tm.fac
    if not parts:
        return J, None, None, None, None, None, None
    q_target, alpha = dcm
    tau_req, tau_gr, p_gr, tw, th, thd = out[:6]
    if one:
        q_target, alpha, tau_req, tau_gr, p_gr, tw, th, thd = (x[0] for x in (q_target, alpha, tau_req, tau_gr, p_gr,
                                                                               tw, th, thd))
        q_free = qf2[0]
    else:
        q_free = qf2
    from .cyclic_gait import CyclicSolution
    sol = CyclicSolution(alpha=alpha, q_target=q_target, q_free=q_free, q_template=tm.terms.q_template,
                         lambda_q=f.lambda_q, v_q=f.v_q, tau_req=tau_req)
    return J, sol, tau_gr, p_gr, tw, th, thd


def timing_args(tm, mass_kg: float, g_mps2: float) -> tuple:
    """:func:`cyclic_residual`'s per-timing arguments (lambda_q, q_template, tau_virt and tau_template
    of the target gait, k_c0, f = m (g + z_dd), flight mask) of a planner._Timing."""
    t = tm.terms
    return (float(tm.fac.lambda_q), np.ascontiguousarray(t.q_template, dtype=float),
            np.ascontiguousarray(t.tau_virt, dtype=float), np.ascontiguousarray(t.tau_template, dtype=float),
            int(tm.k_c0), mass_kg * (g_mps2 + np.asarray(tm.z_dd, float)), np.asarray(tm.contact) == 0)


def wheel_args(flywheel, dt_s: float, theta0, theta_d0) -> tuple:
    """:func:`cyclic_residual`'s wheel arguments: :func:`wheel_params`, dt and the start state."""
    return wheel_params(flywheel) + (float(dt_s), np.array(theta0, float).reshape(2),
                                     np.array(theta_d0, float).reshape(2))
