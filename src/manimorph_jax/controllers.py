"""robosuite's OSC_POSE, JOINT_VELOCITY and gripper controllers as pure JAX.

Everything here follows robosuite 1.5.2 line by line (the oracle, see tools/oracle_controllers.py
and tests/test_controllers.py):

- OSC_POSE (controllers/parts/arm/osc.py, utils/control_utils.py): delta inputs clipped to [-1, 1]
  and scaled to +-(0.05, 0.05, 0.05, 0.5, 0.5, 0.5); goal set once per control step in the base
  frame from the *achieved* pose; kp 150, kd = 2 sqrt(kp) (damping ratio 1); torques
  tau = J^T [Lambda_p F; Lambda_o M] + qfrc_bias + N^T M (10 (q0 - q) - 2 sqrt(10) qdot)
  with Lambda_* = (J_* M^-1 J_*^T)^-1, N = I - M^-1 J^T Lambda J (uncoupled pos/ori).
- JOINT_VELOCITY (controllers/parts/generic/joint_vel.py): goal = clip(a, -1, 1) * 0.5 (then
  velocity limits +-1); PID with kp = 3 (hi - lo) of the torque range, ki = 0.005 kp,
  kd = 0.001 kp, derivative = mean of the last <= 5 error differences, integral frozen while the
  torques saturate, plus qfrc_bias; clipped to the torque range.
- GRIP (controllers/parts/gripper/simple_grip.py + models/grippers/*.py format_action): a per
  gripper ramp `current_action` moved by speed * sign(a) once per control step, clipped to [-1, 1],
  mapped affinely onto each finger servo's ctrlrange.

As in robosuite, M and J are the arm-joint blocks of the full mass matrix / site Jacobian of the
simulated model (mj_fullM, mj_jacSite), qfrc_bias is MuJoCo's, and the torques are recomputed at
every physics substep from the current state (robosuite's lite_physics step1/step2 loop) and
clipped to the actuators' ctrlrange.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import flax.struct
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from manimorph_jax import mjx_solver
from manimorph_jax import warp_physics

OSC_OUTPUT_MAX = (0.05, 0.05, 0.05, 0.5, 0.5, 0.5)
OSC_KP = 150.0
OSC_DAMPING_RATIO = 1.0
NULLSPACE_KP = 10.0
JV_KP = 3.0
JV_OUTPUT_MAX = 0.5
JV_VELOCITY_LIMIT = 1.0
JV_DERR_LEN = 5

# robosuite's default gripper per robot and each gripper's format_action: the direction in which
# one +1 action moves each finger's ramp value, the ramp speed per control step, and init qpos.
ROBOT_GRIPPERS = {
    "Jaco": "JacoThreeFingerGripper",
    "IIWA": "Robotiq140Gripper",
    "Kinova3": "Robotiq85Gripper",
    "Sawyer": "RethinkGripper",
}
GRIPPERS = {
    # name: (per-actuator direction, speed, gripper init qpos)
    "JacoThreeFingerGripper": ((-1.0, -1.0, -1.0), 0.01, (0.5, 0.0, 0.5, 0.0, 0.5, 0.0)),
    "Robotiq140Gripper": ((1.0, -1.0), 0.2, (0.012, 0.065, 0.065, -0.012, 0.065, 0.065)),
    "Robotiq85Gripper": ((1.0, 1.0), 0.2, (-0.026, -0.267, -0.200, -0.026, -0.267, -0.200)),
    "RethinkGripper": ((1.0, -1.0), 0.2, (0.020833, -0.020833)),
    "WipingGripper": ((), 0.0, ()),
}
ROBOT_INIT_QPOS = {
    "Jaco": (3.192, 3.680, 0.000, 1.170, 0.050, 3.760, 3.142),
    "IIWA": (0.000, 0.650, 0.000, -1.890, 0.000, 0.600, 0.000),
    "Kinova3": (0.000, 0.650, 0.000, 1.890, 0.000, 0.600, -1.571),
    "Sawyer": (0.000, -1.180, 0.000, 2.180, 0.000, 0.570, -1.570),
}
INIT_NOISE = 0.02
"""robosuite's "default" initialization_noise: gaussian, magnitude 0.02 rad (Lift, Door, Wipe)."""

