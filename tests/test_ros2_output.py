"""What `ros2` prints, checked with flags that real Jazzy's ros2cli and rosbag2 have, so the
same tests run against the fallback (venv) and the real CLI (Docker image). `ros2` is the one
on PATH."""
from __future__ import annotations

import re
import subprocess
import sys
import time

from fixtures.graph_helpers import FIXTURES, ros2, ros2_until
from nao_sim_bridge.bag import BagWriter, qos_to_dict
from nao_sim_bridge.bag.info import format_file_size


def _source(procs):
    p = procs.start([sys.executable, str(FIXTURES / "echo_source.py")])
    ros2_until(lambda r: "/diag" in r.stdout, "topic", "list", timeout_s=30)
    return p


def test_echo_prints_bytes_truncates_at_128_and_echoes_a_list_field(ros_domain, procs):
    _source(procs)
    r = ros2("topic", "echo", "/bytes", "--once", timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.endswith('data:\n- "\\x01"\n- "\\x02"\n---\n'), r.stdout
    r = ros2("topic", "echo", "/long", "--once", timeout=60)
    assert r.stdout == "data: " + "x" * 128 + "...\n---\n", r.stdout
    r = ros2("topic", "echo", "/long", "--once", "--full-length", timeout=60)
    assert r.stdout == "data: " + "x" * 200 + "\n---\n", r.stdout
    r = ros2("topic", "echo", "/diag", "--once", "--field", "status", timeout=60)
    assert r.returncode == 0, r.stderr
    assert re.search(r"^- level: \"\\x01\"\n  name: bridge\n  message: ok\n", r.stdout, re.M), r.stdout
    assert "  - key: k\n    value: v\n" in r.stdout


def test_echo_once_with_timeout_and_no_message_exits_0(ros_domain):
    t0 = time.monotonic()
    r = ros2("topic", "echo", "/nobody_publishes", "std_msgs/msg/String", "--once", "--timeout", "2",
             timeout=60)
    assert r.returncode == 0 and r.stdout == "", (r.returncode, r.stdout, r.stderr)
    assert time.monotonic() - t0 >= 2.0


def test_bag_info_size_of_the_data_files_in_rosbag2_format(tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    bag = tmp_path / "b"
    w = BagWriter(bag)
    w.add_topic("/s", "std_msgs/msg/String", [qos_to_dict()])
    for i in range(2000):
        w.write("/s", serialize_message(String(data=f"{i:06d}" * 20)), 10**18 + i * 10**6)
    w.close()
    r = subprocess.run(["ros2", "bag", "info", str(bag)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("\nFiles:"), r.stdout[:80]
    (mcap,) = bag.glob("*.mcap")
    size = re.search(r"^Bag size: +(.+)$", r.stdout, re.M).group(1)
    assert size == format_file_size(mcap.stat().st_size)          # metadata.yaml not counted
    assert re.fullmatch(r"\d+\.\d (KiB|MiB)", size), size
