"""Shared pieces of the Lift, Door and Wipe tasks: task state, scene indices, contacts, features.

Everything here follows robosuite 1.5.2 (environments/manipulation/*.py); robosuite is the oracle
in tests/test_tasks.py. Static indices are numpy (safe to branch on at trace time); state is a
flax.struct pytree; every function on (mjx_model, data) is pure and vmappable.
"""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Any

import flax.struct
import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from manimorph_jax import warp_physics

HORIZON = 500
"""Episode length used by the paper's authors for every task (robosuite's default is 1000)."""

N_MARKERS = 100
"""Wipe dirt markers (robosuite DEFAULT_WIPE_CONFIG num_markers). Every task's state carries the
same [N_MARKERS, 3] array so that all task states share one pytree structure."""

OBJECT_KINDS = ("box", "ball", "cylinder", "door", "dirt")
"""Object kinds, in the order of the one-hot in `object_context`."""

F_OBJ = 20
"""Per-step object features (same for all tasks), in the robot base frame:
[0:3] object position minus grip-site position, [3:6] object position, [6:10] object
orientation quaternion (w, x, y, z), [10:13] linear velocity, [13:16] angular velocity,
[16:20] task extras (Lift: grasp, height above table, 0, 0; Door: hinge q, hinge qd, handle q,
handle qd; Wipe: fraction wiped, wipe radius, gripper contact, 0)."""

F_OBJ_CTX = 12
"""Static object context: [0:5] kind one-hot (OBJECT_KINDS), [5:8] half sizes, [8] mass,
[9] sliding friction, [10] joint damping, [11] joint frictionloss."""


@flax.struct.dataclass
class TaskState:
    """Per-world task state (a leading [B] when batched). Same structure for all tasks.

    Attributes:
      markers: [N_MARKERS, 3] Wipe dirt marker centres, world frame (zeros for Lift/Door).
      wiped: [N_MARKERS] bool, markers already wiped.
      n_new: [] int32, markers newly wiped by the last `after_step`.
      ee_force: [3] force sensor at the end of the last control step (robosuite `ee_force`).
      ee_force_last: [3] force sensor one control step earlier (robosuite pushes it into
        `recent_ee_forcetorques` at the start of a step; Wipe's force terms read that).
      ee_force_bias: [3] Wipe's force bias (robosuite sets it after the first step).
      steps: [] int32, control steps since reset.
    """

    markers: jax.Array
    wiped: jax.Array
    n_new: jax.Array
    ee_force: jax.Array
    ee_force_last: jax.Array
    ee_force_bias: jax.Array
    steps: jax.Array


def initial_state(markers: jax.Array | None = None) -> TaskState:
    """A fresh task state (markers default to zeros)."""
    if markers is None:
        markers = jnp.zeros((N_MARKERS, 3), jnp.float32)
    z3 = jnp.zeros(3, jnp.float32)
    return TaskState(
        markers=jnp.asarray(markers, jnp.float32),
        wiped=jnp.zeros((N_MARKERS,), bool),
        n_new=jnp.zeros((), jnp.int32),
        ee_force=z3,
        ee_force_last=z3,
        ee_force_bias=z3,
        steps=jnp.zeros((), jnp.int32),
    )


# ------------------------------------------------------------------------------ scene indices
def _name2id(m: mujoco.MjModel, objtype, name: str, what: str) -> int:
    i = mujoco.mj_name2id(m, objtype, name)
    if i < 0:
        raise ValueError(f"tasks: {what} '{name}' not found in the scene")
    return int(i)


def _names(m: mujoco.MjModel, objtype, n: int) -> list[str]:
    return [mujoco.mj_id2name(m, objtype, i) or "" for i in range(n)]