EEF_SITE = "gripper0_right_grip_site"
BASE_SITE = "robot0_right_center"
CONTROLS = ("osc", "jnt")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class ArmSpec:
    """Static indices of one fixed-base arm (+ gripper) in a compiled MuJoCo model.

    Attributes:
      arm_qpos: [7] qpos addresses of the arm joints (robosuite's `qpos_index`).
      arm_dof: [7] dof addresses of the arm joints (`qvel_index`).
      arm_act: [7] arm torque actuators, in arm-joint order.
      grip_qpos: [G] qpos addresses of the gripper joints.
      grip_dof: [G] dof addresses of the gripper joints.
      grip_act: [A_g] gripper servo actuators (robosuite's gripper.actuators order).
      grip_dir: [A_g] format_action direction per gripper actuator.
      grip_speed: ramp speed per control step.
      eef_site: grip-site id (the OSC reference, `ref_name`).
      base_site: `robot0_right_center` site id (the OSC origin frame; on IIWA it sits on link 1
        and turns with joint 1, so its velocity enters the OSC damping term as in robosuite).
      base_dof: [k] the arm dofs that move the origin site (often none).
      init_qpos: [7] robosuite's initial arm pose (before the reset noise).
      grip_init_qpos: [G] robosuite's gripper init_qpos.
      gripper_type: robosuite gripper class name.
    """

    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_act: np.ndarray
    grip_qpos: np.ndarray
    grip_dof: np.ndarray
    grip_act: np.ndarray
    grip_dir: np.ndarray
    grip_speed: float
    eef_site: int
    base_site: int
    base_dof: np.ndarray
    init_qpos: np.ndarray
    grip_init_qpos: np.ndarray
    gripper_type: str

    @property
    def n_arm(self) -> int:
        return int(self.arm_dof.shape[0])

    @property
    def n_grip_act(self) -> int:
        return int(self.grip_act.shape[0])

    @classmethod
    def from_scene(cls, scene: Any) -> "ArmSpec":
        """From a scenes.Scene: joints, actuators, gripper action and init pose from its spec.

        The controller origin site (robot0_right_center) is not in the SceneSpec; it is looked
        up by name.
        """
        sp = scene.spec
        m = scene.mj_model
        base = cls.from_mj_model(m, sp.robot, gripper_type=sp.gripper_name or None,
                                 init_qpos=sp.init_arm_qpos)
        if not np.array_equal(base.arm_qpos, sp.arm_qpos_adr) or not np.array_equal(
                base.arm_act, sp.arm_actuator_ids):
            raise ValueError(f"{sp.name}: arm joints/actuators found by name differ from the SceneSpec")
        grip_act = np.asarray(sp.gripper_actuator_ids, np.int32)
        return dataclasses.replace(
            base,
            grip_qpos=np.asarray(sp.gripper_qpos_adr, np.int32),
            grip_dof=np.asarray(sp.gripper_dof_adr, np.int32),
            grip_act=grip_act,
            grip_dir=np.asarray(sp.gripper_close_direction, np.float64).reshape(grip_act.shape[0]),
            grip_speed=float(sp.gripper_speed) if grip_act.shape[0] else 0.0,
            eef_site=int(sp.eef_site_id),
            grip_init_qpos=np.asarray(sp.gripper_init_qpos, np.float64),
            gripper_type=sp.gripper_name or "WipingGripper",
        )

    @classmethod
    def from_mj_model(
        cls,
        mj_model: mujoco.MjModel,
        robot: str,
        gripper_type: str | None = None,
        init_qpos: Any = None,
    ) -> "ArmSpec":
        """Derives the spec by robosuite's naming convention (robot0_* arm, gripper0_right_* hand).

        Arm joints: the hinge joints on the path from the robot base to the grip site, in tree
        order. Arm actuators: the actuators whose transmission is one of those joints. Gripper
        joints: every joint under the hand body; gripper actuators: actuators named gripper0_*.

        Args:
          mj_model: the compiled scene.
          robot: robosuite robot name (one of ROBOT_GRIPPERS) or a test robot with explicit
            gripper_type and init_qpos.
          gripper_type: robosuite gripper class; defaults to the robot's default gripper, or
            "WipingGripper" when the scene has no gripper actuator.
          init_qpos: [7] initial arm pose; defaults to robosuite's for the robot.
        """
        m = mj_model

        def _id(kind, name):
            i = mujoco.mj_name2id(m, kind, name)
            if i < 0:
                raise ValueError(f"scene has no {kind.name.lower()[5:]} named {name!r}")
            return i

        eef_site = _id(mujoco.mjtObj.mjOBJ_SITE, EEF_SITE)
        base_site = _id(mujoco.mjtObj.mjOBJ_SITE, BASE_SITE)
        chain = []
        b = int(m.site_bodyid[eef_site])
        while b != 0:
            chain.append(b)
            b = int(m.body_parentid[b])
        chain = chain[::-1]
        arm_j = [j for b in chain for j in range(m.njnt) if m.jnt_bodyid[j] == b
                 and m.joint(j).name.startswith("robot0_")]
        if not arm_j:
            raise ValueError("scene has no robot0_* joints on the path to the grip site")
        hand = [b for b in chain if m.body(b).name == "robot0_right_hand"]
        hand_body = hand[0] if hand else chain[-1]
        sub = subtree_bodies(m, hand_body)
        grip_j = [j for j in range(m.njnt) if int(m.jnt_bodyid[j]) in sub]
        arm_act, grip_act = [], []
        for j in arm_j:
            a = [i for i in range(m.nu) if m.actuator_trntype[i] == mujoco.mjtTrn.mjTRN_JOINT
                 and m.actuator_trnid[i, 0] == j]
            if len(a) != 1:
                raise ValueError(f"arm joint {m.joint(j).name!r} has {len(a)} actuators, need 1")
            arm_act.append(a[0])
        grip_act = [i for i in range(m.nu) if m.actuator(i).name.startswith("gripper0_")]
        base_anc = set()
        b = int(m.site_bodyid[base_site])
        while b != 0:
            base_anc.add(b)
            b = int(m.body_parentid[b])
        base_j = [j for j in arm_j if int(m.jnt_bodyid[j]) in base_anc]
        if (gripper_type is None or init_qpos is None) and robot not in ROBOT_INIT_QPOS:
            raise ValueError(f"unknown robot {robot!r}; valid: {', '.join(ROBOT_INIT_QPOS)}")
        if gripper_type is None:
            gripper_type = ROBOT_GRIPPERS[robot] if grip_act else "WipingGripper"
        if gripper_type not in GRIPPERS:
            raise ValueError(f"unknown gripper {gripper_type!r}; valid: {', '.join(GRIPPERS)}")
        direction, speed, ginit = GRIPPERS[gripper_type]
        if len(direction) != len(grip_act):
            raise ValueError(
                f"{gripper_type} drives {len(direction)} actuators but the scene has "
                f"{len(grip_act)} gripper0_* actuators")
        if init_qpos is None:
            init_qpos = ROBOT_INIT_QPOS[robot]
        init_qpos = np.asarray(init_qpos, np.float64)
        if init_qpos.shape != (len(arm_j),):
            raise ValueError(f"init_qpos has shape {init_qpos.shape}, the arm has {len(arm_j)} joints")
        ginit = np.asarray(ginit, np.float64)
        if ginit.shape[0] != len(grip_j):
            ginit = np.zeros(len(grip_j))  # a test gripper: start at qpos 0
        return cls(
            arm_qpos=np.array([m.jnt_qposadr[j] for j in arm_j], np.int32),
            arm_dof=np.array([m.jnt_dofadr[j] for j in arm_j], np.int32),
            arm_act=np.array(arm_act, np.int32),
            grip_qpos=np.array([m.jnt_qposadr[j] for j in grip_j], np.int32),
            grip_dof=np.array([m.jnt_dofadr[j] for j in grip_j], np.int32),
            grip_act=np.array(grip_act, np.int32),
            grip_dir=np.asarray(direction, np.float64),
            grip_speed=float(speed),
            eef_site=int(eef_site),
            base_site=int(base_site),
            base_dof=np.array([m.jnt_dofadr[j] for j in base_j], np.int32),
            init_qpos=init_qpos,
            grip_init_qpos=ginit,
            gripper_type=gripper_type,
        )


