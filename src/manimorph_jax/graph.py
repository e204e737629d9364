"""The morphology graph: static node layout/context from a scene, and per-step node tokens.

A world's graph is, in depth-first order over the robot's kinematic tree: the base, one node
per arm joint, the hand (gripper merged into it), and the task object as a final non-actuated
node (ManiMorph's object-as-node). Rows past the real nodes are padding up to layout.N_MAX.

Token columns (F_OBS), one block per node type, zeros elsewhere:
  JOINT  [0:3]    cos q, sin q, qdot
  BASE   [3:10]   base position (world), base orientation quaternion (w, x, y, z)
  HAND   [10:30]  grip-site position in the base frame (3), orientation in the base frame as the
                  first two columns of its rotation matrix (6), linear and angular velocity in
                  the base frame (6), gripper summary (5): mean and std of the gripper joints'
                  range-normalised qpos, mean and std of their qvel, mean ramp value (the
                  controller's current_action); zeros without a gripper (Wipe)
  OBJECT [30:50]  task.object_features(...), zero-padded to F_OBJ_MAX (tasks.F_OBJ = 20)

Context columns (F_CTX), static per node:
  [0:4] node type one-hot (base, joint, hand, object)   [4:6] joint type one-hot (hinge, slide)
  [6:9] joint range lo, hi, limited   [9] damping   [10] frictionloss   [11] armature
  [12] mass of the node's bodies   [13:16] principal inertia of the node's body
  [16:19] size of the body's first geom   [19] parent node index / N_MAX (-1/N_MAX for the root)
  [20:23] joint axis (body frame)   [23] torque limit of the joint's actuator
  [24:36] task.object_context(scene), zero-padded to F_OBJ_CTX_MAX (tasks.F_OBJ_CTX = 12;
         object node only)
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from manimorph_jax import controllers as ctl
from manimorph_jax.layout import A_SLOT, GRIPPER_SLOT, JOINT_SLOT, N_MAX, NODE_TYPES, OSC_SLOTS

F_OBJ_MAX = 20
"""Width reserved for task.object_features; a task returning more is an error."""
F_OBJ_CTX_MAX = 12
"""Width reserved for task.object_context."""

JOINT_COLS = slice(0, 3)
BASE_COLS = slice(3, 10)
HAND_COLS = slice(10, 30)
OBJ_COLS = slice(30, 30 + F_OBJ_MAX)
F_OBS = 30 + F_OBJ_MAX
"""Per-step token width."""

CTX_OBJ_COLS = slice(24, 24 + F_OBJ_CTX_MAX)
F_CTX = 24 + F_OBJ_CTX_MAX
"""Static context width."""

BASE, JOINT, HAND, OBJECT = range(4)
assert NODE_TYPES == ("base", "joint", "hand", "object")


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class Graph:
    """Static morphology graph of one (robot, task) scene.

    Attributes:
      node_types: [n] int node type per real node (BASE, JOINT, HAND, OBJECT).
      node_names: body/joint names of the real nodes (debugging and tests).
      parents: [n] parent node index (-1 for the base).
      joint_nodes: [7] node index of each arm joint (ArmSpec order).
      base_node, hand_node, object_node: node indices.
      base_body: MuJoCo body id of the robot base.
      context: [N_MAX, F_CTX] float32 static context, zero in padded rows.
      node_mask: [N_MAX] bool.
      has_gripper: whether slot 6 of the hand drives a gripper.
    """

    node_types: np.ndarray
    node_names: tuple[str, ...]
    parents: np.ndarray
    joint_nodes: np.ndarray
    base_node: int
    hand_node: int
    object_node: int
    base_body: int
    context: np.ndarray
    node_mask: np.ndarray
    has_gripper: bool

    @property
    def num_nodes(self) -> int:
        return int(self.node_types.shape[0])

    def act_mask(self, control: str) -> np.ndarray:
        """[N_MAX, A_SLOT] bool: the action slots that drive an actuator under `control`."""
        mask = np.zeros((N_MAX, A_SLOT), bool)
        if control == "osc":
            mask[self.hand_node, OSC_SLOTS] = True
        elif control == "jnt":
            mask[self.joint_nodes, JOINT_SLOT] = True
        else:
            raise ValueError(f"unknown control {control!r}; valid: {', '.join(ctl.CONTROLS)}")
        if self.has_gripper:
            mask[self.hand_node, GRIPPER_SLOT] = True
        return mask


def _mass(m: mujoco.MjModel, bodies: list[int]) -> float:
    return float(sum(m.body_mass[b] for b in bodies))


def _first_geom_size(m: mujoco.MjModel, body: int) -> np.ndarray:
    # The exporter's Wipe-only arm colliders ("*_collider") are skipped, so that a robot's
    # context is the same in every task.
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if m.geom_bodyid[g] == body and not name.endswith("_collider"):
            return np.array(m.geom_size[g], np.float64)
    return np.zeros(3)


def build_graph(mj_model: mujoco.MjModel, spec: ctl.ArmSpec, object_context=None) -> Graph:
    """Builds the static graph by a depth-first walk from the robot base.

    Args:
      mj_model: the compiled scene.
      spec: the arm's indices (controllers.ArmSpec).
      object_context: [<= F_OBJ_CTX_MAX] static object context (task.object_context(scene)),
        or None for zeros.
    Returns:
      The Graph; its context rows are float32.
    """
    m = mj_model
    arm_j = [int(np.nonzero(m.jnt_dofadr == d)[0][0]) for d in spec.arm_dof]
    jnt_of_body = {int(m.jnt_bodyid[j]): j for j in arm_j}
    base_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_base")
    if base_body < 0:
        base_body = int(m.site_bodyid[spec.base_site])
    eef_body = int(m.site_bodyid[spec.eef_site])
    hand_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_right_hand")
    if hand_body < 0:
        hand_body = eef_body
    children: dict[int, list[int]] = {}
    for b in range(1, m.nbody):
        children.setdefault(int(m.body_parentid[b]), []).append(b)

    types, names, parents, owner_body = [BASE], [m.body(base_body).name], [-1], [base_body]
    node_bodies: list[list[int]] = [[base_body]]
    joint_nodes: dict[int, int] = {}
    hand_node = -1

    def dfs(b: int, parent_node: int) -> None:
        nonlocal hand_node
        node = parent_node
        if b == hand_body:
            types.append(HAND)
            names.append(m.body(b).name)
            parents.append(parent_node)
            owner_body.append(b)
            node_bodies.append(sorted(ctl.subtree_bodies(m, b)))
            hand_node = len(types) - 1
            return  # the gripper is merged into the hand node
        if b in jnt_of_body:
            j = jnt_of_body[b]
            types.append(JOINT)
            names.append(m.joint(j).name)
            parents.append(parent_node)
            owner_body.append(b)
            node_bodies.append([b])
            node = len(types) - 1
            joint_nodes[j] = node
        elif b != base_body:
            node_bodies[node].append(b)  # jointless link: part of the node above it
        for c in children.get(b, []):
            dfs(c, node)

    dfs(base_body, 0)
    if hand_node < 0 or len(joint_nodes) != len(arm_j):
        raise ValueError("depth-first walk from the base did not reach every arm joint and the hand")
    types.append(OBJECT)
    names.append("object")
    parents.append(hand_node)
    object_node = len(types) - 1
    n = len(types)
    if n > N_MAX:
        raise ValueError(f"graph has {n} nodes, more than N_MAX={N_MAX}")

    ctx = np.zeros((N_MAX, F_CTX), np.float64)
    for i in range(n):
        ctx[i, types[i]] = 1.0
        ctx[i, 19] = parents[i] / N_MAX
        if types[i] == OBJECT:
            continue
        b = owner_body[i]
        ctx[i, 12] = _mass(m, node_bodies[i])
        ctx[i, 13:16] = m.body_inertia[b]
        ctx[i, 16:19] = _first_geom_size(m, b)
    for j, i in joint_nodes.items():
        jt = int(m.jnt_type[j])
        ctx[i, 4] = float(jt == mujoco.mjtJoint.mjJNT_HINGE)
        ctx[i, 5] = float(jt == mujoco.mjtJoint.mjJNT_SLIDE)
        limited = bool(m.jnt_limited[j])
        ctx[i, 6:8] = m.jnt_range[j] if limited else 0.0
        ctx[i, 8] = float(limited)
        dof = m.jnt_dofadr[j]
        ctx[i, 9] = m.dof_damping[dof]
        ctx[i, 10] = m.dof_frictionloss[dof]
        ctx[i, 11] = m.dof_armature[dof]
        ctx[i, 20:23] = m.jnt_axis[j]
        a = spec.arm_act[arm_j.index(j)]
        ctx[i, 23] = np.abs(m.actuator_ctrlrange[a]).max()
    if object_context is not None:
        oc = np.asarray(object_context, np.float64).reshape(-1)
        if oc.shape[0] > F_OBJ_CTX_MAX:
            raise ValueError(f"object_context has {oc.shape[0]} values, more than F_OBJ_CTX_MAX={F_OBJ_CTX_MAX}")
        ctx[object_node, CTX_OBJ_COLS.start:CTX_OBJ_COLS.start + oc.shape[0]] = oc
    mask = np.zeros((N_MAX,), bool)
    mask[:n] = True
    return Graph(
        node_types=np.array(types, np.int32),
        node_names=tuple(names),
        parents=np.array(parents, np.int32),
        joint_nodes=np.array([joint_nodes[j] for j in arm_j], np.int32),
        base_node=0,
        hand_node=hand_node,
        object_node=object_node,
        base_body=base_body,
        context=ctx.astype(np.float32),
        node_mask=mask,
        has_gripper=spec.n_grip_act > 0,
    )


def node_tokens(
    graph: Graph,
    spec: ctl.ArmSpec,
    m: mjx.Model,
    d: mjx.Data,
    cs: ctl.ControllerState,
    object_features: jax.Array,
) -> jax.Array:
    """Per-step node tokens of one world.

    Args:
      graph: static graph.  spec: arm indices.  m, d: mjx model and data (kinematics current).
      cs: controller memory (gripper ramp).
      object_features: [F_obj <= F_OBJ_MAX] task.object_features(...).
    Returns:
      [N_MAX, F_OBS] tokens, zero in padded rows and outside each node type's columns.
    """
    dt = d.qpos.dtype
    tok = jnp.zeros((N_MAX, F_OBS), dt)
    q = d.qpos[spec.arm_qpos]
    qd = d.qvel[spec.arm_dof]
    tok = tok.at[graph.joint_nodes, JOINT_COLS].set(jnp.stack([jnp.cos(q), jnp.sin(q), qd], -1))
    base_pos = d.xpos[graph.base_body]
    base_mat = d.xmat[graph.base_body].reshape(3, 3)
    tok = tok.at[graph.base_node, BASE_COLS].set(jnp.concatenate([base_pos, d.xquat[graph.base_body]]))
    eef_pos = d.site_xpos[spec.eef_site]
    eef_mat = d.site_xmat[spec.eef_site].reshape(3, 3)
    root = m.body_rootid[m.site_bodyid[spec.eef_site]]
    cdof = d.cdof[spec.arm_dof]
    off = eef_pos - d.subtree_com[root]
    lin = (cdof[:, 3:] + jnp.cross(cdof[:, :3], off)).T @ qd
    ang = cdof[:, :3].T @ qd
    rel_mat = base_mat.T @ eef_mat
    hand = [base_mat.T @ (eef_pos - base_pos), rel_mat[:, 0], rel_mat[:, 1], base_mat.T @ lin,
            base_mat.T @ ang]
    if spec.grip_qpos.shape[0]:
        jids = m.dof_jntid[spec.grip_dof]
        lo, hi = m.jnt_range[jids, 0], m.jnt_range[jids, 1]
        width = jnp.where(hi > lo, hi - lo, 1.0)
        gq = 2.0 * (d.qpos[spec.grip_qpos] - lo) / width - 1.0
        gv = d.qvel[spec.grip_dof]
        grip = jnp.stack([gq.mean(), gq.std(), gv.mean(), gv.std(), cs.grip.mean()])
    else:
        grip = jnp.zeros((5,), dt)
    hand.append(grip)
    tok = tok.at[graph.hand_node, HAND_COLS].set(jnp.concatenate(hand))
    f = object_features.shape[-1]
    if f > F_OBJ_MAX:
        raise ValueError(f"object_features has {f} values, more than F_OBJ_MAX={F_OBJ_MAX}")
    tok = tok.at[graph.object_node, OBJ_COLS.start:OBJ_COLS.start + f].set(object_features.astype(dt))
    return tok