def _manifest_entry(scene: Any) -> dict:
    """The scene's assets/manifest.json entry if the scene loader did not hand one over."""
    spec = getattr(scene, "spec", None)
    for obj in (scene, spec):
        for attr in ("entry", "manifest"):
            e = getattr(obj, attr, None)
            if isinstance(e, dict):
                return e
    name = getattr(spec, "scene", None) or getattr(spec, "name", None)
    here = os.path.dirname(os.path.abspath(__file__))
    path = os.path.normpath(os.path.join(here, "..", "..", "..", "assets", "manifest.json"))
    if name is None or not os.path.exists(path):
        return {}
    with open(path) as f:
        man = json.load(f)
    scenes = man.get("scenes", man)
    if isinstance(scenes, list):
        for e in scenes:
            if e.get("scene") == name:
                return e
        return {}
    return scenes.get(name, {})


def _spec_field(scene: Any, entry: dict, *names: str, default=None):
    spec = getattr(scene, "spec", None)
    for n in names:
        if spec is not None and getattr(spec, n, None) is not None:
            return getattr(spec, n)
        if n in entry and entry[n] is not None:
            return entry[n]
    return default


PAD_GEOMS = {
    # robosuite gripper important_geoms["left_fingerpad"/"right_fingerpad"] by gripper model.
    "rethink": (("gripper0_right_l_fingerpad_g0",), ("gripper0_right_r_fingerpad_g0",)),
    "jaco": (
        ("gripper0_right_index_pad_collision", "gripper0_right_pinky_pad_collision"),
        ("gripper0_right_thumb_pad_collision",),
    ),
    "robotiq": (("gripper0_right_left_fingerpad_collision",), ("gripper0_right_right_fingerpad_collision",)),
}


@dataclasses.dataclass(frozen=True, kw_only=True, eq=False)
class SceneIndex:
    """Static indices a task needs, resolved once per scene (numpy / Python ints).

    Resolved from `scene.spec` fields where present, else by robosuite's names on `mj_model`.
    """

    grip_site: int
    base_body: int
    arm_qpos: np.ndarray  # [7] qpos addresses of the arm joints
    arm_range: np.ndarray  # [7, 2] joint ranges (robosuite check_q_limits)
    arm_geoms: np.ndarray  # [K] colliding geoms on arm links (robosuite robot_model.contact_geoms)
    pad_groups: tuple  # tuple of np.ndarray geom ids, one per finger-pad group
    table_top_z: float
    force_adr: int  # sensordata address of the gripper force sensor, -1 if absent
    # Lift
    obj_body: int = -1
    obj_qpos: int = -1
    obj_dof: int = -1
    obj_geoms: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int32))
    obj_kind: str = "box"
    obj_geom_type: int = int(mujoco.mjtGeom.mjGEOM_BOX)
    # Door
    door_root: int = -1
    door_body: int = -1
    hinge_qpos: int = -1
    hinge_dof: int = -1
    hinge_jnt: int = -1
    handle_qpos: int = -1
    handle_dof: int = -1
    handle_site: int = -1
    panel_geom: int = -1
    # Wipe
    corner_geoms: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, np.int32))
    table_xy: tuple = (0.0, 0.0)
    table_half: tuple = (0.4, 0.4)
    table_geom: int = -1


