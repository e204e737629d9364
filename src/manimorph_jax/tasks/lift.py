"""robosuite Lift (environments/manipulation/lift.py) in pure JAX.

Reward (lift.py 224-273, reward_shaping=True): 2.25 if lifted, else (1 - tanh(10 d)) + 0.25 grasp,
times reward_scale / 2.25; d = |cube body - grip site|, grasp = robosuite `_check_grasp` on the
MJX contacts. Success (433-444): object body z > table top + 0.04. The object variants (cube, Ball,
Cylinder) run the same code; their geometry comes from the scene.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from manimorph_jax.tasks import common
from manimorph_jax.tasks.common import SceneIndex, TaskState


@dataclasses.dataclass(frozen=True, kw_only=True)
class LiftConfig:
    """Lift settings (robosuite defaults; horizon as the paper's authors trained).

    Attributes:
      reward_scale: robosuite reward_scale (None: unnormalised).
      reward_shaping: dense reward if True.
      x_range, y_range: UniformRandomSampler ranges around the table centre (m).
      z_offset: sampler z_offset above the table top (m); the object then drops onto the table.
      size_range: robosuite cube half-size range, sampled per dimension by `randomize_model`.
      horizon: episode length (control steps).
    """

    reward_scale: float | None = 1.0
    reward_shaping: bool = True
    x_range: tuple[float, float] = (-0.03, 0.03)
    y_range: tuple[float, float] = (-0.03, 0.03)
    z_offset: float = 0.01
    size_range: tuple[float, float] = (0.020, 0.022)
    horizon: int = common.HORIZON


@dataclasses.dataclass(frozen=True, eq=False)
class Lift:
    """The Lift task bound to one scene (static indices + config)."""

    idx: SceneIndex
    cfg: LiftConfig
    name: str = "lift"

    @property
    def horizon(self) -> int:
        return self.cfg.horizon

    @property
    def model_fields(self) -> tuple[str, ...]:
        """mjx.Model fields `randomize_model` changes (only the cube's size is sampled)."""
        return ("geom_size", "geom_rbound", "body_mass", "body_inertia") if self.idx.obj_kind == "box" else ()

    model_changes_context = True
    """The sampled size and mass are part of the object node's context."""
    observes_contacts = True
    """The object features' grasp flag reads the contacts (Env.observed_stages)."""

    # ---------------------------------------------------------------- reset
    def reset(self, key: jax.Array, mjx_model, data) -> tuple[Any, TaskState]:
        """Places the object like robosuite's UniformRandomSampler (rotation=None: yaw U[0, 2pi)).

        x, y ~ U(range) around the table centre, z = table top + z_offset + bottom offset (from
        the object geom size in `mjx_model`, so size overrides are honoured), zero velocity.
        Only the object's qpos/qvel change: run the kinematics (the env's observed_stages) before
        reading positions.

        Returns:
          (data, task state).
        """
        kx, ky, kr = jax.random.split(key, 3)
        x = jax.random.uniform(kx, (), minval=self.cfg.x_range[0], maxval=self.cfg.x_range[1])
        y = jax.random.uniform(ky, (), minval=self.cfg.y_range[0], maxval=self.cfg.y_range[1])
        yaw = jax.random.uniform(kr, (), minval=0.0, maxval=2 * jnp.pi)
        size = mjx_model.geom_size[self.idx.obj_geoms[0]]
        z = self.idx.table_top_z + self.cfg.z_offset + self._bottom(mjx_model, size)
        free = jnp.concatenate([jnp.stack([x, y, z]), common.yaw_quat(yaw)]).astype(data.qpos.dtype)
        a = self.idx.obj_qpos
        qpos = data.qpos.at[a : a + 7].set(free)
        qvel = data.qvel.at[self.idx.obj_dof : self.idx.obj_dof + 6].set(0.0)
        return data.replace(qpos=qpos, qvel=qvel), common.initial_state()

    def _bottom(self, mjx_model, size: jax.Array) -> jax.Array:
        if self.idx.obj_geom_type == int(mujoco.mjtGeom.mjGEOM_MESH):
            # A mesh stand-in (Cylinder prism): its half height is the aabb z half-extent.
            return mjx_model.geom_aabb[self.idx.obj_geoms[0], 5]
        return common.bottom_offset(self.idx.obj_kind, size)

    def randomize_model(self, key: jax.Array, mjx_model):
        """Samples robosuite's cube half-size U[0.020, 0.022] per dimension (a per-world model).

        robosuite re-samples the cube size on every (hard) reset; MJX can only do this with one
        model per world (vmap over models). Mass and inertia follow at constant density.
        """
        if self.idx.obj_kind != "box":
            raise ValueError(f"randomize_model: robosuite samples a size only for the cube (kind 'box'); "
                             f"got kind '{self.idx.obj_kind}', whose size is fixed (use apply_object_overrides)")
        lo, hi = self.cfg.size_range
        size = jax.random.uniform(key, (3,), minval=lo, maxval=hi)
        return set_object_size(mjx_model, self.idx, size)

    # ---------------------------------------------------------------- per step
    def after_step(self, mjx_model, data, tstate: TaskState) -> TaskState:
        """Lift keeps no per-step state besides the step counter."""
        del mjx_model, data
        return tstate.replace(steps=tstate.steps + 1)

    def reward_terms(self, mjx_model, data, tstate: TaskState) -> dict[str, jax.Array]:
        """Raw terms: dist (grip site to object body), reach, grasp, success."""
        del mjx_model, tstate
        obj = data.xpos[self.idx.obj_body]
        dist = jnp.linalg.norm(obj - data.site_xpos[self.idx.grip_site])
        grasp = common.check_grasp(data, self.idx.pad_groups, self.idx.obj_geoms)
        return {
            "dist": dist,
            "reach": 1.0 - jnp.tanh(10.0 * dist),
            "grasp": grasp.astype(jnp.float32),
            "success": self._lifted(data).astype(jnp.float32),
        }

    def reward(self, terms: dict[str, jax.Array]) -> jax.Array:
        """robosuite Lift.reward from the raw terms."""
        shaped = terms["reach"] + 0.25 * terms["grasp"] if self.cfg.reward_shaping else 0.0
        r = jnp.where(terms["success"] > 0, 2.25, shaped)
        if self.cfg.reward_scale is not None:
            r = r * (self.cfg.reward_scale / 2.25)
        return jnp.asarray(r, jnp.float32)

    def _lifted(self, data) -> jax.Array:
        return data.xpos[self.idx.obj_body][2] > self.idx.table_top_z + 0.04

    def success(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        del mjx_model, tstate
        return self._lifted(data)

    def terminated(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        del mjx_model, data, tstate
        return jnp.zeros((), bool)

    # ---------------------------------------------------------------- features
    def object_features(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        """[F_OBJ] object pose/velocity relative to grip site and base; extras: grasp, height."""
        del mjx_model, tstate
        b = self.idx.obj_body
        d0 = self.idx.obj_dof
        lin = data.qvel[d0 : d0 + 3]  # free joint: world-frame linear velocity
        ang = data.xmat[b] @ data.qvel[d0 + 3 : d0 + 6]  # body-frame angular -> world
        grasp = common.check_grasp(data, self.idx.pad_groups, self.idx.obj_geoms)
        height = data.xpos[b][2] - self.idx.table_top_z
        extras = jnp.stack([grasp.astype(jnp.float32), height, 0.0, 0.0])
        return common.object_features(data, self.idx, data.xpos[b], data.xquat[b], lin, ang, extras)

    def object_context(self, scene, mjx_model=None) -> np.ndarray:
        """[F_OBJ_CTX] kind one-hot, half sizes, mass, friction (0 damping/frictionloss).

        With `mjx_model` (e.g. after `apply_object_overrides`) the values come from it (jnp).
        """
        src = scene.mj_model if mjx_model is None else mjx_model
        xp = np if mjx_model is None else jnp
        g = self.idx.obj_geoms[0]
        size = xp.asarray(src.geom_size[g], dtype=xp.float32)
        if int(scene.mj_model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
            aabb = xp.asarray(src.geom_aabb[g], dtype=xp.float32)
            size = xp.stack([aabb[3], aabb[3], aabb[5]])
        elif self.idx.obj_kind == "ball":
            size = xp.stack([size[0], size[0], size[0]])
        elif self.idx.obj_kind == "cylinder":
            size = xp.stack([size[0], size[0], size[1]])
        onehot = xp.asarray(np.eye(len(common.OBJECT_KINDS), dtype=np.float32)[common.OBJECT_KINDS.index(self.idx.obj_kind)])
        rest = xp.stack(
            [
                xp.asarray(src.body_mass[self.idx.obj_body], dtype=xp.float32),
                xp.asarray(src.geom_friction[g][0], dtype=xp.float32),
                xp.zeros((), xp.float32),
                xp.zeros((), xp.float32),
            ]
        )
        return xp.concatenate([onehot, size, rest]).astype(xp.float32)


def set_object_size(mjx_model, idx: SceneIndex, new_size: jax.Array):
    """Sets the object geom size (MuJoCo size vector), rescaling mass/inertia at constant density."""
    g = idx.obj_geoms[0]
    old = mjx_model.geom_size[g]
    s = jnp.where(old > 0, new_size / jnp.where(old > 0, old, 1.0), 1.0)
    if idx.obj_kind == "box":
        vol_ratio = s[0] * s[1] * s[2]
        # exact for a box: I_x ~ m (hy^2 + hz^2)
        old_sq = jnp.stack([old[1] ** 2 + old[2] ** 2, old[0] ** 2 + old[2] ** 2, old[0] ** 2 + old[1] ** 2])
        new_sq = jnp.stack(
            [new_size[1] ** 2 + new_size[2] ** 2, new_size[0] ** 2 + new_size[2] ** 2, new_size[0] ** 2 + new_size[1] ** 2]
        )
        inertia_ratio = new_sq / old_sq
    elif idx.obj_kind == "ball":
        vol_ratio = s[0] ** 3
        inertia_ratio = jnp.full(3, s[0] ** 2)
    else:
        vol_ratio = s[0] ** 2 * s[1]
        inertia_ratio = jnp.full(3, s[0] ** 2)  # dominated by the radius for a squat cylinder
    b = idx.obj_body
    mass = mjx_model.body_mass[b] * vol_ratio
    inertia = mjx_model.body_inertia[b] * vol_ratio * inertia_ratio
    rb = mjx_model.geom_rbound[g] * jnp.max(s)
    return mjx_model.replace(
        geom_size=mjx_model.geom_size.at[g].set(new_size),
        geom_rbound=mjx_model.geom_rbound.at[g].set(rb),
        body_mass=mjx_model.body_mass.at[b].set(mass),
        body_inertia=mjx_model.body_inertia.at[b].set(inertia),
    )


def apply_object_overrides(
    mjx_model,
    idx: SceneIndex,
    *,
    density: float | jax.Array | None = None,
    friction: float | jax.Array | None = None,
    scale: float | jax.Array | None = None,
):
    """Evaluation overrides of the Lift object's physical properties (pure, vmappable).

    Args:
      mjx_model: the scene's mjx.Model.
      idx: the Lift task's SceneIndex (`task.idx`).
      density: object density in kg/m^3 (robosuite objects default to 1000); mass and inertia
        are rescaled from the current geometry.
      friction: sliding friction of the object geoms (torsional/rolling kept).
      scale: uniform scale of the object geometry (1.0 = unchanged, 2.0 = 200 %); mass follows
        at constant density. Mesh stand-ins (the Cylinder prism) are not scalable here: use
        `scale_object_host` on the mj_model and mjx.put_model.

    Returns:
      The modified mjx.Model.
    """
    m = mjx_model
    g = idx.obj_geoms
    if idx.obj_kind not in ("box", "ball", "cylinder"):
        raise ValueError(f"apply_object_overrides: Lift objects only (got kind '{idx.obj_kind}'); "
                         f"valid kinds: box, ball, cylinder")
    if scale is not None:
        gtypes = np.asarray(m.geom_type)[g]
        if np.any(gtypes == int(mujoco.mjtGeom.mjGEOM_MESH)):
            raise ValueError("apply_object_overrides: scale of a mesh object geom is not supported "
                             "on mjx.Model; use tasks.lift.scale_object_host(mj_model, ...) then mjx.put_model")
        m = set_object_size(m, idx, m.geom_size[g[0]] * scale)
    if density is not None:
        b = idx.obj_body
        vol = common.box_volume(idx.obj_kind, m.geom_size[g[0]])
        ratio = density * vol / m.body_mass[b]
        m = m.replace(
            body_mass=m.body_mass.at[b].set(m.body_mass[b] * ratio),
            body_inertia=m.body_inertia.at[b].set(m.body_inertia[b] * ratio),
        )
    if friction is not None:
        m = m.replace(geom_friction=m.geom_friction.at[g, 0].set(friction))
    return m


def scale_object_host(mj_model: mujoco.MjModel, idx: SceneIndex, scale: float) -> mujoco.MjModel:
    """Host-side uniform scale of the Lift object (also mesh stand-ins); returns a copy.

    Scales the object geoms (size, rbound, aabb, mesh vertices) and its mass (constant density)
    and inertia; then call mjx.put_model on the result.
    """
    if scale <= 0:
        raise ValueError(f"scale_object_host: scale must be > 0, got {scale}")
    m = mj_model.__copy__()
    for g in idx.obj_geoms:
        m.geom_size[g] *= scale
        m.geom_rbound[g] *= scale
        m.geom_aabb[g] *= scale
        mid = int(m.geom_dataid[g])
        if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH) and mid >= 0:
            a, n = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
            m.mesh_vert[a : a + n] *= scale
    b = idx.obj_body
    m.body_mass[b] *= scale**3
    m.body_inertia[b] *= scale**5
    return m
