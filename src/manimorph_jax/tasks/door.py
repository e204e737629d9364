"""robosuite Door (environments/manipulation/door.py, use_latch=True) in pure JAX.

Reward (door.py 219-266, shaped): 1 if opened, else 0.25 (1 - tanh(10 |handle - grip site|))
+ clip(0.25 |q_handle| / (pi/2), -0.25, 0.25), times reward_scale. Success (425-433): hinge > 0.3.
The door's placement is a model field in robosuite (body_pos/body_quat of the door root set at
every reset): `randomize_model` samples it for a per-world model; `reset` zeroes the door joints.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from manimorph_jax.tasks import common
from manimorph_jax.tasks.common import SceneIndex, TaskState


@dataclasses.dataclass(frozen=True, kw_only=True)
class DoorConfig:
    """Door settings (robosuite defaults).

    Attributes:
      reward_scale: robosuite reward_scale (None: unnormalised).
      reward_shaping: dense reward if True.
      x_range, y_range: UniformRandomSampler ranges of the door root around the table offset.
      rotation: yaw range of the door root (rad).
      table_offset: robosuite Door table_offset (the sampler's reference position).
      bottom_offset: the door object's bottom_offset z (its bottom_site, -0.3 m).
      horizon: episode length (control steps).
    """

    reward_scale: float | None = 1.0
    reward_shaping: bool = True
    x_range: tuple[float, float] = (0.07, 0.09)
    y_range: tuple[float, float] = (-0.01, 0.01)
    rotation: tuple[float, float] = (-np.pi / 2.0 - 0.25, -np.pi / 2.0)
    table_offset: tuple[float, float, float] = (-0.2, -0.35, 0.8)
    bottom_offset: float = -0.3
    horizon: int = common.HORIZON


@dataclasses.dataclass(frozen=True, eq=False)
class Door:
    """The Door task bound to one scene."""

    idx: SceneIndex
    cfg: DoorConfig
    name: str = "door"

    @property
    def horizon(self) -> int:
        return self.cfg.horizon

    model_fields = ("body_pos", "body_quat")
    """mjx.Model fields `randomize_model` changes (the door root's pose)."""
    model_changes_context = False
    observes_contacts = False
    """The observation reads no contact, only joints and frames (Env.observed_stages)."""

    def reset(self, key: jax.Array, mjx_model, data) -> tuple[Any, TaskState]:
        """Closes and latches the door (hinge and handle qpos/qvel = 0, robosuite's initial state).

        The door's pose is a model field: see `randomize_model`.
        """
        del key, mjx_model
        i = self.idx
        qpos = data.qpos.at[i.hinge_qpos].set(0.0).at[i.handle_qpos].set(0.0)
        qvel = data.qvel.at[i.hinge_dof].set(0.0).at[i.handle_dof].set(0.0)
        return data.replace(qpos=qpos, qvel=qvel), common.initial_state()

    def sample_placement(self, key: jax.Array) -> tuple[jax.Array, jax.Array]:
        """robosuite's door sampler: root position [3] and quaternion [4] (w, x, y, z)."""
        kx, ky, kr = jax.random.split(key, 3)
        c = self.cfg
        x = jax.random.uniform(kx, (), minval=c.x_range[0], maxval=c.x_range[1]) + c.table_offset[0]
        y = jax.random.uniform(ky, (), minval=c.y_range[0], maxval=c.y_range[1]) + c.table_offset[1]
        z = jnp.asarray(c.table_offset[2] - c.bottom_offset)
        a = jax.random.uniform(kr, (), minval=min(c.rotation), maxval=max(c.rotation))
        return jnp.stack([x, y, z]), common.yaw_quat(a)

    def place(self, mjx_model, pos: jax.Array, quat: jax.Array):
        """Sets the door root body pose in the model (what robosuite does at every reset)."""
        b = self.idx.door_root
        return mjx_model.replace(
            body_pos=mjx_model.body_pos.at[b].set(pos), body_quat=mjx_model.body_quat.at[b].set(quat)
        )

    def randomize_model(self, key: jax.Array, mjx_model):
        """A per-world model with the door placed by robosuite's sampler."""
        pos, quat = self.sample_placement(key)
        return self.place(mjx_model, pos, quat)

    def after_step(self, mjx_model, data, tstate: TaskState) -> TaskState:
        del mjx_model, data
        return tstate.replace(steps=tstate.steps + 1)

    def reward_terms(self, mjx_model, data, tstate: TaskState) -> dict[str, jax.Array]:
        """Raw terms: handle_dist, reach, latch (rotation term), hinge, success."""
        del mjx_model, tstate
        i = self.idx
        dist = jnp.linalg.norm(data.site_xpos[i.handle_site] - data.site_xpos[i.grip_site])
        q_handle = data.qpos[i.handle_qpos]
        return {
            "handle_dist": dist,
            "reach": 0.25 * (1.0 - jnp.tanh(10.0 * dist)),
            "latch": jnp.clip(0.25 * jnp.abs(q_handle / (0.5 * jnp.pi)), -0.25, 0.25),
            "hinge": data.qpos[i.hinge_qpos],
            "success": self._opened(data).astype(jnp.float32),
        }

    def reward(self, terms: dict[str, jax.Array]) -> jax.Array:
        """robosuite Door.reward from the raw terms."""
        shaped = terms["reach"] + terms["latch"] if self.cfg.reward_shaping else 0.0
        r = jnp.where(terms["success"] > 0, 1.0, shaped)
        if self.cfg.reward_scale is not None:
            r = r * self.cfg.reward_scale
        return jnp.asarray(r, jnp.float32)

    def _opened(self, data) -> jax.Array:
        return data.qpos[self.idx.hinge_qpos] > 0.3

    def success(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        del mjx_model, tstate
        return self._opened(data)

    def terminated(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        del mjx_model, data, tstate
        return jnp.zeros((), bool)

    def object_features(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        """[F_OBJ] handle position, door orientation; extras: hinge q/qd, handle q/qd.

        The linear/angular velocity slots carry the handle's velocity from the two joint rates
        (door about the hinge axis, handle about the latch axis) only through the extras; the
        velocity slots are zero.
        """
        del mjx_model, tstate
        i = self.idx
        z3 = jnp.zeros(3)
        extras = jnp.stack(
            [data.qpos[i.hinge_qpos], data.qvel[i.hinge_dof], data.qpos[i.handle_qpos], data.qvel[i.handle_dof]]
        )
        return common.object_features(
            data, i, data.site_xpos[i.handle_site], data.xquat[i.door_body], z3, z3, extras
        )

    def object_context(self, scene, mjx_model=None) -> np.ndarray:
        """[F_OBJ_CTX] door one-hot, panel half sizes, door mass, panel friction, hinge damping/frictionloss."""
        src = scene.mj_model if mjx_model is None else mjx_model
        xp = np if mjx_model is None else jnp
        i = self.idx
        onehot = np.eye(len(common.OBJECT_KINDS), dtype=np.float32)[common.OBJECT_KINDS.index("door")]
        vals = [
            *[src.geom_size[i.panel_geom][k] for k in range(3)],
            src.body_mass[i.door_body],
            src.geom_friction[i.panel_geom][0],
            src.dof_damping[i.hinge_dof],
            src.dof_frictionloss[i.hinge_dof],
        ]
        return xp.concatenate([xp.asarray(onehot), xp.stack([xp.asarray(v, dtype=xp.float32) for v in vals])]).astype(
            xp.float32
        )
