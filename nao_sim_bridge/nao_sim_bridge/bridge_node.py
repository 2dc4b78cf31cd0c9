"""The simulation bridge node: the robot of the graph.

A thin adapter around :class:`~nao_sim_bridge.bridge_core.BridgeCore`:
parameters in (defaults in ``config/bridge.yaml``), topics out per the
contract (``contract.py``). Physics and the 0.5 ms controller run in this
process; the 5 ms and 20 ms tiers are other nodes.

Modes (DESIGN.md §4):

* ``realtime``: paced to wall clock x ``real_time_factor``; a 5 ms cycle that
  ends later than its wall deadline is a deadline miss (counted on /diagnostics).
* ``lockstep``: after publishing the sensor data of a 5 ms boundary the bridge
  waits until ``lockstep_wait_topic`` delivers a message stamped with that
  boundary's sim time; same inputs give the same published data. With no
  wait topic it free-runs as fast as the machine allows.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
import numpy as np
import rclpy
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PointStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import SetBool, Trigger

from . import contract
from .bridge_core import BridgeCore, controller_codec, load_controller
from .cdr_template import CdrTemplate
from .model.build_urdf import IMU_FRAME
from .config_util import config_path, load_yaml, package_config, parameter_comments
from .ros_util import (ParamRule, contract_publisher, contract_subscription, declare_parameters_from,
                       msg_class, run_node, running)
from .validation import Rejected, check_push, check_stamp_window, check_trajectory, load_limits
from .validation import stamp_ns as valid_stamp_ns

DEFAULTS = package_config(__file__, "bridge")
DESCRIPTIONS = parameter_comments(config_path(__file__, "bridge"))
MODES = ("realtime", "lockstep")
UNSTABLE_ACTIONS = ("stop", "reset")
#: Exit status when MuJoCo reported an unstable simulation and on_sim_unstable is stop.
EXIT_SIM_UNSTABLE = 6
#: What each parameter accepts beyond its type. Bounds are sanity limits, not model values:
#: a period below 10 us or above 1 s, or a real-time factor outside 1e-3..1e3, is a typo.
#: Only the parameters marked runtime take effect when changed while running; the others
#: are read-only (``ros2 param set`` is refused with the reason).
PARAM_RULES = {
    "physics_dt_s": ParamRule(range=(1e-5, 1.0)),
    "period_fast_s": ParamRule(range=(1e-5, 1.0)),
    "period_mid_s": ParamRule(range=(1e-5, 1.0)),
    "period_slow_s": ParamRule(range=(1e-5, 1.0)),
    "diagnostics_period_s": ParamRule(range=(1e-3, 3600.0)),
    "mode": ParamRule(choices=MODES),
    "real_time_factor": ParamRule(range=(1e-3, 1e3), runtime=True),
    "lockstep_timeout_s": ParamRule(range=(1e-3, 3600.0)),
    "lockstep_max_timeouts": ParamRule(range=(1, 2**31 - 1)),
    "lockstep_resend_s": ParamRule(range=(1e-3, 3600.0)),
    "duration_s": ParamRule(range=(0.0, 1e9)),
    "push_duration_s": ParamRule(range=(1e-5, 3600.0)),
    "push_at_s": ParamRule(range=(-1.0, 1e9)),
    "reset_keyframe": ParamRule(runtime=True),
    "step_n": ParamRule(range=(1, 2**31 - 1), runtime=True),
    "tier_loss_timeout_s": ParamRule(range=(0.0, 3600.0)),
    "on_sim_unstable": ParamRule(choices=UNSTABLE_ACTIONS),
}


def parse_push_point(text: str):
    """The ``push_point_m`` parameter: "" = the push acts at the body's CoM (None), else "x,y,z" in
    the body's frame [m] (a string, so that "at the CoM" needs no sentinel number and a point given
    as Python's repr of floats arrives bit for bit, as the batch runner's scenario has it)."""
    if not str(text).strip():
        return None
    try:
        xyz = [float(v) for v in str(text).split(",")]
    except ValueError:
        xyz = []
    if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
        raise ValueError(f"parameter push_point_m must be '' (the body's CoM) or 'x,y,z' in the body frame [m], "
                         f"got {text!r}")
    return xyz


class TierLost(RuntimeError):
    """Lockstep cannot go on: the tier above stopped answering."""


def _quat_matrix(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _time_msg(ns: int) -> TimeMsg:
    return TimeMsg(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class BridgeNode(Node):
    def __init__(self, **kw):
        super().__init__("nao_sim_bridge", **kw)
        p = declare_parameters_from(self, DEFAULTS, PARAM_RULES, DESCRIPTIONS, self._on_param_change)
        self.limits = load_limits(overrides=load_yaml(p["validation_config"]) if p["validation_config"] else None)
        self._check_params(p)
        self.p = p

        from .sim import NaoSim   # MuJoCo loads here, after the parameters are known good
        sim_cfg = load_yaml(p["sim_config"]) if p["sim_config"] else {}
        sim_cfg["timestep_s"] = p["physics_dt_s"]
        self.sim = NaoSim(sim_cfg)
        ctrl_cfg = load_yaml(p["controller_config"]) if p["controller_config"] else None
        if p["controller_gait"]:
            ctrl_cfg = dict(ctrl_cfg or {}, gait=p["controller_gait"])
        controller = load_controller(p["controller"], ctrl_cfg)
        self.core = BridgeCore(self.sim, controller, period_fast_s=p["period_fast_s"],
                               period_mid_s=p["period_mid_s"], period_slow_s=p["period_slow_s"],
                               push_duration_s=p["push_duration_s"], keyframe=p["keyframe"],
                               clamp_out_of_range=p["clamp_out_of_range"], limits=self.limits,
                               tier_loss_s=p["tier_loss_timeout_s"] if p["mode"] == "realtime" else 0.0)
        self._dt_ns = int(round(self.sim.dt * 1e9))
        self._clock_every_step = bool(p["clock_every_step"])     # read once: publish_due runs every 0.5 ms
        if p["push_at_s"] >= 0:
            self.core.schedule_push(p["push_at_s"], p["push_body"], p["push_force_N"],
                                    parse_push_point(p["push_point_m"]))

        # publishers -------------------------------------------------------
        self.pub = {}

        def publisher(name):
            # the 0.5 ms streams best-effort where asked (an option; the contract has them reliable)
            fast = contract.topic(name).qos == contract.FAST_SENSOR_QOS
            return contract_publisher(self, name, False if fast and not p["fast_streams_reliable"] else None)
        for tag in contract.RATE_TAGS:
            for base in ("/joint_states", "/sensors/imu", "/sensors/fsr/left",
                         "/sensors/fsr/right", "/sensors/fsr/cells"):
                self.pub[base + tag] = publisher(base + tag)
        for name in ("/clock", "/controller/joint_targets", "/ground_truth/odom",
                     "/ground_truth/com", "/events", "/diagnostics"):
            self.pub[name] = publisher(name)
        # a model-based controller (the stabilizer) reports its desired-model correction to the
        # state manager every 5 ms (Honda §II: prediction from the controller's newest state)
        # The plugin names the module that encodes its messages (bridge_core.controller_codec), so
        # the bridge imports no package above it; a controller without one has neither topic.
        self._codec = controller_codec(self.core.controller)
        self._stab_state = None
        if self._codec is not None:
            # the wire bytes where the codec writes them directly (publish(bytes): no message
            # objects, no conversion), else the message
            self._stab_state = getattr(self._codec, "controller_state_to_cdr", None) or \
                self._codec.controller_state_to_msg
            self.pub["/stabilizer/state"] = contract_publisher(self, "/stabilizer/state")
        self._make_messages()
        self._start_robot_description_and_tf()
        for t in ("/" + x.strip().lstrip("/") for x in p["start_when_subscribed"].split(",") if x.strip()):
            if t not in self.pub:
                raise ValueError(f"start_when_subscribed: the bridge does not publish {t!r}")

        # subscriptions and services ----------------------------------------
        contract_subscription(self, "/joint_targets", self._on_joint_targets)
        contract_subscription(self, "/joint_stiffness", self._on_joint_stiffness)
        contract_subscription(self, "/push", self._on_push)
        self._answered_ns = -1
        self._served_at_step = -1      # step whose lockstep wait already spun the executor
        # contract keys are the root-namespace names; a relative value names the same topic
        self._wait_topic = "/" + p["lockstep_wait_topic"].lstrip("/") if p["lockstep_wait_topic"] else ""
        ref_topics = {"/gait/reference"} | ({self._wait_topic} if self._wait_topic else set())
        self._tier_sub = None
        # /gait/reference as bytes where the codec decodes them (no message objects per 5 ms)
        raw_refs = self._codec is not None and hasattr(self._codec, "references_from_cdr")
        for name in sorted(ref_topics):
            if name == "/gait/reference" and raw_refs:
                sub = contract_subscription(self, name, self._on_reference_bytes, raw=True)
            else:
                sub = contract_subscription(self, name, lambda m, n=name: self._on_tier_answer(n, m))
            if name == self._wait_topic:
                self._tier_sub = sub
        self.create_service(Trigger, "sim/reset", self._srv_reset)     # contract.SERVICES: relative
        self.create_service(SetBool, "sim/pause", self._srv_pause)
        self.create_service(Trigger, "sim/step", self._srv_step)

        self.paused = False
        self._reset_pending = False
        self.deadline_misses = 0
        self.lockstep_timeouts = 0
        self.lockstep_resends = 0
        self._consecutive_timeouts = 0
        self._wall0 = time.monotonic()
        self._sim0 = self.core.t_s
        self._last_diag_wall = self._wall0
        self._last_diag_sim = self.core.t_s
        self.published = {name: 0 for name in self.pub}
        self.published["/robot_description"] = 1
        self.get_logger().info(
            f"NAO bridge up: mode={p['mode']} dt={self.sim.dt*1e3:g} ms controller={p['controller']} "
            f"mass={self.sim.total_mass():.3f} kg")

    # ---------------------------------------------------------------- checks
    def _on_param_change(self, name: str, value) -> None:
        """A validated runtime change (PARAM_RULES runtime): it is in self.p already."""
        if name == "real_time_factor":
            self._rtf_changed = True        # the realtime loop restarts its pacing from now
        self.get_logger().info(f"parameter {name} set to {value!r}")

    def _check_params(self, p) -> None:
        if p["mode"] not in MODES:
            raise ValueError(f"parameter mode must be one of {MODES}, got {p['mode']!r}")
        import math

        def positive(name, allow_zero=False):
            v = p[name]
            if not (math.isfinite(v) and (v >= 0 if allow_zero else v > 0)):
                raise ValueError(f"parameter {name} must be a finite number {'>=' if allow_zero else '>'} 0, "
                                 f"got {v}")
        for name in ("real_time_factor", "lockstep_timeout_s", "lockstep_resend_s", "diagnostics_period_s",
                     "push_duration_s", "physics_dt_s"):
            positive(name)
        for name in ("duration_s", "tier_loss_timeout_s"):
            positive(name, allow_zero=True)
        if not math.isfinite(p["push_at_s"]):
            raise ValueError(f"parameter push_at_s must be finite, got {p['push_at_s']}")
        if p["lockstep_max_timeouts"] < 1:
            raise ValueError(f"parameter lockstep_max_timeouts must be >= 1, got {p['lockstep_max_timeouts']}")
        if p["on_sim_unstable"] not in UNSTABLE_ACTIONS:
            raise ValueError(f"parameter on_sim_unstable must be one of {UNSTABLE_ACTIONS}, "
                             f"got {p['on_sim_unstable']!r}")
        wt = p["lockstep_wait_topic"]
        wt_abs = "/" + wt.lstrip("/")
        if wt and wt_abs not in contract.TOPICS:
            raise ValueError(f"lockstep_wait_topic {wt!r} is not in the contract")
        if wt and not hasattr(msg_class(contract.topic(wt_abs).type)(), "header"):
            raise ValueError(f"lockstep_wait_topic {wt!r}: its type {contract.topic(wt_abs).type} has no "
                             f"header stamp to match the cycle with")
        if len(p["push_force_N"]) != 3:
            raise ValueError(f"parameter push_force_N needs 3 values [N], got {p['push_force_N']}")
        parse_push_point(p["push_point_m"])      # a ValueError naming the parameter
        if p["push_at_s"] >= 0:
            try:
                check_push(p["push_force_N"], p["push_duration_s"], self.limits)
            except Rejected as e:
                raise ValueError(f"parameter push_force_N / push_duration_s: {e}") from None
        for k in ("sim_config", "controller_config"):
            if p[k] and not Path(p[k]).is_file():
                raise ValueError(f"parameter {k}: no such file {p[k]!r}")

    # ------------------------------------------------------- URDF and /tf
    def _start_robot_description_and_tf(self) -> None:
        """/robot_description once (latched) and, where tf2_msgs is installed, /tf every 20 ms
        (world -> base_link from the torso pose, the URDF's joints from the joint positions:
        what robot_state_publisher would send). Without tf2_msgs the recorder writes /tf into
        the bags from the same data (bag/tf.py)."""
        from std_msgs.msg import String
        from .model import MODEL_URDF
        from .tf_tree import UrdfTree
        urdf = MODEL_URDF.read_text(encoding="utf-8")
        self.pub["/robot_description"] = contract_publisher(self, "/robot_description")
        self.pub["/robot_description"].publish(String(data=urdf))     # counted in __init__
        self._tf = None
        if not self.p["publish_tf"]:
            return
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self.get_logger().info("no tf2_msgs here: /tf is not published live (the recorder "
                                   "writes it into bags)")
            return
        from geometry_msgs.msg import TransformStamped
        self.pub["/tf"] = contract_publisher(self, "/tf")
        self._tf = (UrdfTree.from_string(urdf), TFMessage, TransformStamped)

    def _publish_tf(self, stamp) -> None:
        """``stamp``: (sec, nanosec)."""
        from .bag.tf import robot_transforms
        tree, TFMessage, TransformStamped = self._tf
        stamp = TimeMsg(sec=stamp[0], nanosec=stamp[1])
        pos, quat = self.sim.torso_pose()
        q = dict(zip(contract.JOINT_NAMES, self.core.frame.joint_pos.tolist()))
        msg = TFMessage()
        for parent, child, xyz, rot in robot_transforms(tree, q, pos, quat):
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = \
                (float(v) for v in xyz)
            (t.transform.rotation.w, t.transform.rotation.x, t.transform.rotation.y,
             t.transform.rotation.z) = (float(v) for v in rot)
            msg.transforms.append(t)
        self._publish("/tf", msg)

    # -------------------------------------------------------------- messages
    def _make_messages(self) -> None:
        """The messages of the per-step streams, each serialized once (cdr_template): the loop
        writes the numbers into the bytes and publishes those (byte for byte what
        publish(msg) would send, at a tenth of the cost)."""
        fsr_xy = self.sim.params["fsr"]      # cell positions in the sole frame (NAO_FACTS §4)
        self._cell_xy = {"left": np.array([fsr_xy[c][:2] for c in contract.FSR_CELLS_LEFT]),
                         "right": np.array([fsr_xy[c][:2] for c in contract.FSR_CELLS_RIGHT])}
        n, stamp = len(contract.JOINT_NAMES), {"header.stamp": 0}
        js = JointState(name=list(contract.JOINT_NAMES), position=[0.0] * n, velocity=[0.0] * n,
                        effort=[0.0] * n)
        self.t_js = CdrTemplate(js, dict(stamp, position=n, velocity=n, effort=n))
        targets = JointState(name=list(contract.JOINT_NAMES), position=[0.0] * n)
        self.t_targets = CdrTemplate(targets, dict(stamp, position=n))
        imu = Imu()
        imu.header.frame_id = IMU_FRAME         # a frame of the URDF (accelerometer site)
        self._imu_fields = ("orientation.w", "orientation.x", "orientation.y", "orientation.z",
                            "angular_velocity.x", "angular_velocity.y", "angular_velocity.z",
                            "linear_acceleration.x", "linear_acceleration.y", "linear_acceleration.z")
        self.t_imu = CdrTemplate(imu, dict(stamp, **{f: 1 for f in self._imu_fields}))
        self._fsr_fields = ("wrench.force.z", "wrench.torque.x", "wrench.torque.y")
        self.t_fsr = {}
        for side, frame in (("left", "l_sole"), ("right", "r_sole")):
            w = WrenchStamped()
            w.header.frame_id = frame
            self.t_fsr[side] = CdrTemplate(w, dict(stamp, **{f: 1 for f in self._fsr_fields}))
        # named, stamped values: the 8 cells [N] in effort
        cells = JointState(name=list(contract.FSR_CELLS), effort=[0.0] * len(contract.FSR_CELLS))
        self.t_cells = CdrTemplate(cells, dict(stamp, effort=len(contract.FSR_CELLS)))
        self.t_clock = CdrTemplate(Clock(), {"clock": 0})
        odom = Odometry()
        odom.header.frame_id = "world"
        odom.child_frame_id = "torso"
        self._odom_fields = tuple(f"pose.pose.position.{a}" for a in "xyz") + tuple(
            f"pose.pose.orientation.{a}" for a in "wxyz") + tuple(
            f"twist.twist.linear.{a}" for a in "xyz") + tuple(f"twist.twist.angular.{a}" for a in "xyz")
        self.t_odom = CdrTemplate(odom, dict(stamp, **{f: 1 for f in self._odom_fields}))
        com = PointStamped()
        com.header.frame_id = "world"
        self._com_fields = ("point.x", "point.y", "point.z")
        self.t_com = CdrTemplate(com, dict(stamp, **{f: 1 for f in self._com_fields}))
        self._sensor_bytes = ()

    def _fill_sensors(self, stamp) -> None:
        """Write the current sensor frame into the templates; ``stamp`` = (sec, nanosec)."""
        f = self.core.frame
        js = self.t_js
        js.set_stamp(*stamp)
        js.set("position", f.joint_pos)
        js.set("velocity", f.joint_vel)
        js.set("effort", f.joint_effort)
        imu = self.t_imu
        imu.set_stamp(*stamp)
        imu.set_floats(self._imu_fields, f.torso_quat.tolist() + f.gyro.tolist() + f.accel.tolist())
        cells = f.fsr
        fsr_bytes = {}
        for side, msg in self.t_fsr.items():
            # what the FSRs report: the sum of the 4 cells and their centre of pressure
            c = cells[:4] if side == "left" else cells[4:]
            fz = float(c.sum())
            cx, cy = (c @ self._cell_xy[side] / fz) if fz > 0.0 else (0.0, 0.0)
            msg.set_stamp(*stamp)
            # moment about the sole origin of a vertical force at the CoP: r x F
            msg.set_floats(self._fsr_fields, (fz, float(cy * fz), float(-cx * fz)))
            fsr_bytes[side] = msg.bytes()
        self.t_cells.set_stamp(*stamp)
        self.t_cells.set("effort", f.fsr)
        self._sensor_bytes = (("/joint_states", js.bytes()), ("/sensors/imu", imu.bytes()),
                              ("/sensors/fsr/left", fsr_bytes["left"]),
                              ("/sensors/fsr/right", fsr_bytes["right"]),
                              ("/sensors/fsr/cells", self.t_cells.bytes()))

    def _publish_sensors(self, tag: str) -> None:
        for base, data in self._sensor_bytes:
            self.pub[base + tag].publish(data)
            self.published[base + tag] += 1

    def _publish(self, name: str, msg) -> None:
        self.pub[name].publish(msg)
        self.published[name] += 1

    def _publish_ground_truth(self, stamp) -> None:
        pos, quat = self.sim.torso_pose()
        v_world, w_body = self.sim.torso_twist()
        # twist in child_frame_id (torso), as nav_msgs/Odometry defines it: R^T v_world
        v_body = _quat_matrix(quat).T @ np.asarray(v_world, float)
        o = self.t_odom
        o.set_stamp(*stamp)
        o.set_floats(self._odom_fields, pos.tolist() + quat.tolist() + v_body.tolist() + w_body.tolist())
        self._publish("/ground_truth/odom", o.bytes())
        c = self.t_com
        c.set_stamp(*stamp)
        c.set_floats(self._com_fields, self.sim.com())
        self._publish("/ground_truth/com", c.bytes())

    def _publish_events(self) -> None:
        for ev in self.core.take_events():
            level = (DiagnosticStatus.ERROR if ev.kind == "sim_unstable" else DiagnosticStatus.WARN
                     if ev.kind in ("fall", "rejected_command", "tier_lost") else DiagnosticStatus.OK)
            values = [KeyValue(key="t_s", value=f"{ev.t_s:.4f}")]
            values += [KeyValue(key=k, value=v) for k, v in ev.detail.items()]
            msg = DiagnosticStatus(level=level, name=ev.kind, message=ev.detail.get("reason", ev.kind),
                                   hardware_id="nao_sim", values=values)
            self._publish("/events", msg)
            if ev.kind in ("fall", "rejected_command", "tier_lost", "tier_resumed", "sim_unstable"):
                self.get_logger().warning(f"{ev.kind} at t={ev.t_s:.3f} s: {ev.detail}")

    def publish_diagnostics(self) -> None:
        now = time.monotonic()
        wall = max(now - self._last_diag_wall, 1e-9)
        rtf = (self.core.t_s - self._last_diag_sim) / wall
        self._last_diag_wall, self._last_diag_sim = now, self.core.t_s
        values = {"sim_time_s": f"{self.core.t_s:.4f}", "mode": self.p["mode"],
                  "real_time_factor_measured": f"{rtf:.3f}",
                  "real_time_factor_target": f"{self.p['real_time_factor']:.3f}",
                  "deadline_misses": str(self.deadline_misses),
                  "lockstep_timeouts": str(self.lockstep_timeouts),
                  "lockstep_resends": str(self.lockstep_resends),
                  "fallen": str(self.core.fallen),
                  "safe_standing": str(self.core.safe_standing),
                  "rejected_total": str(sum(v for k, v in self.core.counts.items() if k.endswith("_rejected")))}
        values.update({f"commands_{k}": str(v) for k, v in sorted(self.core.counts.items())})
        values.update({f"published_{k}": str(v) for k, v in sorted(self.published.items())})
        kinds = self.core.reject_kinds          # every rejected message by reason (joint commands too)
        values.update({f"rejected_{k}": str(v) for k, v in sorted(kinds.items()) if v})
        level = DiagnosticStatus.OK if not (self.deadline_misses or self.lockstep_timeouts) else DiagnosticStatus.WARN
        st = DiagnosticStatus(level=level, name="nao_sim_bridge: physics (0.5 ms tier)",
                              message="running" if not self.paused else "paused", hardware_id="nao_sim",
                              values=[KeyValue(key=k, value=v) for k, v in values.items()])
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = _time_msg(self.core.step_index * self._dt_ns)
        self._publish("/diagnostics", arr)

    # ------------------------------------------------------------ callbacks
    def _on_joint_targets(self, msg: JointState) -> None:
        self.core.command_targets(list(msg.name), list(msg.position))

    def _on_joint_stiffness(self, msg: JointState) -> None:
        self.core.command_stiffness(list(msg.name), list(msg.effort))

    def _on_push(self, msg: WrenchStamped) -> None:
        body = msg.header.frame_id or "torso"
        f = msg.wrench.force
        try:
            self.core.push(body, [f.x, f.y, f.z])
            self.get_logger().info(f"push {body}: ({f.x:.2f}, {f.y:.2f}, {f.z:.2f}) N "
                                   f"for {self.p['push_duration_s']} s")
        except ValueError as e:
            self.core.reject("push", str(e), getattr(e, "kind", "bad_push"))

    def _on_reference_bytes(self, data: bytes) -> None:
        """/gait/reference as serialized bytes: the codec decodes the plain layout (its checks
        are those of ``references_from_msg``) or hands back the message for the ordinary path."""
        try:
            msg, refs = self._codec.references_from_cdr(data)
        except Exception as e:      # noqa: BLE001 - bytes that are no message of the type at all
            self.core.reject("reference", f"/gait/reference: undecodable ({type(e).__name__}: {e})", "undecodable")
            return
        self._on_tier_answer("/gait/reference", msg, refs)

    def _on_tier_answer(self, topic: str, msg, decoded_refs=None) -> None:
        """A tier's answer: stamped at most ``stamp_window_s`` before the current cycle and never
        after it (a tier answers samples it was sent), and for /gait/reference a valid trajectory
        whose sample times lie in the same window; only a valid answer releases a lockstep cycle.
        ``decoded_refs``: the references already decoded and checked from the bytes."""
        kind = "reference" if topic == "/gait/reference" else "lockstep_answer"
        window = float(self.limits["stamp_window_s"])
        now_ns = self.core.step_index * self._dt_ns
        try:
            ns = valid_stamp_ns(msg)
            if ns > now_ns:
                raise Rejected("stamp_out_of_window", f"stamp {ns * 1e-9:.6f} s is after the current "
                               f"cycle {now_ns * 1e-9:.6f} s")
            check_stamp_window(ns, now_ns, window)
            refs = None
            if topic == "/gait/reference":
                if self._codec is None:
                    # a controller that takes no references (hold): the layout and limits are checked,
                    # the message only answers the lockstep cycle
                    check_trajectory(msg, contract.PLAN_FRAMES, self.limits, allow_nan=True)
                else:
                    refs = decoded_refs if decoded_refs is not None else self._codec.references_from_msg(msg)
                    for r in refs:
                        check_stamp_window(int(round(r.t_s * 1e9)), ns, window, "reference sample time")
        except ValueError as e:
            self.core.reject(kind, f"{topic}: {e}", getattr(e, "kind", "invalid"))
            return
        if topic == self._wait_topic:
            self._answered_ns = max(self._answered_ns, ns)
        if refs is not None:
            self.core.queue_references(refs)

    def _srv_reset(self, req, res):
        name = self.p["reset_keyframe"] or self.p["keyframe"]
        try:
            self._reset(name)
            res.success, res.message = True, f"reset to {name!r}"
        except ValueError as e:
            res.success, res.message = False, str(e)
        return res

    def _reset(self, keyframe: str) -> None:
        """Reset physics and controller; lockstep forgets the old cycle's answers and realtime
        pacing restarts from the new t = 0, whose sample the run loop publishes (and, in
        lockstep, waits for) before the next step. The tiers follow the ``reset`` event."""
        self.core.reset(keyframe)
        self._answered_ns = -1
        self._reset_pending = True
        self._publish_events()

    def _srv_pause(self, req, res):
        self.paused = bool(req.data)
        res.success, res.message = True, "paused" if self.paused else "running"
        return res

    def _srv_step(self, req, res):
        n = self.p["step_n"]
        if not self.paused:
            res.success, res.message = False, "not paused: /sim/step works while paused"
        elif n < 1:
            res.success, res.message = False, f"step_n must be >= 1, got {n}"
        else:
            for _ in range(n):
                self.advance(wait=False)
            res.success, res.message = True, f"stepped {n} physics steps to t={self.core.t_s:.4f} s"
        return res

    # ----------------------------------------------------------------- loop
    def advance(self, wait: bool = True) -> None:
        """One physics step and everything due with it."""
        self.publish_due(self.core.step(), wait)

    def publish_due(self, due, wait: bool = True) -> None:
        """/clock, then the streams in ``due`` at the current step; in lockstep, at a 5 ms
        boundary, wait for the tier's answer before the next physics step."""
        ns = self.core.step_index * self._dt_ns
        stamp = divmod(ns, 1_000_000_000)          # (sec, nanosec) of builtin_interfaces/Time
        if self._clock_every_step or "_5ms" in due:
            self.t_clock.set_stamp(*stamp, path="clock")
            self._publish("/clock", self.t_clock.bytes())
        if not due:
            return
        self._publish_sample(due, ns, stamp)
        if "_5ms" in due:
            self._publish_ground_truth(stamp)
            self._publish_events()
            if wait and self.p["mode"] == "lockstep" and self._wait_topic:
                self._wait_for_tier(due, ns, stamp)

    def _publish_sample(self, due, ns: int, stamp) -> None:
        """The sensor streams of this step that are due (and the stabilizer's 5 ms report)."""
        publish_fast = self.p["publish_fast_streams"]
        if not publish_fast and "_5ms" not in due and "_20ms" not in due:
            return                      # nothing but /clock this step: do not fill messages
        self._fill_sensors(stamp)
        if "" in due:
            if publish_fast:
                self._publish_sensors("")
                self.t_targets.set_stamp(*stamp)
                self.t_targets.set("position", self.core.last_command.positions)
                self._publish("/controller/joint_targets", self.t_targets.bytes())
        if "_20ms" in due:
            self._publish_sensors("_20ms")
            if self._tf is not None:
                self._publish_tf(stamp)
        if "_5ms" in due:
            if self._stab_state is not None:
                self._publish("/stabilizer/state", self._stab_state(self.core.controller, ns * 1e-9))
            self._publish_sensors("_5ms")

    def _wait_for_tier(self, due, ns: int, stamp) -> None:
        """Spin until the tier answers sample ``ns``. A sample lost to a discovery race
        (a subscriber matched late) is sent again every ``lockstep_resend_s``; the tiers
        drop samples they have already answered."""
        now = time.monotonic()
        deadline = now + self.p["lockstep_timeout_s"]
        resend_at = now + self.p["lockstep_resend_s"]
        while self._answered_ns < ns:
            self.executor.spin_once(timeout_sec=0.05)
            self._served_at_step = self.core.step_index
            if not running() or self._reset_pending:
                return
            now = time.monotonic()
            if now > resend_at:
                self.lockstep_resends += 1
                self._publish_sample(due, ns, stamp)
                resend_at = now + self.p["lockstep_resend_s"]
            if time.monotonic() > deadline:
                self.lockstep_timeouts += 1
                self._consecutive_timeouts += 1
                self.get_logger().warning(
                    f"lockstep: no answer on {self._wait_topic} for t={ns*1e-9:.3f} s within "
                    f"{self.p['lockstep_timeout_s']} s; continuing with the last reference")
                if self._consecutive_timeouts >= self.p["lockstep_max_timeouts"]:
                    raise TierLost(f"lockstep: {self._consecutive_timeouts} cycles in a row without an "
                                   f"answer on {self._wait_topic}: the tier above has stopped working "
                                   f"(look at its log); stopping")
                return
        self._consecutive_timeouts = 0

    def _flush_reports(self, timeout_s: float = 1.0) -> None:
        """Before exiting: wait (bounded) until the subscribers acknowledged the last /events,
        /diagnostics and ground truth, so the final counts, the reason of a stop and the last
        samples reach them."""
        from rclpy.duration import Duration
        for name in ("/events", "/diagnostics", "/ground_truth/com", "/ground_truth/odom"):
            self.pub[name].wait_for_all_acked(Duration(seconds=timeout_s))

    def _wait_for_listeners(self) -> bool:
        """Hold the first sample until the topics in start_when_subscribed have a subscriber."""
        topics = ["/" + t.strip().lstrip("/") for t in self.p["start_when_subscribed"].split(",") if t.strip()]
        if not topics:
            return True
        deadline = time.monotonic() + self.p["lockstep_timeout_s"]
        while running():
            waiting = [t for t in topics if self.pub[t].get_subscription_count() == 0]
            if not waiting:
                return True
            if time.monotonic() > deadline:
                self.get_logger().error(f"start_when_subscribed: no subscriber on {waiting} after "
                                        f"{self.p['lockstep_timeout_s']} s")
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return False

    def _wait_for_tier_discovery(self) -> bool:
        """Lockstep start: some node must publish on the wait topic and listen to the tier's
        tick (the stabilizer's 5 ms report, or the 5 ms joint states for a hold controller)."""
        tick = self.pub["/stabilizer/state" if self._stab_state is not None else "/joint_states_5ms"]
        deadline = time.monotonic() + self.p["lockstep_timeout_s"]
        self.get_logger().info(f"lockstep: waiting for the tier on {self._wait_topic}")
        while running() and time.monotonic() < deadline:
            if self._tier_sub.get_publisher_count() > 0 and tick.get_subscription_count() > 0:
                return True
            self.executor.spin_once(timeout_sec=0.05)
        return False

    def run(self) -> int:
        ex = self.executor
        if self.p["mode"] == "lockstep" and self._wait_topic and not self._wait_for_tier_discovery():
            self.get_logger().error(f"lockstep: no tier publishes {self._wait_topic} and listens to "
                                    f"its tick after {self.p['lockstep_timeout_s']} s")
            return 3
        realtime = self.p["mode"] == "realtime"
        self._rtf_changed = False
        mid = self.core.steps["_5ms"]
        end_steps = int(round(self.p["duration_s"] / self.sim.dt)) if self.p["duration_s"] > 0 else None
        if not self._wait_for_listeners():
            return 3
        self.publish_due(tuple(self.core.steps), wait=True)      # the sample at t = 0
        wall0 = time.monotonic()
        step0 = self.core.step_index
        diag_period = self.p["diagnostics_period_s"]
        next_diag = wall0 + diag_period
        while running():
            if self.paused:
                ex.spin_once(timeout_sec=0.01)
                wall0, step0 = time.monotonic(), self.core.step_index
                continue
            if self._reset_pending:
                self._reset_pending = False
                self.publish_due(tuple(self.core.steps), wait=True)      # the new t = 0 sample
                wall0, step0 = time.monotonic(), self.core.step_index
                continue
            self.advance()
            if self.core.unstable is not None:
                self._publish_events()
                if self.p["on_sim_unstable"] == "stop":
                    self.publish_diagnostics()
                    self.get_logger().error(
                        f"MuJoCo reported {self.core.unstable} at t={self.core.t_s:.4f} s: the simulation "
                        f"is unstable; stopping (exit {EXIT_SIM_UNSTABLE}; on_sim_unstable: reset resets instead)")
                    self._flush_reports()
                    return EXIT_SIM_UNSTABLE
                self.get_logger().error(f"MuJoCo reported {self.core.unstable} at t={self.core.t_s:.4f} s; "
                                        f"resetting to {self.p['keyframe']!r}")
                self._reset(self.p["keyframe"])
                continue
            k = self.core.step_index
            if k % mid == 0:
                now = time.monotonic()
                if not realtime and self._served_at_step != k:
                    # serve commands and services; skipped where the lockstep wait of this very
                    # step has just spun (each spin_once releases the GIL: 0.1-1.5 ms on a loaded core)
                    ex.spin_once(timeout_sec=0)
                if realtime:
                    rtf = self.p["real_time_factor"]
                    if self._rtf_changed:           # set_parameters: pace from here at the new factor
                        wall0, step0, self._rtf_changed = now, k, False
                    target = wall0 + (k - step0) * self.sim.dt / rtf
                    if now >= target:
                        ex.spin_once(timeout_sec=0)     # behind: still serve commands
                    while now < target:             # use the slack to serve callbacks
                        ex.spin_once(timeout_sec=target - now)
                        now = time.monotonic()
                    if now - target > mid * self.sim.dt / rtf:
                        self.deadline_misses += 1
                if now >= next_diag:
                    self.publish_diagnostics()
                    next_diag = now + diag_period
                if end_steps is not None and k >= end_steps:
                    self.publish_diagnostics()
                    now = time.monotonic()
                    wall = now - self._wall0
                    loop_rtf = (k - step0) * self.sim.dt / max(now - wall0, 1e-9)
                    self.get_logger().info(
                        f"duration_s reached at t={self.core.t_s:.3f} s; stopping "
                        f"(wall {wall:.2f} s since start, sim/wall {self.core.t_s / wall:.2f}, "
                        f"deadline misses {self.deadline_misses}, lockstep timeouts {self.lockstep_timeouts}, "
                        f"loop sim/wall {loop_rtf:.3f} from the first sample on)")
                    self._flush_reports()
                    return 0
        return 0


def _run(node: BridgeNode) -> int:
    try:
        return node.run()
    except TierLost as e:
        node.get_logger().error(str(e))
        return 4


def main(args=None) -> int:
    # no timers in the bridge: its loop calls spin_once, cheap with the EventsExecutor
    return run_node(BridgeNode, args, body=_run, label="nao_sim_bridge", executor="events")


if __name__ == "__main__":
    sys.exit(main())
