"""Orbax checkpoints of the whole TrainState (params, optimiser, normaliser, env, RNG, step).

The TrainState is stored as a flat dict of its leaves, named by their position and tree path,
so that any pytree (flax structs, mjx.Data, brax running statistics) round-trips; restoring
needs the abstract TrainState of the same experiment (`TrainFns.abstract_state()`), whose
shardings place the restored arrays. Typed PRNG keys are stored as their raw key data.
A missing or unreadable checkpoint raises `CheckpointError` with a one-line message.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import jax
import orbax.checkpoint as ocp


class CheckpointError(RuntimeError):
    """A missing, incompatible or corrupt checkpoint (the message is one line)."""


def _name(index: int, path) -> str:
    return f"{index:05d}_" + re.sub(r"[^A-Za-z0-9]+", "_", jax.tree_util.keystr(path)).strip("_")


def _is_key(x) -> bool:
    return jax.dtypes.issubdtype(x.dtype, jax.dtypes.prng_key)


def _flatten(state: Any) -> dict[str, Any]:
    # Orbax cannot store zero-size arrays (mjx.Data.act of a model without activations):
    # they carry no data and are rebuilt from the template's shape on restore.
    leaves = jax.tree_util.tree_flatten_with_path(state)[0]
    return {
        _name(i, path): jax.random.key_data(x) if _is_key(x) else x
        for i, (path, x) in enumerate(leaves)
        if _is_key(x) or x.size > 0
    }


def _abstract_flat(template: Any) -> dict[str, Any]:
    out = {}
    for i, (path, x) in enumerate(jax.tree_util.tree_flatten_with_path(template)[0]):
        if _is_key(x):
            data = jax.eval_shape(jax.random.key_data, x)
            x = jax.ShapeDtypeStruct(data.shape, data.dtype, sharding=getattr(x, "sharding", None))
        out[_name(i, path)] = x
    return out


def manager(directory: str | Path, keep: int) -> ocp.CheckpointManager:
    """A synchronous CheckpointManager in `directory` keeping the newest `keep` steps."""
    options = ocp.CheckpointManagerOptions(
        max_to_keep=keep, create=True, enable_async_checkpointing=False
    )
    return ocp.CheckpointManager(Path(directory).absolute(), options=options)


def save(mngr: ocp.CheckpointManager, step: int, state: Any) -> None:
    """Saves `state` as checkpoint `step` (blocking until it is on disk)."""
    mngr.save(step, args=ocp.args.StandardSave(_flatten(state)), force=True)
    mngr.wait_until_finished()


def latest_step(directory: str | Path) -> int | None:
    """The newest checkpoint step in `directory`, or None."""
    directory = Path(directory)
    if not directory.is_dir():
        return None
    return ocp.CheckpointManager(directory.absolute()).latest_step()


def restore(directory: str | Path, template: Any, step: int | None = None) -> tuple[Any, int]:
    """Restores checkpoint `step` (default: the newest) into the structure of `template`.

    Args:
      directory: the checkpoint directory (runs/<exp>/<run>/checkpoints).
      template: an abstract or concrete TrainState of the same experiment.
      step: which step; None for the newest.

    Returns:
      (state, step).

    Raises:
      CheckpointError: no checkpoint, or it cannot be read into `template`.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise CheckpointError(f"no checkpoint directory {directory}")
    mngr = ocp.CheckpointManager(directory.absolute())
    step = mngr.latest_step() if step is None else step
    if step is None:
        raise CheckpointError(f"no checkpoint in {directory}")
    abstract = _abstract_flat(template)
    empty = {k: v for k, v in abstract.items() if v.size == 0}
    stored = {k: v for k, v in abstract.items() if k not in empty}
    try:
        flat = mngr.restore(step, args=ocp.args.StandardRestore(stored))
    except Exception as e:  # noqa: BLE001  Orbax raises many types; report one line.
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise CheckpointError(
            f"cannot restore checkpoint {directory}/{step}: {type(e).__name__}: {first}"
        ) from None
    if set(flat) != set(stored):
        raise CheckpointError(f"checkpoint {directory}/{step} does not match this experiment's state")
    flat = dict(flat)
    for k, spec in empty.items():
        flat[k] = jax.numpy.zeros(spec.shape, spec.dtype, device=spec.sharding)
    leaves, treedef = jax.tree_util.tree_flatten(template)
    restored = []
    for (name, spec), x in zip(abstract.items(), leaves):
        value = flat[name]
        if tuple(value.shape) != tuple(spec.shape) or value.dtype != spec.dtype:
            raise CheckpointError(
                f"checkpoint {directory}/{step}: {name} has {value.dtype}{list(value.shape)}, "
                f"expected {spec.dtype}{list(spec.shape)}"
            )
        if _is_key(x):
            # A key dtype carries its PRNG implementation (templates may be abstract).
            value = jax.random.wrap_key_data(value, impl=getattr(x.dtype, "_impl", None))
        restored.append(value)
    return jax.tree_util.tree_unflatten(treedef, restored), step


POLICY_FILE = "policy.msgpack"
"""The run directory's policy-only file: parameters and observation normaliser (small, portable)."""


def save_policy(path: str | Path, state: Any) -> None:
    """Writes the policy part of a TrainState (params, normaliser, iteration) as one msgpack file.

    The full checkpoint also holds every world's simulator state (tens of MB at thousands of
    worlds); evaluation, export and sim-to-sim transfer need only this file and config.json.
    Written to a temporary name first, so a reader never sees a partial file.
    """
    from flax import serialization

    tree = {
        "params": state.params,
        "normalizer": serialization.to_state_dict(state.normalizer),
        "iteration": state.iteration,
    }
    data = serialization.msgpack_serialize(jax.tree.map(lambda x: jax.device_get(x), tree))
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)


def load_policy(path: str | Path, normalizer_template: Any) -> tuple[Any, Any, int]:
    """Reads a file written by `save_policy`.

    Args:
      path: the policy file (or a run directory holding POLICY_FILE).
      normalizer_template: a normaliser of the same experiment (ppo.init_normalizer(f_obs)).

    Returns:
      (params, normalizer, iteration).

    Raises:
      CheckpointError: missing or unreadable file (one line).
    """
    from flax import serialization

    path = Path(path)
    if path.is_dir():
        path = path / POLICY_FILE
    if not path.is_file():
        raise CheckpointError(f"no policy file {path} (written by training at every checkpoint)")
    try:
        tree = serialization.msgpack_restore(path.read_bytes())
        normalizer = serialization.from_state_dict(normalizer_template, tree["normalizer"])
        return tree["params"], normalizer, int(tree["iteration"])
    except Exception as e:  # noqa: BLE001  msgpack/flax raise many types; report one line.
        first = (str(e).strip().splitlines() or [""])[0][:200]
        raise CheckpointError(f"cannot read policy file {path}: {type(e).__name__}: {first}") from None
