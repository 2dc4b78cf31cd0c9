"""The measured DCM relative to the support sole, from what the NAO measures (joint encoders,
gyro, IMU roll/pitch) and its rigid-body model: the planner's push detection (seed 001 §II: the
planner starts from the predicted state; the push shows as the measured DCM leaving the plan's).

    c_rel = c - p_sole,  v_rel = c_dot - p_sole_dot,  xi_rel = c_rel + v_rel / omega   (LIP DCM, eq. 7)

computed with MuJoCo's kinematics of the NAO model (nao_sim_bridge MJCF) at the measured joint
angles and velocities, the torso orientation from the IMU (yaw 0: this planner does not turn) and
the torso angular rate from the gyro. The torso's linear velocity is unknown and cancels in the
difference c_dot - p_sole_dot (both rigidly attached to the same floating base). The support
sole is assumed flat-footed only through the IMU attitude (a foot rolling on its edge rotates the
whole chain, which the IMU sees). Why our own code: no maintained library estimates a humanoid's
CoM from encoders + IMU for a MuJoCo model; the kinematics themselves are MuJoCo's.
"""
from __future__ import annotations

import math

import numpy as np


class KinematicDcm:
    """xi_rel (x, y) [m] of the CoM relative to a sole, per call (see the module docstring)."""

    def __init__(self):
        import mujoco
        from nao_sim_bridge import contract
        from nao_sim_bridge.model import MODEL_XML
        self._mj = mujoco
        m = self.model = mujoco.MjModel.from_xml_path(str(MODEL_XML))
        self.data = mujoco.MjData(m)
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in contract.JOINT_NAMES]
        self._qadr = np.array([m.jnt_qposadr[j] for j in jid])
        self._dadr = np.array([m.jnt_dofadr[j] for j in jid])
        self._torso = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "torso")
        self._site = {+1: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "l_sole"),
                      -1: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "r_sole")}
        self._vel6 = np.zeros(6)

    def relative(self, joint_pos, joint_vel, roll: float, pitch: float, gyro, side: int):
        """(c_rel (2,), v_rel (2,)) of the CoM relative to sole ``side`` (+1 left, -1 right), world axes."""
        mj, m, d = self._mj, self.model, self.data
        cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(pitch / 2)
        d.qpos[:3] = 0.0
        d.qpos[3:7] = [cr * cp, sr * cp, cr * sp, -sr * sp]          # q = q_pitch(y) * q_roll(x), yaw 0
        d.qpos[self._qadr] = np.asarray(joint_pos, float)
        d.qvel[:] = 0.0
        d.qvel[3:6] = np.asarray(gyro, float)[:3]                     # free joint: body-frame angular rate
        d.qvel[self._dadr] = np.asarray(joint_vel, float)
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_comVel(m, d)
        mj.mj_subtreeVel(m, d)
        s = self._site[int(side)]
        mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_SITE, s, self._vel6, 0)   # [angular, linear], world
        c_rel = d.subtree_com[self._torso][:2] - d.site_xpos[s][:2]
        v_rel = d.subtree_linvel[self._torso][:2] - self._vel6[3:5]
        return c_rel.copy(), v_rel.copy()
