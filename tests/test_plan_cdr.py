"""plan_cdr.plan_to_cdr gives the wire bytes of trajectory_codec.plan_to_msg (byte for byte)."""
from __future__ import annotations

import numpy as np
from rclpy.serialization import serialize_message

from nao_sim_bridge.cdr_template import _data_bytes
from nao_gait_nodes import trajectory_codec as tc
from nao_gait_nodes.gait_api import Plan
from nao_gait_nodes.plan_cdr import plan_to_cdr


def wire(msg) -> bytes:
    """What publish(msg) puts on the wire: rclpy's CDR with zero padding, no trailing padding
    (the CDR templates' form, checked against the reference bags in test_cdr_template.py)."""
    blob = bytearray(serialize_message(msg))
    mask = _data_bytes(msg)
    blob[2:4] = b"\x00\x00"
    for i, used in enumerate(mask):
        if not used:
            blob[4 + i] = 0
    return bytes(blob[:4 + len(mask)])


def _plan(rng, n, full=True):
    def a(*shape):
        return rng.normal(size=shape)
    return Plan(t_s=1.234 + np.arange(n) * 0.02, com=a(n, 3), zmp=a(n, 2), dcm=a(n, 2), l_sole=a(n, 4),
                r_sole=a(n, 4), support=rng.choice([-1.0, 0.0, 1.0], n), torso_pitch=a(n),
                com_vel=a(n, 3) if full else None, zmp_ref=a(n, 2) if full else None,
                ankle_offset=a(n, 2) if full else None,
                flight=(rng.random(n) > 0.5).astype(float) if full else None)


def test_plan_to_cdr_is_the_wire_form_of_plan_to_msg():
    rng = np.random.default_rng(11)
    for n, full, t_ans in ((44, True, 1.234), (44, False, 1.234), (3, True, 0.0), (44, True, 7.5), (1, False, 12.0)):
        plan = _plan(rng, n, full)
        plan.dcm[0, 1] = np.nan          # NaN fields travel bit for bit
        got = plan_to_cdr(plan, t_ans)
        assert got == wire(tc.plan_to_msg(plan, t_ans)), (n, full)
