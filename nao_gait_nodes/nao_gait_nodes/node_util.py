"""Shared pieces of the gait-stack nodes: parameters from YAML defaults, sensor messages to
the ROS-free data of the cores, and the per-tier diagnostics."""
from __future__ import annotations

import time
from typing import Any, Dict

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from nao_sim_bridge.config_util import load_yaml
from nao_sim_bridge.controller import SensorFrame
from nao_sim_bridge.ros_util import declare_parameters_from, run_node  # noqa: F401 (re-exported)

from .trajectory_codec import stamp_ns


def declare_from_yaml(node, defaults: Dict[str, Any], rules=None,
                      descriptions: Dict[str, str] | None = None) -> Dict[str, Any]:
    """Declare every key of ``defaults`` as a parameter (read-only unless ``rules`` says
    otherwise, described by ``descriptions``); return the values in effect."""
    return declare_parameters_from(node, defaults, rules, descriptions)


def optional_yaml(path: str) -> dict | None:
    return load_yaml(path) if path else None


def step_index(msg, dt_ns: int) -> int:
    """Physics step of a stamped message (sim time = step * dt, exactly as in batch mode)."""
    ns = stamp_ns(msg.header.stamp)
    k = round(ns / dt_ns)
    if abs(k * dt_ns - ns) > dt_ns // 10:
        raise ValueError(f"stamp {ns} ns is not on the physics grid of {dt_ns} ns")
    return k


def sensor_frame(t_s: float, js, imu, cells) -> SensorFrame:
    """JointState + Imu + FSR cells of one sample -> controller.SensorFrame."""
    q = imu.orientation
    return SensorFrame(
        t_s=t_s, joint_pos=np.array(js.position), joint_vel=np.array(js.velocity),
        joint_effort=np.array(js.effort), fsr=np.array(cells.effort),
        gyro=np.array([imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z]),
        accel=np.array([imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z]),
        torso_quat=np.array([q.w, q.x, q.y, q.z]))


class TierDiagnostics:
    """Counts a tier's cycles, late answers and rejected inputs; publishes /diagnostics."""

    def __init__(self, node, publisher, name: str, period_s: float):
        self.node, self.pub, self.name, self.period_s = node, publisher, name, period_s
        self.counts: Dict[str, int] = {"cycles": 0, "deadline_misses": 0, "rejected_inputs": 0}
        self._last = time.monotonic()
        self.max_compute_s = 0.0

    def cycle(self, compute_s: float) -> None:
        self.counts["cycles"] += 1
        self.max_compute_s = max(self.max_compute_s, compute_s)
        if compute_s > self.period_s:
            self.counts["deadline_misses"] += 1

    def reject(self, what: str, err: Exception) -> None:
        self.counts["rejected_inputs"] += 1
        self.node.get_logger().error(f"rejected {what}: {err}")

    def maybe_publish(self, extra: Dict[str, str] | None = None, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last < 1.0:
            return
        self._last = now
        values = {k: str(v) for k, v in self.counts.items()}
        values["max_compute_ms"] = f"{self.max_compute_s * 1e3:.3f}"
        values.update(extra or {})
        level = DiagnosticStatus.WARN if self.counts["deadline_misses"] or self.counts["rejected_inputs"] \
            else DiagnosticStatus.OK
        st = DiagnosticStatus(level=level, name=self.name, message="running", hardware_id="nao_sim",
                              values=[KeyValue(key=k, value=v) for k, v in values.items()])
        self.pub.publish(DiagnosticArray(status=[st]))