def subtree_bodies(m: mujoco.MjModel, root: int) -> set[int]:
    """Body ids of `root` and all its descendants."""
    out = {root}
    for b in range(root + 1, m.nbody):
        if int(m.body_parentid[b]) in out:
            out.add(b)
    return out


@flax.struct.dataclass
class ArmState:
    """Quantities robosuite's controllers read from the sim at one substep (Controller.update).

    Attributes:
      q: [7] arm joint positions.  qd: [7] arm joint velocities.
      eef_pos: [3] grip-site position.  eef_mat: [3, 3] grip-site orientation (world).
      eef_vel: [6] grip-site linear and angular velocity (J qdot).
      base_pos: [3], base_mat: [3, 3] the controller origin frame (robot0_right_center).
      base_vel: [6] its linear and angular velocity.
      jac: [6, 7] grip-site Jacobian, arm columns (pos rows first).
      mass: [7, 7] arm block of the joint-space inertia matrix.
      bias: [7] qfrc_bias of the arm dofs (gravity + Coriolis compensation).
    """

    q: jax.Array
    qd: jax.Array
    eef_pos: jax.Array
    eef_mat: jax.Array
    eef_vel: jax.Array
    base_pos: jax.Array
    base_mat: jax.Array
    base_vel: jax.Array
    jac: jax.Array
    mass: jax.Array
    bias: jax.Array


