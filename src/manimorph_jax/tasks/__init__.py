"""robosuite's Lift, Door and Wipe as pure JAX task functions over MJX (see docs/TASKS.md).

    task = make_task("lift", scene)                      # scene from manimorph_jax.scenes.load_scene
    data, tstate = task.reset(key, mjx_model, data)      # then mjx.forward (the env does)
    tstate = task.after_step(mjx_model, data, tstate)    # once per control step, after physics
    terms = task.reward_terms(mjx_model, data, tstate)   # raw named terms
    r = task.reward(terms)                               # robosuite's combination and scale
    task.success(...), task.terminated(...), task.object_features(...) [F_OBJ]
    task.object_context(scene) [F_OBJ_CTX], task.horizon == 500

Extras: `task.randomize_model(key, mjx_model)` (Lift: cube size; Door: door placement) for
per-world models, and `apply_object_overrides` (Lift density / friction / scale).
"""

from __future__ import annotations

from typing import Any, Union

from manimorph_jax.tasks.common import F_OBJ, F_OBJ_CTX, HORIZON, N_MARKERS, OBJECT_KINDS, TaskState, resolve_indices
from manimorph_jax.tasks.door import Door, DoorConfig
from manimorph_jax.tasks.lift import Lift, LiftConfig, apply_object_overrides, scale_object_host, set_object_size
from manimorph_jax.tasks.wipe import Wipe, WipeConfig

TASK_NAMES = ("lift", "door", "wipe")
"""Task names, in manimorph_jax.layout.TASKS order."""

Task = Union[Lift, Door, Wipe]
_CLASSES = {"lift": (Lift, LiftConfig), "door": (Door, DoorConfig), "wipe": (Wipe, WipeConfig)}


def make_task(name: str, scene: Any, cfg: Any = None) -> Task:
    """Builds a task bound to a scene.

    Args:
      name: one of TASK_NAMES (case-insensitive).
      scene: a scenes.Scene (needs `mj_model`; `spec` fields are used when present).
      cfg: the task's config dataclass (LiftConfig / DoorConfig / WipeConfig), None for defaults.

    Returns:
      The task object (static, usable inside jit/vmap through its pure methods).
    """
    key = str(name).lower()
    if key not in _CLASSES:
        raise ValueError(f"make_task: unknown task '{name}'; valid: {', '.join(TASK_NAMES)}")
    cls, cfg_cls = _CLASSES[key]
    if cfg is None:
        cfg = cfg_cls()
    elif not isinstance(cfg, cfg_cls):
        raise ValueError(f"make_task: task '{key}' needs a {cfg_cls.__name__}, got {type(cfg).__name__}")
    return cls(resolve_indices(scene, key), cfg)


__all__ = [
    "TASK_NAMES",
    "F_OBJ",
    "F_OBJ_CTX",
    "HORIZON",
    "N_MARKERS",
    "OBJECT_KINDS",
    "Task",
    "TaskState",
    "make_task",
    "Lift",
    "LiftConfig",
    "Door",
    "DoorConfig",
    "Wipe",
    "WipeConfig",
    "apply_object_overrides",
    "scale_object_host",
    "set_object_size",
]
