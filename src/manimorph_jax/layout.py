"""The padded node layout shared by the environments, the networks and PPO.

Every world's observation is a fixed-size set of node tokens so that robots with different
morphologies can be batched, stepped and fed to one network. See docs/ARCHITECTURE.md.
"""

from __future__ import annotations

import flax.struct
import jax

N_MAX = 12
"""Static node count per world (real nodes first, then padding)."""

A_SLOT = 7
"""Action slots per node: hand slots 0..5 are the OSC delta, slot 6 the gripper; joint slot 0."""

OSC_SLOTS = slice(0, 6)
GRIPPER_SLOT = 6
JOINT_SLOT = 0

NODE_TYPES = ("base", "joint", "hand", "object")
"""Node types, in the order of the one-hot in the static context."""

TASKS = ("lift", "door", "wipe")
"""Task ids: the index in this tuple is `Obs.task_id`."""

ROBOTS = ("Jaco", "IIWA", "Kinova3", "Sawyer")
"""robosuite robot names of the four paper morphologies; the index is `Obs.robot_id`."""

CONTROLS = ("osc", "jnt")


@flax.struct.dataclass
class Obs:
    """One world's observation in the padded node layout (a leading [B] or [T, B] when batched).

    Attributes:
      tokens: [N_MAX, F_OBS] per-step node features, zero in padded slots.
      context: [N_MAX, F_CTX] static per-node context, zero in padded slots.
      node_mask: [N_MAX] bool, True for real nodes.
      act_mask: [N_MAX, A_SLOT] bool, True for action slots that drive an actuator.
      task_id: [] int32 index into TASKS.
      robot_id: [] int32 index into ROBOTS.
    """

    tokens: jax.Array
    context: jax.Array
    node_mask: jax.Array
    act_mask: jax.Array
    task_id: jax.Array
    robot_id: jax.Array