@flax.struct.dataclass
class ControllerState:
    """Per-world controller memory (robosuite's controller and gripper attributes).

    Attributes:
      q0: [7] nullspace target (robosuite's initial_joint, the reset pose).
      goal_pos: [3] OSC goal position in the base frame.
      goal_ori: [3, 3] OSC goal orientation in the base frame.
      goal_vel: [7] JOINT_VELOCITY goal.
      last_err: [7], summed_err: [7] PID memory.
      derr_buf: [5, 7] last error differences (zeros where not filled yet).
      derr_count: [] int32 number of differences pushed (capped at 5).
      saturated: [] bool, last torques were clipped (freezes the integral).
      grip: [A_g] gripper ramp `current_action`.
    """

    q0: jax.Array
    goal_pos: jax.Array
    goal_ori: jax.Array
    goal_vel: jax.Array
    last_err: jax.Array
    summed_err: jax.Array
    derr_buf: jax.Array
    derr_count: jax.Array
    saturated: jax.Array
    grip: jax.Array


def init_controller_state(spec: ArmSpec, q0: jax.Array) -> ControllerState:
    """Fresh controller memory after a reset (robosuite rebuilds its controllers on reset).

    Args:
      spec: the arm.
      q0: [7] the reset arm pose (OSC nullspace target).
    """
    n = spec.n_arm
    dt = q0.dtype
    z = jnp.zeros((n,), dt)
    return ControllerState(
        q0=q0,
        goal_pos=jnp.zeros((3,), dt),
        goal_ori=jnp.eye(3, dtype=dt),
        goal_vel=z,
        last_err=z,
        summed_err=z,
        derr_buf=jnp.zeros((JV_DERR_LEN, n), dt),
        derr_count=jnp.zeros((), jnp.int32),
        saturated=jnp.zeros((), bool),
        grip=jnp.zeros((spec.n_grip_act,), dt),
    )


def site_jac(m: mjx.Model, d: mjx.Data, site: int, dofs: np.ndarray) -> jax.Array:
    """[6, len(dofs)] Jacobian (linear rows first) of a site w.r.t. dofs that are its ancestors."""
    root = m.body_rootid[m.site_bodyid[site]]
    cdof = d.cdof[dofs]  # [k, 6] (rot, lin)
    offset = d.site_xpos[site] - d.subtree_com[root]
    jacp = cdof[:, 3:] + jnp.cross(cdof[:, :3], offset)
    return jnp.concatenate([jacp.T, cdof[:, :3].T], axis=0)


def arm_state(m: mjx.Model, d: mjx.Data, spec: ArmSpec) -> ArmState:
    """Reads the controller inputs from `d` (position and velocity stages must be current).

    Args:
      m: mjx model.  d: mjx data after fwd_position/fwd_velocity (or mjx.forward).
      spec: the arm.
    Returns:
      ArmState for this world.
    """
    dof = spec.arm_dof
    eef_pos = d.site_xpos[spec.eef_site]
    eef_mat = d.site_xmat[spec.eef_site].reshape(3, 3)
    # mj_jacSite restricted to the arm dofs: every arm joint is an ancestor of the grip site.
    jac = site_jac(m, d, spec.eef_site, dof)
    qd = d.qvel[dof]
    full = warp_physics.full_m(m, d) if warp_physics.is_warp(d) else mjx.full_m(m, d)
    mass = full[dof[:, None], dof[None, :]]
    base_pos = d.site_xpos[spec.base_site]
    if spec.base_dof.shape[0]:
        base_vel = site_jac(m, d, spec.base_site, spec.base_dof) @ d.qvel[spec.base_dof]
    else:
        base_vel = jnp.zeros((6,), qd.dtype)
    return ArmState(
        q=d.qpos[spec.arm_qpos],
        qd=qd,
        eef_pos=eef_pos,
        eef_mat=eef_mat,
        eef_vel=jac @ qd,
        base_pos=base_pos,
        base_mat=d.site_xmat[spec.base_site].reshape(3, 3),
        base_vel=base_vel,
        jac=jac,
        mass=mass,
        bias=d.qfrc_bias[dof],
    )


def smooth_stages(m: mjx.Model, d: mjx.Data) -> mjx.Data:
    """The position/velocity stages the controllers read, without collision or constraints.

    Kinematics, CoM frames, tendons, composite inertia (qM) and RNE (qfrc_bias): enough for
    `arm_state` on a state set by hand (tests, resets) at a fraction of mjx.forward's cost.
    """
    d = mjx.kinematics(m, d)
    d = mjx.com_pos(m, d)
    d = mjx.tendon(m, d)
    d = mjx.crb(m, d)
    d = mjx.tendon_armature(m, d)
    d = mjx.com_vel(m, d)
    d = mjx.rne(m, d)
    return d


