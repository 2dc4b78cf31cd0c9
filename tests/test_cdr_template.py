"""cdr_template: bytes refilled in place equal what Fast DDS put on the wire (the reference bag)."""
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, JointState

from nao_sim_bridge.cdr_template import CdrTemplate

BAG = Path(__file__).resolve().parents[1] / "bags" / "walk_zmp" / "walk_zmp_0.mcap"


def recorded(topic, n=5):
    out = []
    with open(BAG, "rb") as f:
        for _, ch, msg in make_reader(f).iter_messages(topics=[topic]):
            out.append(msg.data)
            if len(out) == n:
                break
    assert len(out) == n, f"{topic}: not in {BAG}"
    return out


@pytest.mark.parametrize("topic, cls, fields", [
    ("/joint_states_5ms", JointState, {"header.stamp": 0, "position": 26, "velocity": 26, "effort": 26}),
    ("/sensors/imu_5ms", Imu, dict({"header.stamp": 0}, **{f"{v}.{a}": 1 for v, axes in (
        ("orientation", "wxyz"), ("angular_velocity", "xyz"), ("linear_acceleration", "xyz")) for a in axes})),
])
def test_refilled_template_equals_the_recorded_wire_bytes(topic, cls, fields):
    samples = recorded(topic)
    layout = deserialize_message(samples[0], cls)
    tpl = CdrTemplate(layout, dict(fields))
    assert tpl.bytes() != samples[0]                  # the markers are in it now
    for data in samples[::-1]:                        # fill each sample in turn
        m = deserialize_message(data, cls)
        tpl.set_stamp(m.header.stamp.sec, m.header.stamp.nanosec)
        for path, n in fields.items():
            if n == 0:
                continue
            obj = m
            for part in path.split("."):
                obj = getattr(obj, part)
            tpl.set(path, np.asarray(obj, dtype=float))
        assert tpl.bytes() == data


def test_a_field_that_cannot_be_located_is_an_error():
    with pytest.raises(AttributeError):
        CdrTemplate(JointState(), {"header.stamp": 0, "no_such_field": 3})
