"""robosuite Wipe (environments/manipulation/wipe.py, DEFAULT_WIPE_CONFIG) in pure JAX.

The 100 dirt markers are task state (`TaskState.markers` [100, 3], `wiped` [100]), not bodies;
`reset` regenerates robosuite's random path (models/arenas/wipe_arena.py) in JAX.
Per control step, in robosuite's order (`reward()` marks the markers, 385-523):
  arm contact (any contact of an arm-link collider) or a joint within 0.1 of its limit
  -> -10 and nothing else; otherwise markers whose centre is 0..0.02 m above the tool plane and
  inside its 4 corners become wiped (+50 each, only if the scene has a contact at all),
  + 5 (1 - tanh(5 |centroid of unwiped - grip site|)) while dirt remains,
  + 0.01 if there is a contact and |F - F_bias| > 1 N (gripper contact),
  force terms on |F| of the previous step (> 60 N: -0.05 |F|; > 0.5 N with > 1 contact:
  0.01 + 0.01 |F| (+0.1 with > 50 contacts)),
  + 25.5 when everything is wiped; all times horizon / (100 * 50 + horizon * (0.01 + 25.5)).
Success: all wiped. Termination (707-739): arm contact, success or joint limit.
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
class WipeConfig:
    """robosuite DEFAULT_WIPE_CONFIG values that the reward and reset use."""

    reward_scale: float | None = 1.0
    reward_shaping: bool = True
    arm_limit_collision_penalty: float = -10.0
    wipe_contact_reward: float = 0.01
    unit_wiped_reward: float = 50.0
    excess_force_penalty_mul: float = 0.05
    distance_multiplier: float = 5.0
    distance_th_multiplier: float = 5.0
    line_width: float = 0.04
    coverage_factor: float = 0.6
    num_markers: int = common.N_MARKERS
    contact_threshold: float = 1.0
    pressure_threshold: float = 0.5
    pressure_threshold_max: float = 60.0
    early_terminations: bool = True
    marker_height: float = 0.02
    """A marker counts as wiped when its centre is within this height above the tool plane."""
    joint_limit_tolerance: float = 0.1
    horizon: int = common.HORIZON

    @property
    def task_complete_reward(self) -> float:
        return self.unit_wiped_reward * (self.wipe_contact_reward + 0.5)

    @property
    def reward_normalization_factor(self) -> float:
        return self.horizon / (
            self.num_markers * self.unit_wiped_reward
            + self.horizon * (self.wipe_contact_reward + self.task_complete_reward)
        )


def sample_marker_path(key: jax.Array, bound_x: float, bound_y: float, n: int, step: float = 0.005) -> jax.Array:
    """robosuite WipeArena's dirt path (reset_arena, sample_start_pos, sample_path_pos).

    Start uniformly in the (bound-shrunk) coverage area with a direction U(-pi, pi); each next
    marker is 5 mm further along the direction, which turns by N(0, 0.5) with probability 0.3
    and is re-turned by N(0, 0.5) until the point stays inside the bounds.

    Args:
      key: PRNG key.
      bound_x, bound_y: |x| and |y| must stay below these (table frame, m).
      n: number of markers.

    Returns:
      [n, 2] marker positions in the table frame.
    """
    k0, kx, ky, kpath = jax.random.split(key, 4)
    direction = jax.random.uniform(k0, (), minval=-jnp.pi, maxval=jnp.pi)
    start = jnp.stack(
        [
            jax.random.uniform(kx, (), minval=-bound_x, maxval=bound_x),
            jax.random.uniform(ky, (), minval=-bound_y, maxval=bound_y),
        ]
    )

    def next_pos(carry, k):
        pos, d = carry
        k_turn, k_amt, k_retry = jax.random.split(k, 3)
        d = d + jnp.where(jax.random.uniform(k_turn) > 0.7, 0.5 * jax.random.normal(k_amt), 0.0)

        def step_from(d):
            return pos + step * jnp.stack([jnp.sin(d), jnp.cos(d)])

        def outside(p):
            return (jnp.abs(p[0]) >= bound_x) | (jnp.abs(p[1]) >= bound_y)

        def body(s):
            d, _, kk = s
            kk, kn = jax.random.split(kk)
            d = d + 0.5 * jax.random.normal(kn)
            return d, step_from(d), kk

        d, new, _ = jax.lax.while_loop(lambda s: outside(s[1]), body, (d, step_from(d), k_retry))
        return (new, d), pos

    _, path = jax.lax.scan(next_pos, (start, direction), jax.random.split(kpath, n))
    return path


def active_markers(corners: jax.Array, markers: jax.Array, height: float = 0.02) -> jax.Array:
    """robosuite Wipe._get_active_markers geometry (without the ncon gate).

    Args:
      corners: [4, 3] tool corner geom positions (corner1..corner4).
      markers: [M, 3] marker centres.

    Returns:
      [M] bool: centre 0 < dist < height above the plane and inside the corner quadrilateral.
    """
    c1, c2, c3, c4 = corners[0], corners[1], corners[2], corners[3]
    v1 = (c1 - c2) / jnp.linalg.norm(c1 - c2)
    v2 = (c4 - c2) / jnp.linalg.norm(c4 - c2)

    def plane(p):
        return jnp.stack([jnp.dot(p - c2, v1), jnp.dot(p - c2, v2)], -1)

    pp = [plane(c1), plane(c2), plane(c4), plane(c3)]
    n = jnp.cross(v1, v2)
    n = n / jnp.linalg.norm(n)
    v = markers - c2
    dist = v @ n
    proj = markers - dist[:, None] * n
    p2 = jnp.stack([(proj - c2) @ v1, (proj - c2) @ v2], -1)

    def is_left(p0, p1, p):
        return (p1[0] - p0[0]) * (p[:, 1] - p0[1]) - (p[:, 0] - p0[0]) * (p1[1] - p0[1])

    inside = (
        (is_left(pp[0], pp[1], p2) < 0)
        & (is_left(pp[1], pp[2], p2) < 0)
        & (is_left(pp[2], pp[3], p2) < 0)
        & (is_left(pp[3], pp[0], p2) < 0)
    )
    return (dist > 0.0) & (dist < height) & inside


@dataclasses.dataclass(frozen=True, eq=False)
class Wipe:
    """The Wipe task bound to one scene."""

    idx: SceneIndex
    cfg: WipeConfig
    name: str = "wipe"

    observes_contacts = False
    """The observation reads no contact: its gripper-contact flag comes from the force buffer of
    TaskState (Env.observed_stages)."""

    @property
    def horizon(self) -> int:
        return self.cfg.horizon

    @property
    def bounds(self) -> tuple[float, float]:
        """|x|, |y| bounds of the dirt path in the table frame (robosuite's sampler bounds)."""
        c = self.cfg
        hx, hy = self.idx.table_half
        return hx * c.coverage_factor - c.line_width / 2, hy * c.coverage_factor - c.line_width / 2

    def sample_markers(self, key: jax.Array) -> jax.Array:
        """[num_markers, 3] a new dirt path on the table top, world frame."""
        bx, by = self.bounds
        path = sample_marker_path(key, bx, by, self.cfg.num_markers)
        xy = path + jnp.asarray(self.idx.table_xy)
        z = jnp.full((self.cfg.num_markers, 1), self.idx.table_top_z)
        return jnp.concatenate([xy, z], -1).astype(jnp.float32)

    def reset(self, key: jax.Array, mjx_model, data) -> tuple[Any, TaskState]:
        """New dirt path, nothing wiped, force buffers zero. `data` is unchanged."""
        del mjx_model
        return data, common.initial_state(self.sample_markers(key))

    # ---------------------------------------------------------------- per step
    def unsafe(self, data) -> tuple[jax.Array, jax.Array]:
        """(arm contact, joint limit) as robosuite's check_contact(robot_model) / check_q_limits."""
        arm = common.check_contact(data, self.idx.arm_geoms, None)
        qlim = common.q_limits_hit(data.qpos, self.idx, self.cfg.joint_limit_tolerance)
        return arm, qlim

    def mark_wiped(self, mjx_model, data, tstate: TaskState) -> TaskState:
        """Marks the markers under the tool as wiped (robosuite does this inside reward())."""
        del mjx_model
        arm, qlim = self.unsafe(data)
        gate = (common.n_contacts(data) > 0) & ~arm & ~qlim
        return self.mark_wiped_gated(data.geom_xpos[self.idx.corner_geoms], gate, tstate)

    def mark_wiped_gated(self, corners: jax.Array, gate: jax.Array, tstate: TaskState) -> TaskState:
        """Wiping given the tool corners [4, 3] and the gate (some contact, no arm contact, no
        joint limit): the new markers join `wiped`, their count goes to `n_new`."""
        act = active_markers(corners, tstate.markers, self.cfg.marker_height) & gate
        new = act & ~tstate.wiped
        return tstate.replace(wiped=tstate.wiped | new, n_new=jnp.sum(new).astype(jnp.int32))

    def read_force(self, data) -> jax.Array:
        """[3] the gripper force sensor (robosuite `ee_force`), zeros if the scene has none."""
        a = self.idx.force_adr
        if a < 0:
            return jnp.zeros(3, jnp.float32)
        return data.sensordata[a : a + 3].astype(jnp.float32)

    def update_forces(self, tstate: TaskState, force_now: jax.Array) -> TaskState:
        """Shifts the force buffer and sets the bias after the first step (robosuite _post_action)."""
        bias = jnp.where(
            jnp.all(tstate.ee_force_bias == 0) & (tstate.steps >= 1), tstate.ee_force, tstate.ee_force_bias
        )
        return tstate.replace(
            ee_force_last=tstate.ee_force, ee_force=force_now, ee_force_bias=bias, steps=tstate.steps + 1
        )

    def after_step(self, mjx_model, data, tstate: TaskState) -> TaskState:
        """Once per control step, after physics: force buffers, then wiping."""
        tstate = self.update_forces(tstate, self.read_force(data))
        return self.mark_wiped(mjx_model, data, tstate)

    def wipe_info(self, data, tstate: TaskState) -> tuple[jax.Array, jax.Array, jax.Array]:
        """robosuite _get_wipe_information: (radius, centroid [3], centroid - grip site [3])."""
        keep = ~tstate.wiped
        n = jnp.sum(keep)
        w = keep.astype(jnp.float32)[:, None]
        centroid = jnp.sum(tstate.markers * w, 0) / jnp.maximum(1, n)
        centroid = jnp.where(n > 0, centroid, 0.0)
        rel = jnp.where(n > 0, centroid - data.site_xpos[self.idx.grip_site], 0.0)
        radius = jnp.max(jnp.where(keep, jnp.linalg.norm(tstate.markers - centroid, axis=-1), 0.0))
        return radius, centroid, rel

    def reward_terms(self, mjx_model, data, tstate: TaskState) -> dict[str, jax.Array]:
        """Raw terms of robosuite's Wipe reward (call after `after_step`)."""
        del mjx_model
        c = self.cfg
        arm, qlim = self.unsafe(data)
        ncon = common.n_contacts(data)
        _, _, rel = self.wipe_info(data, tstate)
        dist = jnp.linalg.norm(rel)
        grip_contact = jnp.linalg.norm(tstate.ee_force - tstate.ee_force_bias) > c.contact_threshold
        return {
            "arm_contact": arm.astype(jnp.float32),
            "joint_limit": qlim.astype(jnp.float32),
            "n_new": tstate.n_new.astype(jnp.float32),
            "n_unwiped": jnp.sum(~tstate.wiped).astype(jnp.float32),
            "centroid_dist": dist,
            "reach": c.distance_multiplier * (1.0 - jnp.tanh(c.distance_th_multiplier * dist)),
            "gripper_contact": grip_contact.astype(jnp.float32),
            "ncon": ncon.astype(jnp.float32),
            "force": jnp.linalg.norm(tstate.ee_force_last),
            "success": jnp.all(tstate.wiped).astype(jnp.float32),
        }

    def reward(self, terms: dict[str, jax.Array]) -> jax.Array:
        """robosuite Wipe.reward from the raw terms."""
        c = self.cfg
        unsafe = (terms["arm_contact"] > 0) | (terms["joint_limit"] > 0)
        f, ncon = terms["force"], terms["ncon"]
        r = jnp.zeros(())
        if c.reward_shaping:
            r = r + c.unit_wiped_reward * terms["n_new"]
            r = r + jnp.where(terms["n_unwiped"] > 0, terms["reach"], 0.0)
            r = r + jnp.where((ncon > 0) & (terms["gripper_contact"] > 0), c.wipe_contact_reward, 0.0)
            press = c.wipe_contact_reward + 0.01 * f + jnp.where(ncon > 50, 10.0 * c.wipe_contact_reward, 0.0)
            r = r + jnp.where(
                f > c.pressure_threshold_max,
                -c.excess_force_penalty_mul * f,
                jnp.where((f > c.pressure_threshold) & (ncon > 1), press, 0.0),
            )
        r = r + jnp.where(terms["success"] > 0, c.task_complete_reward, 0.0)
        penalty = c.arm_limit_collision_penalty if c.reward_shaping else 0.0
        r = jnp.where(unsafe, penalty, r)
        if c.reward_scale:
            r = r * (c.reward_scale * c.reward_normalization_factor)
        return jnp.asarray(r, jnp.float32)

    def success(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        del mjx_model, data
        return jnp.all(tstate.wiped)

    def terminated(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        """Early termination: arm contact, all wiped, or a joint limit (if early_terminations)."""
        del mjx_model
        if not self.cfg.early_terminations:
            return jnp.zeros((), bool)
        arm, qlim = self.unsafe(data)
        return arm | qlim | jnp.all(tstate.wiped)

    # ---------------------------------------------------------------- features
    def object_features(self, mjx_model, data, tstate: TaskState) -> jax.Array:
        """[F_OBJ] dirt centroid as the object; extras: fraction wiped, radius, gripper contact."""
        del mjx_model
        radius, centroid, _ = self.wipe_info(data, tstate)
        frac = jnp.mean(tstate.wiped.astype(jnp.float32))
        contact = jnp.linalg.norm(tstate.ee_force - tstate.ee_force_bias) > self.cfg.contact_threshold
        z3 = jnp.zeros(3)
        extras = jnp.stack([frac, radius, contact.astype(jnp.float32), 0.0])
        return common.object_features(data, self.idx, centroid, jnp.array([1.0, 0.0, 0.0, 0.0]), z3, z3, extras)

    def object_context(self, scene, mjx_model=None) -> np.ndarray:
        """[F_OBJ_CTX] dirt one-hot, marker half sizes (r, r, 1 mm), 0 mass, table friction."""
        src = scene.mj_model if mjx_model is None else mjx_model
        xp = np if mjx_model is None else jnp
        onehot = np.eye(len(common.OBJECT_KINDS), dtype=np.float32)[common.OBJECT_KINDS.index("dirt")]
        r = self.cfg.line_width / 2
        fr = src.geom_friction[self.idx.table_geom][0]
        vals = xp.stack([xp.asarray(v, dtype=xp.float32) for v in (r, r, 0.001, 0.0, fr, 0.0, 0.0)])
        return xp.concatenate([xp.asarray(onehot), vals]).astype(xp.float32)