def _axisangle_to_mat(v: jax.Array) -> jax.Array:
    """robosuite's quat2mat(axisangle2quat(v)), including quat2mat's float32 arithmetic."""
    angle = jnp.linalg.norm(v)
    small = angle < 1e-9  # math.isclose(angle, 0.0) -> identity
    safe = jnp.where(small, 1.0, angle)
    axis = v / safe
    w = jnp.where(small, 1.0, jnp.cos(angle / 2.0))
    xyz = jnp.where(small, 0.0, axis * jnp.sin(angle / 2.0))
    q = jnp.concatenate([w[None], xyz]).astype(jnp.float32)  # (w, x, y, z)
    n = jnp.dot(q, q)
    q = q * jnp.sqrt(2.0 / n)
    q2 = jnp.outer(q, q)
    r = jnp.array([
        [1.0 - q2[2, 2] - q2[3, 3], q2[1, 2] - q2[3, 0], q2[1, 3] + q2[2, 0]],
        [q2[1, 2] + q2[3, 0], 1.0 - q2[1, 1] - q2[3, 3], q2[2, 3] - q2[1, 0]],
        [q2[1, 3] - q2[2, 0], q2[2, 3] + q2[1, 0], 1.0 - q2[1, 1] - q2[2, 2]],
    ], dtype=jnp.float32)
    return r.astype(v.dtype)


def scale_action(a: jax.Array, out_max: Any) -> jax.Array:
    """robosuite's Controller.scale_action for symmetric ranges: clip to [-1, 1], scale."""
    return jnp.clip(a, -1.0, 1.0) * jnp.asarray(out_max, a.dtype)


def osc_set_goal(s: ArmState, cs: ControllerState, delta: jax.Array) -> ControllerState:
    """OSC_POSE set_goal (delta input, base frame, goal_update_mode "achieved").

    Args:
      s: current arm state.  cs: controller memory.
      delta: [6] raw action (dx, dy, dz, dax, day, daz), clipped to [-1, 1] here.
    """
    scaled = scale_action(delta, OSC_OUTPUT_MAX)
    r_base = s.base_mat
    pos_in_base = r_base.T @ (s.eef_pos - s.base_pos)
    ori_in_base = r_base.T @ s.eef_mat
    goal_pos = pos_in_base + scaled[:3]
    goal_ori = _axisangle_to_mat(scaled[3:]) @ ori_in_base
    return cs.replace(goal_pos=goal_pos, goal_ori=goal_ori)


def orientation_error(desired: jax.Array, current: jax.Array) -> jax.Array:
    """robosuite control_utils.orientation_error: 0.5 sum_i current[:, i] x desired[:, i]."""
    return 0.5 * jnp.sum(jnp.cross(current.T, desired.T), axis=0)


def _spd_solve(a: jax.Array, b: jax.Array) -> jax.Array:
    """a^-1 b for a symmetric positive definite a (Cholesky): robosuite's inv / pinv products.

    robosuite forms M^-1 and pinv(J M^-1 J^T) (rcond 1e-15: the inverse of this SPD matrix)
    and multiplies; solving with Cholesky factors is the same in exact arithmetic and loses
    less in float32 (the trainer's dtype), where the explicit inverses cost up to 8e-5 relative
    torque error on well-conditioned states.
    """
    return jax.scipy.linalg.cho_solve(jax.scipy.linalg.cho_factor(a), b)


def osc_torque(s: ArmState, cs: ControllerState) -> jax.Array:
    """OSC_POSE run_controller: unclipped arm torques [7] for the current goal.

    tau = J^T [L_pos F; L_ori T] + bias + N^T M (kp_n (q0 - q) - kv_n qd), with L_x the inverse
    of J_x M^-1 J_x^T and N = I - M^-1 J^T L_full J (robosuite's opspace_matrices and
    nullspace_torques), evaluated by linear solves instead of explicit inverses.
    """
    kp = OSC_KP
    kd = 2.0 * np.sqrt(kp) * OSC_DAMPING_RATIO
    desired_pos = s.base_pos + s.base_mat @ cs.goal_pos
    desired_ori = s.base_mat @ cs.goal_ori
    pos_err = desired_pos - s.eef_pos
    ori_err = orientation_error(desired_ori, s.eef_mat)
    force = kp * pos_err - kd * (s.eef_vel[:3] - s.base_vel[:3])
    torque = kp * ori_err - kd * (s.eef_vel[3:] - s.base_vel[3:])
    j = s.jac
    minv_jt = _spd_solve(s.mass, j.T)  # M^-1 J^T [7, 6]
    a_full = j @ minv_jt  # J M^-1 J^T
    wrench = jnp.concatenate([_spd_solve(a_full[:3, :3], force), _spd_solve(a_full[3:, 3:], torque)])
    tau = j.T @ wrench + s.bias
    kv = 2.0 * np.sqrt(NULLSPACE_KP)
    pose_torque = s.mass @ (NULLSPACE_KP * (cs.q0 - s.q) - kv * s.qd)
    # N^T p = p - J^T L_full (M^-1 J^T)^T p
    return tau + pose_torque - j.T @ _spd_solve(a_full, minv_jt.T @ pose_torque)