def resolve_indices(scene: Any, task: str) -> SceneIndex:
    """Finds every index the task functions use in `scene.mj_model` (see SceneIndex)."""
    m = scene.mj_model
    entry = _manifest_entry(scene)
    G, B, J, S = mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT, mujoco.mjtObj.mjOBJ_SITE
    grip_site = _name2id(m, S, _spec_field(scene, entry, "grip_site", default="gripper0_right_grip_site"), "site")
    base_body = _name2id(m, B, _spec_field(scene, entry, "base_body", default="robot0_base"), "body")
    jnames = _names(m, J, m.njnt)
    arm_joints = _spec_field(scene, entry, "arm_joints", default=None)
    if arm_joints is None:
        arm_joints = [n for n in jnames if n.startswith("robot0_")]
    arm_ids = [_name2id(m, J, n, "joint") for n in arm_joints]
    gnames = _names(m, G, m.ngeom)
    arm_bodies = {int(m.jnt_bodyid[j]) for j in arm_ids} | {base_body}
    # Bodies of the arm: the base's subtree minus the gripper's (gripper bodies are gripper0_*).
    bnames = _names(m, B, m.nbody)
    arm_bodies |= {b for b in range(m.nbody) if bnames[b].startswith("robot0_")}
    colliding = (m.geom_contype | m.geom_conaffinity) > 0
    arm_geoms = np.array([g for g in range(m.ngeom) if colliding[g] and int(m.geom_bodyid[g]) in arm_bodies], np.int32)

    pads = _spec_field(scene, entry, "pad_geoms", default=None)
    if isinstance(pads, dict):
        groups = [pads.get("left", []), pads.get("right", [])]
    elif pads is not None:
        groups = list(pads)
    else:
        groups = []
        for left, right in PAD_GEOMS.values():
            if all(n in gnames for n in left + right):
                groups = [list(left), list(right)]
                break
    pad_groups = tuple(np.array([_name2id(m, G, n, "pad geom") for n in g], np.int32) for g in groups)

    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    tz = _spec_field(scene, entry, "table_top_z", default=None)
    if tz is None:
        tz = float(d.site_xpos[_name2id(m, S, "table_top", "site")][2])
    force_adr = -1
    for s in range(m.nsensor):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, s) or ""
        if name.endswith("force_ee") and m.sensor_type[s] == mujoco.mjtSensor.mjSENS_FORCE:
            force_adr = int(m.sensor_adr[s])
    kw: dict[str, Any] = dict(
        grip_site=grip_site,
        base_body=base_body,
        arm_qpos=np.array([m.jnt_qposadr[j] for j in arm_ids], np.int32),
        arm_range=np.array([m.jnt_range[j] for j in arm_ids], np.float64),
        arm_geoms=arm_geoms,
        pad_groups=pad_groups,
        table_top_z=float(tz),
        force_adr=force_adr,
    )
    if task == "lift":
        obj = _spec_field(scene, entry, "object", default=None) or {}
        body = obj.get("body", "cube_main") if isinstance(obj, dict) else getattr(obj, "body", "cube_main")
        bid = _name2id(m, B, body, "object body")
        jid = [j for j in range(m.njnt) if m.jnt_bodyid[j] == bid and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if not jid:
            raise ValueError(f"tasks: object body '{body}' has no free joint")
        geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] == bid and colliding[g]], np.int32)
        gt = int(m.geom_type[geoms[0]])
        kind = (obj.get("kind") if isinstance(obj, dict) else None) or {
            int(mujoco.mjtGeom.mjGEOM_BOX): "box",
            int(mujoco.mjtGeom.mjGEOM_SPHERE): "ball",
        }.get(gt, "cylinder")
        kw.update(obj_body=bid, obj_qpos=int(m.jnt_qposadr[jid[0]]), obj_dof=int(m.jnt_dofadr[jid[0]]),
                  obj_geoms=geoms, obj_kind=kind, obj_geom_type=gt)
    elif task == "door":
        door = _spec_field(scene, entry, "door", default=None) or {}
        g = (lambda k, dflt: door.get(k, dflt)) if isinstance(door, dict) else (lambda k, dflt: getattr(door, k, dflt))
        hj = _name2id(m, J, g("hinge_joint", "Door_hinge"), "joint")
        lj = _name2id(m, J, g("handle_joint", "Door_latch_joint"), "joint")
        kw.update(
            door_root=_name2id(m, B, g("root_body", "Door_main"), "body"),
            door_body=_name2id(m, B, g("door_body", "Door_door"), "body"),
            hinge_qpos=int(m.jnt_qposadr[hj]), hinge_dof=int(m.jnt_dofadr[hj]), hinge_jnt=hj,
            handle_qpos=int(m.jnt_qposadr[lj]), handle_dof=int(m.jnt_dofadr[lj]),
            handle_site=_name2id(m, S, g("handle_site", "Door_handle"), "site"),
            panel_geom=_name2id(m, G, "Door_panel", "geom"),
        )
    elif task == "wipe":
        wipe = _spec_field(scene, entry, "wipe", default=None) or {}
        corners = wipe.get("corner_geoms") if isinstance(wipe, dict) else getattr(wipe, "corner_geoms", None)
        corners = corners or [f"gripper0_right_wiping_corner{i}" for i in range(1, 5)]
        tb = _name2id(m, B, "table", "body")
        tg = _name2id(m, G, "table_collision", "geom")
        kw.update(
            corner_geoms=np.array([_name2id(m, G, n, "corner geom") for n in corners], np.int32),
            table_xy=(float(d.xpos[tb][0]), float(d.xpos[tb][1])),
            table_half=(float(m.geom_size[tg][0]), float(m.geom_size[tg][1])),
            table_geom=tg,
        )
    return SceneIndex(**kw)


