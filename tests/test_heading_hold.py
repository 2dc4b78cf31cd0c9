"""The heading hold's yaw filter on its own (heading_hold.HeadingHold, no simulation): it predicts
with the commanded turn rate, so a robot that turns exactly as commanded gets no correction (a
plain low-pass lags the turn by wz * tau and the loop over-turns by that), and straight it is the
plain low-pass bit for bit (the straight walks, their bags and results/ are unchanged)."""
from __future__ import annotations

import math

import pytest

from nao_gait_nodes.gaits.heading_hold import HeadingHold, wrap

DT = 0.02          # the planner period [s]
CFG = {"line_hold": {"enabled": False}}


def test_a_turn_as_commanded_needs_no_correction():
    h = HeadingHold(CFG)
    wz, psi = 0.3, 0.0
    h.reset(psi)
    for k in range(300):                        # 6 s; the robot turns exactly at wz
        out = h(k * DT, wz, psi, walking=True)
        psi = wrap(psi + wz * DT)
    assert h.correction == pytest.approx(0.0, abs=1e-9)
    assert out == pytest.approx(wz, abs=1e-9)
    # the lag a plain first-order low-pass would have had: wz * tau (5.2 deg here)
    tau = float(h.cfg["filter_tau_s"])
    assert math.degrees(wz * tau) == pytest.approx(5.16, abs=0.01)


def test_a_turn_slower_than_commanded_is_corrected():
    h = HeadingHold(CFG)
    psi = 0.0
    h.reset(psi)
    for k in range(300):                        # the robot realises 80 % of the commanded 0.3 rad/s
        h(k * DT, 0.3, psi, walking=True)
        psi = wrap(psi + (0.8 * 0.3 + 0.8 * h.correction) * DT)
    # closed loop, type 1: the steady error is (1 - 0.8) wz / (0.8 k)
    assert wrap(h.psi_ref - h.psi_f) == pytest.approx(0.2 * 0.3 / (0.8 * float(h.cfg["k_psi_per_s"])), rel=0.02)


def test_straight_it_is_the_plain_low_pass_bit_for_bit():
    h = HeadingHold(CFG)
    h.reset(0.0)
    tau = float(h.cfg["filter_tau_s"])
    psi_f = 0.0
    for k in range(200):
        yaw = 0.03 * math.sin(2 * math.pi * k * DT / 0.6) + 0.001 * k     # step wobble plus a slip
        h(k * DT, 0.0, yaw, walking=True)
        if k:                                   # the plain low-pass over the same dt
            a = 1.0 - math.exp(-(k * DT - (k - 1) * DT) / tau)
            psi_f = wrap(psi_f + a * wrap(yaw - psi_f))
        assert h.psi_f == psi_f