def jv_set_goal(cs: ControllerState, action: jax.Array) -> ControllerState:
    """JOINT_VELOCITY set_goal: goal = clip(scale(a), velocity limits). action: [7]."""
    goal = jnp.clip(scale_action(action, JV_OUTPUT_MAX), -JV_VELOCITY_LIMIT, JV_VELOCITY_LIMIT)
    return cs.replace(goal_vel=goal)


def jv_torque(
    s: ArmState, cs: ControllerState, lo: jax.Array, hi: jax.Array
) -> tuple[jax.Array, jax.Array, ControllerState]:
    """JOINT_VELOCITY run_controller.

    Args:
      s: arm state.  cs: controller memory (goal_vel set).
      lo, hi: [7] arm actuator ctrlrange (robosuite's actuator_limits; kp scales with them).
    Returns:
      (clipped torques [7], raw torques [7], new controller memory).
    """
    kp = JV_KP * (hi - lo)
    ki = 0.005 * kp
    kd = 0.001 * kp
    err = cs.goal_vel - s.qd
    derr = err - cs.last_err
    buf = jnp.concatenate([cs.derr_buf[1:], derr[None]], axis=0)
    count = jnp.minimum(cs.derr_count + 1, JV_DERR_LEN)
    derr_avg = jnp.sum(buf, axis=0) / count.astype(err.dtype)
    summed = jnp.where(cs.saturated, cs.summed_err, cs.summed_err + err)
    raw = kp * err + ki * summed + kd * derr_avg + s.bias
    tau = jnp.clip(raw, lo, hi)
    saturated = jnp.sum(jnp.abs(tau - raw)) != 0
    cs = cs.replace(last_err=err, derr_buf=buf, derr_count=count, summed_err=summed, saturated=saturated)
    return tau, raw, cs


def gripper_set_goal(spec: ArmSpec, cs: ControllerState, a: jax.Array) -> ControllerState:
    """gripper.format_action: ramp += dir * speed * sign(a), clipped to [-1, 1]. a: [] raw action."""
    if spec.n_grip_act == 0:
        return cs
    step = jnp.asarray(spec.grip_dir, cs.grip.dtype) * spec.grip_speed * jnp.sign(a)
    return cs.replace(grip=jnp.clip(cs.grip + step, -1.0, 1.0))


def gripper_ctrl(cs: ControllerState, lo: jax.Array, hi: jax.Array) -> jax.Array:
    """SimpleGripController.run_controller: ramp in [-1, 1] onto each servo's ctrlrange. [A_g]."""
    g = jnp.clip(cs.grip, -1.0, 1.0)
    return 0.5 * (hi + lo) + 0.5 * (hi - lo) * g


def set_goal(
    control: str, spec: ArmSpec, s: ArmState, cs: ControllerState, arm_action: jax.Array,
    grip_action: jax.Array,
) -> ControllerState:
    """The policy-step part of robosuite's robot.control (composite set_goal).

    Args:
      control: "osc" or "jnt".
      arm_action: [6] (osc) or [7] (jnt) raw arm action.
      grip_action: [] raw gripper action (ignored without a gripper).
    """
    if control == "osc":
        cs = osc_set_goal(s, cs, arm_action)
    elif control == "jnt":
        cs = jv_set_goal(cs, arm_action)
    else:
        raise ValueError(f"unknown control {control!r}; valid: {', '.join(CONTROLS)}")
    return gripper_set_goal(spec, cs, grip_action)


def compute_ctrl(
    control: str, m: mjx.Model, spec: ArmSpec, s: ArmState, cs: ControllerState, ctrl: jax.Array
) -> tuple[jax.Array, ControllerState]:
    """One substep of robosuite's robot.control after the goal: torques + gripper, clipped.

    Args:
      control: "osc" or "jnt".
      m: mjx model (ctrlrange).  spec: the arm.  s: arm state.  cs: controller memory.
      ctrl: [nu] current ctrl vector (other actuators keep their values).
    Returns:
      (new ctrl [nu], new controller memory).
    """
    rng = m.actuator_ctrlrange
    lo, hi = rng[spec.arm_act, 0], rng[spec.arm_act, 1]
    if control == "osc":
        tau = jnp.clip(osc_torque(s, cs), lo, hi)
    elif control == "jnt":
        tau, _, cs = jv_torque(s, cs, lo, hi)
    else:
        raise ValueError(f"unknown control {control!r}; valid: {', '.join(CONTROLS)}")
    ctrl = ctrl.at[spec.arm_act].set(tau.astype(ctrl.dtype))
    if spec.n_grip_act:
        glo, ghi = rng[spec.grip_act, 0], rng[spec.grip_act, 1]
        g = jnp.clip(gripper_ctrl(cs, glo, ghi), glo, ghi)
        ctrl = ctrl.at[spec.grip_act].set(g.astype(ctrl.dtype))
    return ctrl, cs


