"""The bridge's stream rates over a lockstep run, in sim time, through the ros2 tools
(issue 3: every stream within 1 % of its nominal rate).

One run: the bridge (hold controller) in lockstep behind the standing pacer
(tests/fixtures/replay_tier.py: it starts the run once the recorder listens and paces
it to 0.15 sim s per wall s), recorded with ``ros2 bag record``, while two
``ros2 topic hz -s`` measure a 5 ms and a 20 ms stream live. Then ``ros2 bag info``
gives the count per topic; the run's sim duration is the span of the recorded /clock.
rate = (count - 1) / sim duration: a stream of period P over [0, T] has T / P + 1 samples.
"""
from __future__ import annotations

import re
import signal
import subprocess
import sys

import pytest

from nao_sim_bridge import contract
from nao_sim_bridge.bag import BagReader
from nao_sim_bridge.bag.replay import header_stamp_ns

from fixtures.bag_helpers import stop, wait_until_idle
from fixtures.graph_helpers import ROS2, ROOT
from ros_probe import RosProbe

SENSORS = ("/joint_states", "/sensors/imu", "/sensors/fsr/left", "/sensors/fsr/right",
           "/sensors/fsr/cells")
STREAMS = (["/clock", "/controller/joint_targets", "/ground_truth/odom", "/ground_truth/com"]
           + [s + tag for s in SENSORS for tag in contract.RATE_TAGS])
RECORDED = STREAMS + ["/events", "/diagnostics"]
PACER = ROOT / "tests" / "fixtures" / "replay_tier.py"
DURATION_S = 3.0
#: sim/wall ratio of the run: slow enough that on 2 shared cores neither the recorder nor the
#: best-effort, depth-5 subscription of ros2 topic hz (sensor-data QoS, as ros2cli) loses
#: samples. Measured at 0.3 (load average 3): hz -s lost 12 of 600 /joint_states_5ms
#: samples in a stall (196.3 Hz, -1.8 %) in 2 of 7 runs; the bag counts were exact in all.
PACE_RTF = 0.15
HZ_TOPICS = ("/joint_states_5ms", "/sensors/imu_20ms")
TOLERANCE = 0.01


def bag_info_counts(text: str) -> dict:
    return {m.group(1): int(m.group(2))
            for m in re.finditer(r"Topic: (\S+) \| Type: \S+ \| Count: (\d+)", text)}


def published_counts(bag) -> dict:
    """The bridge's published_* counts from its last /diagnostics in the bag (tells a
    stream the bridge did not publish from one the recorder lost)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    last = {}
    for m in BagReader(bag).messages(["/diagnostics"]):
        for st in deserialize_message(m.data, DiagnosticArray).status:
            last = {kv.key[len("published_"):]: kv.value for kv in st.values
                    if kv.key.startswith("published_")} or last
    return last


def hz_rate(text: str) -> float:
    rates = re.findall(r"average rate: ([0-9.]+)", text)
    assert rates, f"ros2 topic hz printed no rate:\n{text}"
    return float(rates[-1])


def test_every_stream_within_one_percent_of_nominal_in_sim_time(ros_domain, procs, tmp_path):
    bag = tmp_path / "rates"
    rec = procs.start([ROS2, "bag", "record", "-o", str(bag), *RECORDED],
                      stdout=open(tmp_path / "recorder.log", "w"))
    bridge = procs.start(
        [ROS2, "run", "nao_sim_bridge", "bridge", "--ros-args", "-p", "mode:=lockstep",
         "-p", "lockstep_wait_topic:=/gait/reference", "-p", "lockstep_timeout_s:=30.0",
         "-p", "lockstep_resend_s:=15.0", "-p", f"duration_s:={DURATION_S!r}"],
        stdout=open(tmp_path / "bridge.log", "w"))
    # real Jazzy's `topic hz` runs until Ctrl-C (no duration flag): stopped after the run
    hz = {t: procs.start([ROS2, "topic", "hz", "-s", t]) for t in HZ_TOPICS}
    probe = RosProbe("rates_probe")
    try:
        # the two hz subscriptions and the recorder's are there before the run starts
        assert probe.spin_until(lambda: all(probe.node.count_subscribers(t) >= 2 for t in HZ_TOPICS), 30.0), \
            "ros2 topic hz / the recorder did not subscribe"
        procs.start([sys.executable, str(PACER), "pace", "--real-time-factor", str(PACE_RTF),
                     "--record", *RECORDED], stdout=open(tmp_path / "pacer.log", "w"))
        assert probe.spin_until(lambda: bridge.poll() is not None, 30.0 + 3 * DURATION_S / PACE_RTF), \
            "the bridge run did not finish"
    finally:
        probe.close()
    log = (tmp_path / "bridge.log").read_text()
    assert bridge.returncode == 0 and "lockstep timeouts 0" in log, log
    for p in hz.values():
        p.send_signal(signal.SIGINT)
    hz_out = {t: p.communicate(timeout=30)[0] for t, p in hz.items()}
    wait_until_idle(bag)
    stop(rec)

    info = subprocess.run([ROS2, "bag", "info", str(bag)], capture_output=True,
                                        text=True, timeout=60)
    assert info.returncode == 0, info.stderr
    counts = bag_info_counts(info.stdout)
    assert set(STREAMS) <= set(counts), info.stdout
    clock = [header_stamp_ns(m.data) for m in BagReader(bag).messages(["/clock"])]
    sim_s = (max(clock) - min(clock)) * 1e-9
    assert sim_s == pytest.approx(DURATION_S, abs=contract.PHYSICS_DT_S)

    rates = {t: (counts[t] - 1) / sim_s for t in STREAMS}
    off = {t: rates[t] * contract.topic(t).period_s - 1.0 for t in STREAMS}
    bad = {t: f"{rates[t]:.2f} Hz (nominal {1 / contract.topic(t).period_s:g} Hz)"
           for t in STREAMS if abs(off[t]) > TOLERANCE}
    print("rates from ros2 bag info / sim duration:",
          {t: f"{rates[t]:.3f} Hz ({100 * off[t]:+.3f} %)" for t in STREAMS})
    assert not bad, (f"streams off their nominal rate by more than 1 %: {bad}; the bridge's own "
                     f"published_* counts: {published_counts(bag)}")

    for t, text in hz_out.items():
        nominal = 1.0 / contract.topic(t).period_s
        rate = hz_rate(text)
        print(f"ros2 topic hz -s {t}: {text.strip().splitlines()[-2:]}")
        assert abs(rate / nominal - 1.0) <= TOLERANCE, \
            f"ros2 topic hz -s {t}: {rate} Hz, nominal {nominal} Hz; output:\n{text}"