# ------------------------------------------------------------------------------ contacts
def contacts(data) -> Any:
    """The fixed-size MJX contact set (works for mjx.Data with or without `_impl`)."""
    impl = getattr(data, "_impl", None)
    c = getattr(impl, "contact", None)
    return c if c is not None else data.contact


def contact_active(c) -> jax.Array:
    """[C] bool: the contact slots MuJoCo would list in data.contact[:ncon] (dist < margin).

    MJX keeps one slot per candidate geom pair (and contact point); a slot is a real contact when
    its distance is below the pair's margin, which MJX stores as includemargin.
    """
    return c.dist < c.includemargin


def _warp_slots(data) -> tuple[jax.Array, jax.Array]:
    """(geom [S, 2], active [S]) of Warp's contact slots, shared by the batch's worlds
    (warp_physics); `warp_physics.per_world` picks out a world's."""
    impl = data._impl
    return impl.contact__geom, impl.contact__dist < impl.contact__includemargin


def n_contacts(data) -> jax.Array:
    """[] int32: number of active contacts (robosuite's sim.data.ncon)."""
    if warp_physics.is_warp(data):
        _, active = _warp_slots(data)
        return warp_physics.per_world(data, active.astype(jnp.int32))
    c = contacts(data)
    if c.dist.shape[0] == 0:
        return jnp.zeros((), jnp.int32)
    return jnp.sum(contact_active(c)).astype(jnp.int32)


def _member(geom: jax.Array, ids: np.ndarray) -> jax.Array:
    if len(ids) == 0:
        return jnp.zeros(geom.shape, bool)
    return jnp.any(geom[..., None] == jnp.asarray(ids)[None, :], axis=-1)


def check_contact(data, geoms_1: np.ndarray, geoms_2: np.ndarray | None = None) -> jax.Array:
    """robosuite's sim_utils.check_contact: any active contact between the two geom sets.

    Args:
      data: mjx.Data after collision.
      geoms_1: [K1] geom ids.
      geoms_2: [K2] geom ids, or None for "any other geom".

    Returns:
      [] bool.
    """
    if len(geoms_1) == 0:
        return jnp.zeros((), bool)
    if warp_physics.is_warp(data):
        geom, active = _warp_slots(data)
        hit = _pair_hit(geom, geoms_1, geoms_2) & active
        return warp_physics.per_world(data, hit.astype(jnp.int32)) > 0
    c = contacts(data)
    if c.dist.shape[0] == 0:
        return jnp.zeros((), bool)
    return jnp.any(_pair_hit(c.geom, geoms_1, geoms_2) & contact_active(c))