def physics_substep(
    control: str,
    m: mjx.Model,
    spec: ArmSpec,
    d: mjx.Data,
    cs: ControllerState,
    arm_action: jax.Array,
    grip_action: jax.Array,
    first: jax.Array,
    barriers: bool = False,
    ls_loop: str = "scan",
    newton_loop: str = "while",
) -> tuple[mjx.Data, ControllerState]:
    """One 2 ms physics substep with the controller in the loop (robosuite's step1/control/step2).

    The same stages as mjx.step (forward + Euler), with the ctrl computed between the velocity
    stage and the actuation stage from the state being integrated.

    Args:
      first: [] bool, True on the control step's first substep: the goal is set from this state.
      barriers: put jax.lax.optimization_barrier between the stages (position, velocity,
        control + actuation + acceleration, solver, integration), so that XLA fuses no kernel
        across them (see `staged_step`). Same arithmetic; only rounding may differ.
      ls_loop: the solver's line-search loop, "scan" (MJX's) or "while"
        (mjx_solver.linesearch_loop; the same arithmetic).
      newton_loop: the solver's Newton loop, "while" (MJX's) or "fixed" (its iteration cap's
        steps of a static-length loop: mjx_solver.newton_loop; the same values).
    """
    if m.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
        raise ValueError("physics_substep implements robosuite's Euler integrator only")
    cut = _cut(barriers)
    d = _position_and_velocity(m, d, cut)
    s = arm_state(m, d, spec)
    # A real branch: `first` comes from the substep loop's counter, unbatched under vmap, so the
    # goal is computed once per control step rather than on every substep.
    cs = jax.lax.cond(first, lambda c: set_goal(control, spec, s, c, arm_action, grip_action),
                      lambda c: c, cs)
    ctrl, cs = compute_ctrl(control, m, spec, s, cs, d.ctrl)
    d = d.replace(ctrl=ctrl)
    d, cs = cut((mjx.fwd_acceleration(m, mjx.fwd_actuation(m, d)), cs))
    return _solve_and_integrate(m, d, cut, ls_loop, newton_loop), cs


def physics_substep_warp(
    control: str,
    m: mjx.Model,
    m_free: mjx.Model | None,
    spec: ArmSpec,
    d: mjx.Data,
    cs: ControllerState,
    arm_action: jax.Array,
    grip_action: jax.Array,
    first: jax.Array,
) -> tuple[mjx.Data, ControllerState]:
    """`physics_substep` under MJX's Warp implementation (warp_physics): the controller's
    inputs at the state being integrated, then the step with the new ctrl (robosuite's torques
    from robosuite's state), in one of two ways with the same result:

    - m_free None ("split"): warp_physics.split_step's step1 (position and velocity stages of
      `m`), the controller on its state, then step2 (actuation, acceleration, solver, Euler):
      every stage once, as robosuite's lite_physics mj_step1 / mj_step2.
    - m_free given ("forward"): `mjx.forward` of `m_free` (the model with mjDSBL_CONSTRAINT:
      kinematics, CoM frames, mass matrix and bias forces, no collision, constraint rows or
      solver), then the whole `mjx.step` of `m`: the smooth stages computed twice.

    Args:
      m: the full warp model.  m_free: the constraint-free one (warp_physics.put_models), or None.
      Others: as physics_substep.
    """
    if m.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
        raise ValueError("physics_substep_warp implements robosuite's Euler integrator only")
    if m_free is None:
        step1, step2 = warp_physics.split_step()
        d = step1(m, d)
        s = arm_state(m, d, spec)
    else:
        s = arm_state(m_free, mjx.forward(m_free, d), spec)
    cs = jax.lax.cond(first, lambda c: set_goal(control, spec, s, c, arm_action, grip_action),
                      lambda c: c, cs)
    ctrl, cs = compute_ctrl(control, m, spec, s, cs, d.ctrl)
    if m_free is None:
        return step2(m, d.replace(ctrl=ctrl)), cs
    return mjx.step(m, d.replace(ctrl=ctrl)), cs


