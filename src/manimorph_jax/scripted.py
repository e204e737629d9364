"""Scripted policies in the padded action layout, pure JAX: known policies to test evaluators.

    action = lift_policy(params, obs)          # [B, N_MAX, A_SLOT] from the observation alone
    action = zero_policy(params, obs)          # all zeros

Both take `(params, obs)` so that they fit the evaluator's `policy(params, obs, key)` slot (see
`manimorph_jax.evaluate.scripted_policy`), and `lift_policy` with `LiftParams(gain=0)` is
exactly the zero policy: one compiled program evaluates both.

The Lift policy is a stateless pick-and-lift in OSC_POSE space built from the observed node
tokens only (no simulator state): the object node's features hold the object position minus
the grip-site position in the robot base frame (the OSC goal frame; all four robots' base frames
are aligned with it) and robosuite's grasp flag. Per step, from d = object - grip site:
  - not above the object (|d_xy| > xy_tol): go to `hover` above it, gripper open;
  - above it: descend onto it (d), gripper open until |d| < close_dist, then closing;
  - grasped (both finger-pad groups touch the object): move up by `lift` per step, closing.
The position delta is divided by robosuite's OSC output range (0.05 m at action 1) and clipped
to [-1, 1]; the rotation slots are 0 (hold the orientation), the gripper slot is +-1
(robosuite: +1 closes). Nodes are found from the static context's node-type one-hot.
"""

from __future__ import annotations

import flax.struct
import jax
import jax.numpy as jnp

from manimorph_jax import controllers as ctl
from manimorph_jax import graph as graph_lib
from manimorph_jax.layout import A_SLOT, GRIPPER_SLOT, N_MAX, Obs

_OBJ = graph_lib.OBJ_COLS.start
OBJ_REL = slice(_OBJ, _OBJ + 3)
"""Token columns of the object position minus the grip-site position (base frame)."""
OBJ_GRASP = _OBJ + 16
"""Token column of Lift's grasp flag (tasks.F_OBJ extras[0])."""


@flax.struct.dataclass
class LiftParams:
    """Parameters of the scripted Lift policy (traced: one compile for every value).

    Attributes:
      gain: multiplies the whole action (0: the zero policy); [] or one per world [B].
      hover: height above the object to approach from (m).
      xy_tol: horizontal distance under which the gripper descends (m).
      close_dist: distance grip site - object centre under which the gripper closes (m).
      lift: upward step once grasped (m per control step, before the OSC scale).
      z_offset: grip-site target above the object centre while grasping (m).
    """

    gain: jax.Array = 1.0
    hover: jax.Array = 0.06
    xy_tol: jax.Array = 0.012
    close_dist: jax.Array = 0.012
    lift: jax.Array = 0.05
    z_offset: jax.Array = 0.0


def _node_index(obs: Obs, node_type: int) -> jax.Array:
    """[...] index of the first node of `node_type` (from the context one-hot)."""
    return jnp.argmax(obs.context[..., node_type] > 0.5, axis=-1)


def _take_node(x: jax.Array, index: jax.Array) -> jax.Array:
    """x [..., N, F], index [...] -> [..., F]."""
    return jnp.take_along_axis(x, index[..., None, None], axis=-2)[..., 0, :]


def lift_action(params: LiftParams, rel: jax.Array, grasped: jax.Array) -> jax.Array:
    """The scripted OSC action from the object offset.

    Args:
      params: LiftParams.
      rel: [..., 3] object position minus grip-site position (base frame, m).
      grasped: [...] bool, robosuite's grasp check.

    Returns:
      [..., 7] robosuite-native OSC_POSE action (dx, dy, dz, dax, day, daz, gripper).
    """
    rel = rel + jnp.asarray([0.0, 0.0, 1.0], rel.dtype) * params.z_offset
    dxy = jnp.linalg.norm(rel[..., :2], axis=-1)
    above = dxy < params.xy_tol
    up = jnp.asarray([0.0, 0.0, 1.0], rel.dtype)
    approach = rel + up * params.hover
    delta = jnp.where(above[..., None], rel, approach)
    delta = jnp.where(grasped[..., None], rel * jnp.asarray([1.0, 1.0, 0.0]) + up * params.lift,
                      delta)
    close = grasped | (above & (jnp.linalg.norm(rel, axis=-1) < params.close_dist))
    pos = jnp.clip(delta / ctl.OSC_OUTPUT_MAX[0], -1.0, 1.0)
    grip = jnp.where(close, 1.0, -1.0)[..., None]
    rot = jnp.zeros(rel.shape[:-1] + (3,), rel.dtype)
    gain = jnp.expand_dims(jnp.asarray(params.gain, rel.dtype), -1)
    return gain * jnp.concatenate([pos, rot, grip.astype(rel.dtype)], axis=-1)


def lift_policy(params: LiftParams, obs: Obs) -> jax.Array:
    """Scripted pick-and-lift for OSC worlds.

    Args:
      params: LiftParams.
      obs: Obs with any leading batch shape [...].

    Returns:
      [..., N_MAX, A_SLOT] action: slots 0..5 and 6 of the hand node, zeros elsewhere.
    """
    hand = _node_index(obs, graph_lib.HAND)
    obj = _node_index(obs, graph_lib.OBJECT)
    tok = _take_node(obs.tokens, obj)
    native = lift_action(params, tok[..., OBJ_REL], tok[..., OBJ_GRASP] > 0.5)
    row = jnp.zeros(native.shape[:-1] + (A_SLOT,), native.dtype)
    row = row.at[..., 0:6].set(native[..., :6]).at[..., GRIPPER_SLOT].set(native[..., 6])
    onehot = jax.nn.one_hot(hand, N_MAX, dtype=native.dtype)  # [..., N]
    action = onehot[..., None] * row[..., None, :]
    return jnp.where(obs.act_mask, action, 0.0)


def zero_policy(params, obs: Obs) -> jax.Array:
    """All-zero action (the arm holds its pose, the gripper ramp stays)."""
    del params
    return jnp.zeros(obs.act_mask.shape, jnp.float32)


__all__ = ["LiftParams", "lift_action", "lift_policy", "zero_policy"]