def _pair_hit(geom: jax.Array, geoms_1: np.ndarray, geoms_2: np.ndarray | None) -> jax.Array:
    """[S] bool: slot's geom pair joins geoms_1 with geoms_2 (None: with anything)."""
    g1, g2 = geom[:, 0], geom[:, 1]
    a1, b1 = _member(g1, geoms_1), _member(g2, geoms_1)
    if geoms_2 is None:
        hit = a1 | b1
    else:
        a2, b2 = _member(g1, geoms_2), _member(g2, geoms_2)
        hit = (a1 & b2) | (a2 & b1)
    return hit


def check_grasp(data, pad_groups: tuple, object_geoms: np.ndarray) -> jax.Array:
    """robosuite's ManipulationEnv._check_grasp: every finger-pad group touches the object."""
    if not pad_groups:
        return jnp.zeros((), bool)
    out = jnp.ones((), bool)
    for grp in pad_groups:
        out = out & check_contact(data, grp, object_geoms)
    return out


def q_limits_hit(qpos: jax.Array, idx: SceneIndex, tolerance: float = 0.1) -> jax.Array:
    """robosuite Robot.check_q_limits: an arm joint within `tolerance` of a limit (limited joints)."""
    q = qpos[idx.arm_qpos]
    lo, hi = idx.arm_range[:, 0], idx.arm_range[:, 1]
    limited = jnp.asarray(lo != hi)
    inside = (q > lo + tolerance) & (q < hi - tolerance)
    return jnp.any(limited & ~inside)


# ------------------------------------------------------------------------------ math
def quat_mul(a: jax.Array, b: jax.Array) -> jax.Array:
    """Hamilton product of (w, x, y, z) quaternions."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return jnp.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conj(q: jax.Array) -> jax.Array:
    return q * jnp.array([1.0, -1.0, -1.0, -1.0], q.dtype)


def yaw_quat(angle: jax.Array) -> jax.Array:
    """(w, x, y, z) rotation about +z (robosuite placement samplers' `_sample_quat`, axis z)."""
    return jnp.stack([jnp.cos(angle / 2), jnp.zeros_like(angle), jnp.zeros_like(angle), jnp.sin(angle / 2)], -1)


def object_features(
    data,
    idx: SceneIndex,
    pos: jax.Array,
    quat: jax.Array,
    linvel: jax.Array,
    angvel: jax.Array,
    extras: jax.Array,
) -> jax.Array:
    """Packs the object node's features in the robot base frame (layout: F_OBJ).

    Args:
      data: mjx.Data (after kinematics).
      idx: scene indices.
      pos, quat, linvel, angvel: [3], [4], [3], [3] object pose and velocity, world frame.
      extras: [4] task-specific extras.

    Returns:
      [F_OBJ] float32.
    """
    rot = data.xmat[idx.base_body]
    base = data.xpos[idx.base_body]
    eef = data.site_xpos[idx.grip_site]
    q_rel = quat_mul(quat_conj(data.xquat[idx.base_body]), quat)
    q_rel = q_rel * jnp.where(q_rel[0] < 0, -1.0, 1.0)  # one hemisphere: w >= 0
    out = jnp.concatenate(
        [rot.T @ (pos - eef), rot.T @ (pos - base), q_rel, rot.T @ linvel, rot.T @ angvel, extras]
    )
    return out.astype(jnp.float32)


def box_volume(kind: str, size: jax.Array) -> jax.Array:
    """Volume of the object geom from its MuJoCo size (half sizes; cylinder: radius, half height)."""
    if kind == "box":
        return 8.0 * size[0] * size[1] * size[2]
    if kind == "ball":
        return 4.0 / 3.0 * jnp.pi * size[0] ** 3
    return 2.0 * jnp.pi * size[0] ** 2 * size[1]


def bottom_offset(kind: str, size: jax.Array) -> jax.Array:
    """Distance from the object centre to its bottom (robosuite `bottom_offset`, upright objects)."""
    if kind == "ball":
        return size[0]
    if kind == "box":
        return size[2]
    return size[1]