def _cut(barriers: bool) -> Callable[[Any], Any]:
    """Where the stages meet: an optimization barrier, or nothing."""
    return jax.lax.optimization_barrier if barriers else (lambda x: x)


def _position_and_velocity(m: mjx.Model, d: mjx.Data, cut: Callable[[Any], Any]) -> mjx.Data:
    """The start of mjx.step: position stage (kinematics, collision, constraints), velocity stage."""
    d = cut(mjx.sensor_pos(m, mjx.fwd_position(m, d)))
    return cut(mjx.sensor_vel(m, mjx.fwd_velocity(m, d)))


def _solve_and_integrate(m: mjx.Model, d: mjx.Data, cut: Callable[[Any], Any],
                         ls_loop: str = "scan", newton_loop: str = "while") -> mjx.Data:
    """The end of mjx.step after fwd_acceleration: the constraint solver, then Euler."""
    if d._impl.efc_J.size == 0:  # no constraint rows: MJX's forward skips the solver too
        d = d.replace(qacc=d.qacc_smooth)
    else:
        d = cut(mjx_solver.solve(m, d, ls_loop, newton_loop))
    return mjx.euler(m, mjx.sensor_acc(m, d))


def staged_step(m: mjx.Model, d: mjx.Data, barriers: bool = True) -> mjx.Data:
    """mjx.step (forward + Euler) with jax.lax.optimization_barrier between its stages.

    The same calls in the same order as mjx.step, so the same arithmetic (XLA may round
    differently). On the H200, one vmapped mjx.step of Jaco_Door at 16384 worlds took 7.0 s
    while its stages compiled one by one took 0.15 s together (BENCHMARKS.md, session 7): the
    barriers keep XLA from fusing across the stages. benchmarks/diag_step_fusion.py compares the
    two; `EnvConfig.stage_barriers` puts the same barriers into the envs' substep.
    """
    if m.opt.integrator != mujoco.mjtIntegrator.mjINT_EULER:
        raise ValueError("staged_step implements MuJoCo's Euler integrator only")
    cut = _cut(barriers)
    d = _position_and_velocity(m, d, cut)
    d = cut(mjx.fwd_acceleration(m, mjx.fwd_actuation(m, d)))
    return _solve_and_integrate(m, d, cut)


def step_fn(stage_barriers: bool, stock_solver: bool = False, ls_loop: str = "scan",
            newton_loop: str = "while") -> Callable[[mjx.Model, mjx.Data], mjx.Data]:
    """The physics step without a controller: `staged_step` with stage barriers, else mjx.step
    (the benchmarks' baseline for `EnvConfig.stage_barriers`); `stock_solver`: mjx.step with
    MJX's own elliptic-cone Hessian (mjx_solver.stock_step, the baseline of mjx_solver);
    `ls_loop`, `newton_loop`: the solver's loops (EnvConfig.ls_loop and .newton_loop,
    mjx_solver.linesearch_loop and .newton_loop)."""
    if stock_solver or stage_barriers:
        if stock_solver and stage_barriers:
            raise ValueError("stage_barriers and stock_solver: choose one")
        if ls_loop != "scan" or newton_loop != "while":
            raise ValueError("ls_loop 'while' and newton_loop 'fixed' go with the plain step only "
                             "(no stage barriers, not the stock solver)")
        return mjx_solver.stock_step if stock_solver else staged_step
    return mjx_solver.step_with_ls_loop(ls_loop, newton_loop)


def control_step(
    control: str,
    m: mjx.Model,
    spec: ArmSpec,
    d: mjx.Data,
    cs: ControllerState,
    arm_action: jax.Array,
    grip_action: jax.Array,
    n_substeps: int = 25,
    barriers: bool = False,
    ls_loop: str = "scan",
    newton_loop: str = "while",
    m_free: mjx.Model | None = None,
    warp: bool = False,
) -> tuple[mjx.Data, ControllerState]:
    """One 20 Hz env step: n_substeps physics substeps, the goal set on the first only
    (`barriers`, `ls_loop`, `newton_loop`: see physics_substep). `warp` (or an `m_free`): `m` is
    of the Warp implementation and the substep is physics_substep_warp's, whose `m_free` (the
    constraint-free model) selects its "forward" substep, None its "split" one."""

    def body(i, carry):
        d, cs = carry
        if warp or m_free is not None:
            return physics_substep_warp(control, m, m_free, spec, d, cs, arm_action,
                                        grip_action, i == 0)
        return physics_substep(control, m, spec, d, cs, arm_action, grip_action, i == 0,
                               barriers, ls_loop, newton_loop)

    return jax.lax.fori_loop(0, n_substeps, body, (d, cs))
