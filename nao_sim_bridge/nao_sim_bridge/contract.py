"""The topic contract of the NAO gait stack: the one module that owns names.

Every package imports topic names, message types, QoS, rates, joint names and
FSR cell names from here instead of repeating strings (DESIGN.md §5, §6).
This module imports no ROS library, so ROS-free cores may use it too.

Message types are written as ROS 2 type strings (``pkg/msg/Type``); the
helper :func:`msg_class` in :mod:`nao_sim_bridge.ros_util` turns them into
classes inside nodes.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Tuple

# --------------------------------------------------------------------------
# Joints: NAOqi names, in NAOqi order (NAO_FACTS.md §2). 26 names, 25 motors:
# LHipYawPitch and RHipYawPitch share one motor (LHipYawPitch has priority).
# --------------------------------------------------------------------------
HEAD_JOINTS: Tuple[str, ...] = ("HeadYaw", "HeadPitch")
LEFT_ARM_JOINTS: Tuple[str, ...] = (
    "LShoulderPitch", "LShoulderRoll", "LElbowYaw", "LElbowRoll", "LWristYaw", "LHand")
RIGHT_ARM_JOINTS: Tuple[str, ...] = (
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw", "RHand")
LEFT_LEG_JOINTS: Tuple[str, ...] = (
    "LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll")
RIGHT_LEG_JOINTS: Tuple[str, ...] = (
    "RHipYawPitch", "RHipRoll", "RHipPitch", "RKneePitch", "RAnklePitch", "RAnkleRoll")

# NAOqi body order: head, left arm, left leg, right leg, right arm.
JOINT_NAMES: Tuple[str, ...] = (
    HEAD_JOINTS + LEFT_ARM_JOINTS[:5] + LEFT_LEG_JOINTS + RIGHT_LEG_JOINTS
    + RIGHT_ARM_JOINTS[:5] + ("LHand", "RHand"))
assert len(JOINT_NAMES) == 26 and len(set(JOINT_NAMES)) == 26

#: The joint that is driven by the other's motor (DOC-CTRL: LHipYawPitch wins).
COUPLED_JOINT = ("RHipYawPitch", "LHipYawPitch")  # (follower, leader)

# --------------------------------------------------------------------------
# FSR cells (nao_lola naming), newtons. Order is the order of every array.
# --------------------------------------------------------------------------
FSR_CELLS_LEFT: Tuple[str, ...] = (
    "l_foot_front_left", "l_foot_front_right", "l_foot_back_left", "l_foot_back_right")
FSR_CELLS_RIGHT: Tuple[str, ...] = (
    "r_foot_front_left", "r_foot_front_right", "r_foot_back_left", "r_foot_back_right")
FSR_CELLS: Tuple[str, ...] = FSR_CELLS_LEFT + FSR_CELLS_RIGHT

#: The cell names joined by commas (a label for array layouts that carry the cells).
FSR_CELLS_LABEL = ",".join(FSR_CELLS)


# --------------------------------------------------------------------------
# Rates (DESIGN.md §1; Honda paper §II: 20 ms / 5 ms / 0.5 ms). Defaults only:
# nodes read the actual values from their parameters.
# --------------------------------------------------------------------------
PHYSICS_DT_S = 0.0005          # stabilizer / physics period
STATE_MANAGER_DT_S = 0.005     # state manager period
PLANNER_DT_S = 0.020           # gait planner period
DIAGNOSTICS_DT_S = 1.0

# Rate tags used as topic suffixes for the decimated sensor copies.
RATE_TAGS: Dict[str, float] = {"": PHYSICS_DT_S, "_5ms": STATE_MANAGER_DT_S,
                               "_20ms": PLANNER_DT_S}


@dataclass(frozen=True)
class Qos:
    """A QoS profile written as plain data (converted to rclpy in nodes)."""
    depth: int = 10
    reliable: bool = True
    transient_local: bool = False


SENSOR_QOS = Qos(depth=100, reliable=True)     # lockstep must not drop samples
#: The 0.5 ms streams: a reliable writer resends only what is still in its history, so under
#: CPU starvation a 100-deep history (50 ms at 2 kHz) loses samples; 2000 = 1 s of them.
#: The bridge's ``fast_streams_reliable:=false`` offers them best-effort instead (a third less bridge
#: CPU, but the recorder then lost 0.04-9.7 % of them in the realtime graph: README Speed, part Q).
FAST_SENSOR_QOS = Qos(depth=2000, reliable=True)
COMMAND_QOS = Qos(depth=10, reliable=True)
LATCHED_QOS = Qos(depth=1, reliable=True, transient_local=True)


@dataclass(frozen=True)
class Topic:
    name: str
    type: str           # ROS 2 type string, pkg/msg/Type
    qos: Qos = COMMAND_QOS
    period_s: float = 0.0   # nominal period; 0 = on demand
    doc: str = ""
    global_name: bool = False   # True: the same for every robot (/clock, /diagnostics)

    @property
    def node_name(self) -> str:
        """The name nodes create: relative (``joint_states``), so a node namespace
        (``-r __ns:=/nao``) moves the whole robot; in the root namespace it resolves to
        :attr:`name`. Global topics keep their absolute name, as ROS tools expect them."""
        return self.name if self.global_name else self.name.lstrip("/")


def _sensor(name: str, type_: str, doc: str) -> Dict[str, Topic]:
    """One sensor stream at the three rates of the paper."""
    return {name + tag: Topic(name + tag, type_, FAST_SENSOR_QOS if period == PHYSICS_DT_S else SENSOR_QOS,
                              period, doc + f" ({period*1e3:g} ms)")
            for tag, period in RATE_TAGS.items()}


# Every topic of the graph. Keys are the topic names.
TOPICS: Dict[str, Topic] = {}
TOPICS.update({"/clock": Topic("/clock", "rosgraph_msgs/msg/Clock", FAST_SENSOR_QOS, PHYSICS_DT_S,
                               "sim time, every physics step", global_name=True)})
TOPICS.update(_sensor("/joint_states", "sensor_msgs/msg/JointState",
                      "joint position [rad], velocity [rad/s], effort [N m]"))
TOPICS.update(_sensor("/sensors/imu", "sensor_msgs/msg/Imu",
                      "torso gyro [rad/s] + accelerometer [m/s^2], orientation from fusion"))
TOPICS.update(_sensor("/sensors/fsr/left", "geometry_msgs/msg/WrenchStamped",
                      "left foot: force.z = sum of cells [N], torque = CoP moment in sole frame"))
TOPICS.update(_sensor("/sensors/fsr/right", "geometry_msgs/msg/WrenchStamped",
                      "right foot: force.z = sum of cells [N], torque = CoP moment in sole frame"))
TOPICS.update(_sensor("/sensors/fsr/cells", "sensor_msgs/msg/JointState",
                      "the 8 FSR cells as named, stamped values: name = FSR_CELLS, effort [N]"))

TOPICS.update({t.name: t for t in (
    Topic("/cmd_vel", "geometry_msgs/msg/Twist", COMMAND_QOS, 0.0,
          "walk command: linear.x forward [m/s], linear.y sideward [m/s], angular.z turn [rad/s]"),
    Topic("/joint_targets", "sensor_msgs/msg/JointState", COMMAND_QOS, 0.0,
          "external joint position targets [rad] (names + positions)"),
    Topic("/joint_stiffness", "sensor_msgs/msg/JointState", COMMAND_QOS, 0.0,
          "external joint stiffness 0..1 in the effort field (names + effort)"),
    Topic("/controller/joint_targets", "sensor_msgs/msg/JointState", FAST_SENSOR_QOS, PHYSICS_DT_S,
          "joint targets the in-process 0.5 ms controller sends to the servos"),
    Topic("/ground_truth/odom", "nav_msgs/msg/Odometry", SENSOR_QOS, STATE_MANAGER_DT_S,
          "torso pose/twist in the world (evaluation only)"),
    Topic("/ground_truth/com", "geometry_msgs/msg/PointStamped", SENSOR_QOS, STATE_MANAGER_DT_S,
          "whole-body CoM in the world (evaluation only)"),
    Topic("/push", "geometry_msgs/msg/WrenchStamped", COMMAND_QOS, 0.0,
          "push request: force [N] at body header.frame_id; duration from bridge parameter"),
    Topic("/events", "diagnostic_msgs/msg/DiagnosticStatus", LATCHED_QOS, 0.0,
          "discrete events: push applied, fall, reset, rejected command"),
    Topic("/gait/plan", "trajectory_msgs/msg/MultiDOFJointTrajectory", SENSOR_QOS, PLANNER_DT_S,
          "20 ms planner output: frames com, zmp, dcm, l_sole, r_sole"),
    Topic("/gait/reference", "trajectory_msgs/msg/MultiDOFJointTrajectory", SENSOR_QOS,
          STATE_MANAGER_DT_S, "5 ms state-manager output interpolated for the stabilizer"),
    Topic("/gait/joint_plan", "trajectory_msgs/msg/JointTrajectory", SENSOR_QOS, PLANNER_DT_S,
          "joint-space plan (DMP playback; reserved: no publisher yet)"),
    Topic("/gait/predicted_state", "trajectory_msgs/msg/MultiDOFJointTrajectory", SENSOR_QOS,
          PLANNER_DT_S, "state manager's prediction of the state at the planner's next start"),
    Topic("/stabilizer/state", "trajectory_msgs/msg/MultiDOFJointTrajectory", SENSOR_QOS,
          STATE_MANAGER_DT_S, "0.5 ms tier's desired-model correction (frame com_correction: "
          "translation dc, velocity dcv, acceleration = virtual acceleration) at each 5 ms boundary"),
    Topic("/locomotion_mode", "std_msgs/msg/String", LATCHED_QOS, PLANNER_DT_S,
          "selected mode: walk, run or hop (mode_planner_node)"),
    Topic("/planner/mode", "diagnostic_msgs/msg/DiagnosticStatus", SENSOR_QOS, PLANNER_DT_S,
          "mode planner ranking every cycle: message = selected mode; keys <mode>.stability, "
          "<mode>.energy, <mode>.total (seed 001 eqs. 19, 22, 23), t_s"),
    Topic("/robot_description", "std_msgs/msg/String", LATCHED_QOS, 0.0,
          "the URDF (nao_sim_bridge/model/nao_v6.urdf), once, latched (as robot_state_publisher)"),
    Topic("/tf", "tf2_msgs/msg/TFMessage", SENSOR_QOS, PLANNER_DT_S,
          "world -> base_link -> ... -> l_sole/r_sole: live where tf2_msgs is installed (bridge), "
          "else written into bags by the recorder (bag/tf.py)", global_name=True),
    Topic("/gait/markers", "visualization_msgs/msg/MarkerArray", SENSOR_QOS, PLANNER_DT_S,
          "the plan for RViz / Foxglove: footsteps, ZMP reference, CoM and DCM paths (frame world)"),
    Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", COMMAND_QOS, DIAGNOSTICS_DT_S,
          "deadline misses per tier, real-time factor, rejected commands", global_name=True),
)})

#: Frames carried in the plan / reference trajectories (MultiDOFJointTrajectory
#: joint_names), in this order (see nao_gait_nodes/nodes/trajectory_codec.py).
#: ``phase`` is not a place: it carries the scalars of each sample exactly
#: (support phase, sole yaws, torso pitch, sample time) so that a plan sent over
#: a topic is bit-identical to the one a batch run uses.
PLAN_FRAMES: Tuple[str, ...] = ("com", "zmp", "zmp_ref", "dcm", "l_sole", "r_sole", "phase")

#: Body names in the MJCF model that a push may target.
PUSHABLE_BODIES: Tuple[str, ...] = ("torso", "head", "l_thigh", "r_thigh")


#: The bridge's services, relative like the topics (``-r __ns:=/nao`` gives /nao/sim/reset).
SERVICES: Dict[str, str] = {"sim/reset": "std_srvs/srv/Trigger", "sim/pause": "std_srvs/srv/SetBool",
                            "sim/step": "std_srvs/srv/Trigger"}


def topic(name: str) -> Topic:
    """The contract entry for ``name`` (``/joint_states`` or relative ``joint_states``);
    raises KeyError with the known names."""
    try:
        return TOPICS["/" + name.lstrip("/")]
    except KeyError:
        raise KeyError(f"unknown topic {name!r}; the contract knows: {sorted(TOPICS)}") from None
