"""Flax checkpoint -> Torch policy: parameter conversion, baking, torch.export, files.

    python -m manimorph_jax.export --ckpt runs/<exp>/<run> --out policy.pt [--group R:T:C]

writes three files (docs/EXPORT.md):
  policy.pt             torch.export program of torch_nets.ExportedPolicy (normaliser and one
                        robot/task's morphology baked in) with policy.json and torch_nets.py
                        inside as extra files; loads with torch alone (torch.export.load)
  policy.state_dict.pt  the ActorCritic state_dict and the baked buffers (torch.load,
                        weights_only=True), for torch_nets.ActorCritic
  policy.json           metadata: network config, forward signature, morphology, the group and
                        what the robosuite adapter needs, the source run and its MJX evaluation

Library use: `state_dict_from_flax`, `network_spec`, `morphology_from_env`, `export_policy`
(from params in memory, e.g. a fresh `nets.init`), `read_checkpoint`, `export_checkpoint`.
Every export checks its own program against the Flax forward on sample inputs and records
the largest difference in the metadata ("self_check").
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import re
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import torch

from manimorph_jax import checkpoint, config, layout, ppo
from manimorph_jax.export import torch_nets
from manimorph_jax.networks import make_networks

FORMAT = "manimorph_jax.export/1"
SELF_CHECK_TOL = 1e-5
"""Largest |Torch - Flax| / max(1, max |Flax output|) the exporter accepts on its own sample
inputs (float32, CPU): 1e-5 absolute for outputs of order 1, float32 rounding beyond."""

FORWARD_DOC = (
    "forward(tokens: float32 [B, N, F] raw node tokens, object_context: float32 [B, C] the "
    "object node's context row) -> (mean [B, N, A_SLOT], log_std [B, N, A_SLOT], value [B]); "
    "act_mask [N, A_SLOT] marks the action slots that drive an actuator"
)


class ExportError(ValueError):
    """A one-line problem with an export's inputs (checkpoint, group, configuration)."""


# ----------------------------------------------------------------------------- parameters


def _path_names(path) -> list[str]:
    out = []
    for k in path:
        if isinstance(k, jax.tree_util.DictKey):
            out.append(str(k.key))
        elif isinstance(k, jax.tree_util.GetAttrKey):
            out.append(k.name)
        else:
            raise ExportError(f"unexpected parameter path entry {k!r}")
    return out


def state_dict_from_flax(params: Any) -> dict[str, torch.Tensor]:
    """{"policy": ..., "value": ...} Flax params -> torch_nets.ActorCritic state_dict.

    Dense kernels [in, out] are transposed into nn.Linear weights [out, in]; everything else
    keeps its shape (torch_nets.flax_key_to_torch names the keys).
    """
    out = {}
    for path, leaf in jax.tree_util.tree_flatten_with_path(params)[0]:
        names = _path_names(path)
        arr = np.array(jax.device_get(leaf), dtype=np.float32)  # a writable host copy
        if names[-1] == "kernel":
            arr = np.ascontiguousarray(arr.T)
        out[torch_nets.flax_key_to_torch(names)] = torch.from_numpy(arr)
    return out


def network_spec(net_cfg: Any, *, f_obs: int, f_ctx: int, num_tasks: int) -> dict[str, Any]:
    """The "network" entry of the metadata (what torch_nets.ActorCritic is built from)."""
    cfg = {"__class__": type(net_cfg).__name__, **config.to_dict(net_cfg)}
    return {"config": cfg, "family": net_cfg.family, "f_obs": int(f_obs), "f_ctx": int(f_ctx),
            "num_tasks": int(num_tasks)}


def actor_critic(params: Any, spec: dict[str, Any]) -> torch_nets.ActorCritic:
    """torch_nets.ActorCritic with the Flax params loaded (strict: every key must match)."""
    net = torch_nets.ActorCritic(spec)
    sd = state_dict_from_flax(params)
    missing, unexpected = net.load_state_dict(sd, strict=False)
    if missing or unexpected:
        raise ExportError(f"Flax params do not match the Torch mirror: missing {sorted(missing)[:4]}, "
                          f"unexpected {sorted(unexpected)[:4]}")
    for name, p in net.state_dict().items():
        if tuple(p.shape) != tuple(sd[name].shape):
            raise ExportError(f"{name}: Torch shape {tuple(p.shape)} != Flax {tuple(sd[name].shape)}")
    for p in net.parameters():
        p.requires_grad_(False)  # an inference artefact
    return net.eval()


# ----------------------------------------------------------------------------- morphology


@dataclasses.dataclass(frozen=True)
class Morphology:
    """What is baked besides the network: one world's static observation parts.

    Attributes:
      context: [N, C] static context (the object row is the default object context).
      node_mask: [N] bool.  act_mask: [N, A_SLOT] bool.  task_id: int.
      object_node: index of the object node (its context row is a forward input).
      group: {"robot", "task", "control", "variant", "env_kind"}.
      robosuite: what the robosuite adapter needs (names, node indices), None for non-MJX envs.
    """

    context: np.ndarray
    node_mask: np.ndarray
    act_mask: np.ndarray
    task_id: int
    object_node: int
    group: dict[str, Any]
    robosuite: dict[str, Any] | None = None


def robosuite_meta(env: Any) -> dict[str, Any]:
    """The names and node indices the robosuite adapter resolves in robosuite's own model.

    Args:
      env: a manimorph_jax.env.Env (an MJX group of the exported robot/task/control).
    """
    from manimorph_jax import graph as graph_lib

    m = env.scene.mj_model
    g, arm, task = env.graph, env.arm, env.task
    idx = task.idx
    name = layout.TASKS[env.task_id]
    body = lambda i: m.body(int(i)).name
    joint = lambda i: m.joint(int(i)).name
    obj: dict[str, Any] = {}
    if name == "lift":
        obj = {"body": body(idx.obj_body), "kind": idx.obj_kind,
               "geoms": [m.geom(int(i)).name for i in idx.obj_geoms]}
    elif name == "door":
        obj = {"door_body": body(idx.door_body), "handle_site": m.site(int(idx.handle_site)).name,
               "hinge_joint": joint(idx.hinge_jnt),
               "handle_joint": joint(m.dof_jntid[idx.handle_dof])}
    return {
        "env_name": name.capitalize(),
        "robot": env.robot,
        "control": env.cfg.control,
        "variant": getattr(env.scene.spec, "variant", None),
        "horizon": int(env.horizon),
        "control_freq": 20,
        "num_nodes": g.num_nodes,
        "node_names": list(g.node_names),
        "base_node": int(g.base_node),
        "joint_nodes": [int(i) for i in g.joint_nodes],
        "hand_node": int(g.hand_node),
        "object_node": int(g.object_node),
        "arm_joints": [joint(m.dof_jntid[d]) for d in arm.arm_dof],
        "gripper_joints": [joint(m.dof_jntid[d]) for d in arm.grip_dof],
        "gripper_type": arm.gripper_type,
        "n_gripper_actuators": arm.n_grip_act,
        "has_gripper": bool(g.has_gripper),
        "base_body": body(g.base_body),
        "eef_site": m.site(int(arm.eef_site)).name,
        "table_top_z": float(idx.table_top_z),
        "object": obj,
        "layout": {
            "f_obs": graph_lib.F_OBS, "f_ctx": graph_lib.F_CTX,
            "joint_cols": [graph_lib.JOINT_COLS.start, graph_lib.JOINT_COLS.stop],
            "base_cols": [graph_lib.BASE_COLS.start, graph_lib.BASE_COLS.stop],
            "hand_cols": [graph_lib.HAND_COLS.start, graph_lib.HAND_COLS.stop],
            "obj_cols": [graph_lib.OBJ_COLS.start, graph_lib.OBJ_COLS.stop],
            "ctx_obj_cols": [graph_lib.CTX_OBJ_COLS.start, graph_lib.CTX_OBJ_COLS.stop],
        },
    }


def morphology_from_env(env: Any) -> Morphology:
    """The static observation parts of an MJX env group (env.Env), nominal object context."""
    g = env.graph
    return Morphology(
        context=np.asarray(g.context, np.float32),
        node_mask=np.asarray(g.node_mask, bool),
        act_mask=np.asarray(env.act_mask, bool),
        task_id=int(env.task_id),
        object_node=int(g.object_node),
        group={"robot": env.robot, "task": layout.TASKS[env.task_id], "control": env.cfg.control,
               "variant": getattr(env.scene.spec, "variant", None), "env_kind": "mjx"},
        robosuite=robosuite_meta(env),
    )


def object_node_of(context: np.ndarray, node_mask: np.ndarray) -> int:
    """Index of the real node whose type one-hot says "object" (exactly one is required)."""
    idx = np.nonzero(node_mask & (context[:, torch_nets.OBJECT_TYPE_INDEX] > 0.5))[0]
    if idx.shape[0] != 1:
        raise ExportError(f"expected exactly one object node in the context, found {idx.shape[0]}")
    return int(idx[0])


# ----------------------------------------------------------------------------- export


def build_module(
    params: Any,
    spec: dict[str, Any],
    morph: Morphology,
    *,
    normalize: bool,
    obs_mean: np.ndarray | None = None,
    obs_std: np.ndarray | None = None,
    obs_clip: float | None = None,
) -> torch_nets.ExportedPolicy:
    """torch_nets.ExportedPolicy of these params, normaliser statistics and morphology."""
    n, f = morph.context.shape[0], spec["f_obs"]
    mean = np.zeros((n, f), np.float32) if obs_mean is None else np.asarray(obs_mean, np.float32)
    std = np.ones((n, f), np.float32) if obs_std is None else np.asarray(obs_std, np.float32)
    if normalize and (mean.shape != (n, f) or std.shape != (n, f)):
        raise ExportError(f"normaliser statistics must be [{n}, {f}], got {mean.shape} and {std.shape}")
    return torch_nets.ExportedPolicy(
        actor_critic(params, spec),
        obs_mean=torch.from_numpy(mean),
        obs_std=torch.from_numpy(std),
        obs_clip=obs_clip,
        normalize=normalize,
        context=torch.from_numpy(np.asarray(morph.context, np.float32)),
        node_mask=torch.from_numpy(np.asarray(morph.node_mask, bool)),
        act_mask=torch.from_numpy(np.asarray(morph.act_mask, bool)),
        task_id=morph.task_id,
        object_node=morph.object_node,
    ).eval()


_FORWARDS: dict[tuple, tuple[Any, Any]] = {}
REFERENCE_CHUNK = 32
"""Batch size of the compiled Flax reference (flax_reference runs any batch in chunks)."""


def _flax_forward(nets: Any, clip: float | None):
    """Jitted (params, obs, normaliser or None) -> (mean, log_std, value), one per network
    config and clip (networks of equal configs compute the same function)."""
    key = (type(nets.config).__name__, nets.config, nets.f_obs, nets.f_ctx, nets.num_tasks, clip)
    if key not in _FORWARDS:
        def forward(params, obs, normalizer):
            if normalizer is not None:
                obs = ppo.normalize_obs(obs, normalizer, clip)
            return nets.policy_apply(params, obs) + (nets.value_apply(params, obs),)

        _FORWARDS[key] = (nets, jax.jit(forward))
    return _FORWARDS[key][1]


def flax_reference(
    nets: Any, params: Any, morph: Morphology, tokens: np.ndarray, object_context: np.ndarray, *,
    normalize: bool, obs_mean=None, obs_std=None, obs_clip=None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What the trainer's Flax networks output for the exported module's inputs (the parity
    reference): the Obs the env would emit, ppo.normalize_obs with these statistics, the
    policy and value networks.

    Args:
      nets, params: the Flax networks and their params.
      morph: the baked morphology.
      tokens: [B, N, F] raw tokens.  object_context: [B, C] object rows.
      normalize, obs_mean, obs_std, obs_clip: as for export_policy.

    Returns:
      mean [B, N, A_SLOT], log_std [B, N, A_SLOT], value [B] (numpy).
    """
    b = tokens.shape[0]
    context = np.broadcast_to(morph.context, (b,) + morph.context.shape).copy()
    context[:, morph.object_node] = object_context
    node_mask = np.broadcast_to(morph.node_mask, (b,) + morph.node_mask.shape)
    obs = layout.Obs(
        tokens=jnp.asarray(tokens, jnp.float32),
        context=jnp.asarray(context, jnp.float32),
        node_mask=jnp.asarray(node_mask),
        act_mask=jnp.asarray(np.broadcast_to(morph.act_mask, (b,) + morph.act_mask.shape)),
        task_id=jnp.full((b,), morph.task_id, jnp.int32),
        robot_id=jnp.zeros((b,), jnp.int32),
    )
    normalizer = None
    if normalize:
        n, f = tokens.shape[1:]
        normalizer = ppo.init_normalizer(f, n).replace(
            mean=jnp.asarray(obs_mean, jnp.float32), std=jnp.asarray(obs_std, jnp.float32))
    fwd = _flax_forward(nets, obs_clip if normalize else None)
    # Fixed-size chunks (the last one padded by repetition): one compiled shape per network.
    outs = []
    for start in range(0, b, REFERENCE_CHUNK):
        idx = np.minimum(np.arange(start, start + REFERENCE_CHUNK), b - 1)
        chunk = jax.tree.map(lambda x: x[idx], obs)
        outs.append([np.asarray(x)[: min(REFERENCE_CHUNK, b - start)] for x in fwd(params, chunk, normalizer)])
    return tuple(np.concatenate(parts, axis=0) for parts in zip(*outs))


def _torch_outputs(fn, tokens: np.ndarray, object_context: np.ndarray):
    with torch.no_grad():
        out = fn(torch.from_numpy(np.asarray(tokens, np.float32)),
                 torch.from_numpy(np.asarray(object_context, np.float32)))
    return tuple(o.numpy() for o in out)


def _max_diff(a, b) -> float:
    return float(max(np.max(np.abs(np.asarray(x, np.float64) - np.asarray(y, np.float64)))
                     for x, y in zip(a, b)))


def sample_inputs(morph: Morphology, f_obs: int, n: int, seed: int,
                  tokens: np.ndarray | None = None,
                  object_context: np.ndarray | None = None,
                  obs_mean: np.ndarray | None = None,
                  obs_std: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Self-check inputs: given tokens/object rows (e.g. a checkpoint's) and n random ones.

    Random tokens are mean + std * z of the normaliser's statistics (mean 0, std 1 without
    them), z ~ N(0, 1) for half of them and N(0, 20^2) for the other half (the clip), on the
    graph nodes and zero elsewhere; their object row is the default one.
    """
    rng = np.random.default_rng(seed)
    shape = (n, morph.context.shape[0], f_obs)
    mean = np.zeros(shape[1:], np.float32) if obs_mean is None else np.asarray(obs_mean, np.float32)
    std = np.ones(shape[1:], np.float32) if obs_std is None else np.asarray(obs_std, np.float32)
    z = rng.normal(size=shape).astype(np.float32)
    z[n // 2:] *= 20.0  # half of them beyond any usual obs_clip
    rand = mean + std * z
    rand = np.where(morph.node_mask[None, :, None], rand, 0.0).astype(np.float32)
    obj = np.broadcast_to(morph.context[morph.object_node], (n, morph.context.shape[1]))
    if tokens is not None:
        given = np.asarray(tokens, np.float32)
        rows = (np.broadcast_to(morph.context[morph.object_node], (given.shape[0], obj.shape[1]))
                if object_context is None else np.asarray(object_context, np.float32))
        rand = np.concatenate([given, rand], axis=0)
        obj = np.concatenate([rows, obj], axis=0)
    return rand, np.ascontiguousarray(obj, dtype=np.float32)


def _versions() -> dict[str, str]:
    import flax

    return {"torch": torch.__version__, "jax": jax.__version__, "flax": flax.__version__}


def paths_for(out: str | Path) -> dict[str, Path]:
    """OUT=policy.pt -> {"program": policy.pt, "state_dict": policy.state_dict.pt, "json": policy.json}."""
    out = Path(out)
    if out.suffix not in (".pt", ".pt2"):
        raise ExportError(f"--out must end in .pt or .pt2 (got {out.name!r}); the other files take its stem")
    return {"program": out, "state_dict": out.with_suffix(".state_dict.pt"),
            "json": out.with_suffix(".json")}


def export_policy(
    out: str | Path,
    *,
    nets: Any,
    params: Any,
    morph: Morphology,
    normalize: bool,
    obs_mean: np.ndarray | None = None,
    obs_std: np.ndarray | None = None,
    obs_clip: float | None = None,
    check_tokens: np.ndarray | None = None,
    check_object_context: np.ndarray | None = None,
    check_samples: int = REFERENCE_CHUNK,
    extra_meta: dict[str, Any] | None = None,
) -> tuple[dict[str, Path], dict[str, Any]]:
    """Bakes, exports and saves a policy, after checking it against the Flax networks.

    Args:
      out: path of the program file (.pt or .pt2; see paths_for for the others).
      nets: the Flax networks (networks.make_networks) the params belong to.
      params: {"policy": ..., "value": ...}.
      morph: the baked morphology (morphology_from_env, or from a checkpoint's observation).
      normalize: whether tokens are standardised (PPOConfig.normalize_observations).
      obs_mean, obs_std: [N, F] per-slot normaliser statistics (TrainState.normalizer).
      obs_clip: clip of the normalised tokens (PPOConfig.obs_clip).
      check_tokens: [K, N, F] raw tokens to include in the self-check (e.g. the run's last).
      check_object_context: [K, C] their object rows (default: the morphology's).
      check_samples: self-check batch size: check_tokens plus random token sets up to it
        (a fixed size, so that repeated exports in one process reuse one compiled reference).
      extra_meta: merged into the metadata (source run, MJX evaluation, ...).

    Returns:
      (paths, metadata).

    Raises:
      ExportError: the params do not fit the Torch mirror, or the exported program differs
        from Flax by more than SELF_CHECK_TOL (relative to outputs beyond 1) on the samples.
    """
    paths = paths_for(out)
    spec = network_spec(nets.config, f_obs=nets.f_obs, f_ctx=nets.f_ctx, num_tasks=nets.num_tasks)
    norm = dict(normalize=normalize, obs_mean=obs_mean, obs_std=obs_std, obs_clip=obs_clip)
    module = build_module(params, spec, morph, **norm)
    stats = dict(obs_mean=obs_mean, obs_std=obs_std) if normalize else {}
    n_given = 0 if check_tokens is None else len(check_tokens)
    tokens, obj = sample_inputs(morph, nets.f_obs, max(check_samples - n_given, 1), seed=0,
                                tokens=check_tokens, object_context=check_object_context, **stats)
    batch = torch.export.Dim("batch", min=1, max=1 << 16)
    example = (torch.from_numpy(tokens[:2]), torch.from_numpy(obj[:2]))
    program = torch.export.export(module, example,
                                  dynamic_shapes={"tokens": {0: batch}, "object_context": {0: batch}})
    ref = flax_reference(nets, params, morph, tokens, obj, **norm)
    eager = _torch_outputs(module, tokens, obj)
    exported = _torch_outputs(program.module(), tokens, obj)
    scale = max(1.0, max(float(np.max(np.abs(r))) for r in ref))
    check = {"inputs": int(tokens.shape[0]), "max_abs_diff_eager": _max_diff(eager, ref),
             "max_abs_diff_exported": _max_diff(exported, ref), "max_abs_output": scale,
             "tolerance": SELF_CHECK_TOL * scale}
    if max(check["max_abs_diff_eager"], check["max_abs_diff_exported"]) > check["tolerance"]:
        raise ExportError(f"Torch differs from Flax by {check['max_abs_diff_exported']:.3g} (eager "
                          f"{check['max_abs_diff_eager']:.3g}) > {check['tolerance']:.3g} on "
                          f"{tokens.shape[0]} inputs")
    cfg = nets.config
    meta = {
        "format": FORMAT,
        "forward": FORWARD_DOC,
        "network": spec,
        "compute_dtype": "float32",
        "trained_dtype": cfg.dtype,
        "normalizer": {"enabled": bool(normalize), "clip": obs_clip},
        "morphology": {
            "num_slots": int(morph.context.shape[0]),
            "context": np.asarray(morph.context, np.float32).tolist(),
            "node_mask": np.asarray(morph.node_mask, bool).tolist(),
            "act_mask": np.asarray(morph.act_mask, bool).tolist(),
            "task_id": int(morph.task_id),
            "task": layout.TASKS[morph.task_id] if 0 <= morph.task_id < len(layout.TASKS) else None,
            "object_node": int(morph.object_node),
            "default_object_context": np.asarray(morph.context[morph.object_node], np.float32).tolist(),
        },
        "group": morph.group,
        "robosuite": morph.robosuite,
        "self_check": check,
        "versions": _versions(),
        "files": {k: p.name for k, p in paths.items()},
        **(extra_meta or {}),
    }
    text = json.dumps(meta, indent=1)
    paths["program"].parent.mkdir(parents=True, exist_ok=True)
    # Through a file object: torch warns about a path that does not end in .pt2.
    with open(paths["program"], "wb") as f:
        torch.export.save(program, f, extra_files={"config.json": text,
                                                   "torch_nets.py": inspect.getsource(torch_nets)})
    torch.save({"actor_critic": module.net.state_dict(),
                "buffers": {k: v for k, v in module.named_buffers() if not k.startswith("net.")}},
               paths["state_dict"])
    paths["json"].write_text(text + "\n")
    return paths, meta


# ----------------------------------------------------------------------------- checkpoints


@dataclasses.dataclass(frozen=True)
class CheckpointData:
    """The parts of a training checkpoint an export needs (host numpy arrays).

    Attributes:
      cfg: the run's ExperimentConfig.  run_dir: the run directory.  step: checkpoint step.
      params: {"policy": ..., "value": ...}.  obs_mean, obs_std: [N, F] normaliser statistics.
      obs: "tokens", "context", "node_mask", "act_mask", "task_id" of every world [B, ...] at
        the checkpoint (the env state the run would continue from); None for an MJX run read
        from its policy file alone (copied without checkpoints/).
      nets: the Flax networks of the run's config.
      source: the file or checkpoint directory params and normaliser were read from.
    """

    cfg: Any
    run_dir: Path
    step: int
    params: Any
    obs_mean: np.ndarray
    obs_std: np.ndarray
    obs: dict[str, np.ndarray]
    nets: Any
    source: Path | None = None


def resolve_run(path: str | Path) -> tuple[Path, int | None]:
    """A run directory or one checkpoint step directory -> (run directory, step or None)."""
    p = Path(path)
    if (p / "config.json").is_file():
        return p, None
    if p.name == "checkpoints" and (p.parent / "config.json").is_file():
        return p.parent, None
    if p.name.isdigit() and p.parent.name == "checkpoints" and (p.parent.parent / "config.json").is_file():
        return p.parent.parent, int(p.name)
    raise checkpoint.CheckpointError(
        f"{path} is neither a run directory (config.json + checkpoints/) nor a checkpoint step "
        f"directory (<run>/checkpoints/<step>)")


def _stored_name(index: int, path) -> str:
    return checkpoint._name(index, (jax.tree_util.GetAttrKey("params"),) + tuple(path))


def _policy_params(policy: Any, leaves, treedef, where: Path, family: str) -> Any:
    """The params of a policy file in the structure of the config's abstract params `leaves`."""
    if len(jax.tree_util.tree_leaves(policy)) != len(leaves):
        raise checkpoint.CheckpointError(
            f"{where} does not hold the {family} params of its config: "
            f"{len(jax.tree_util.tree_leaves(policy))} leaves, expected {len(leaves)}")
    out = []
    for path, spec in leaves:
        names, node = _path_names(path), policy
        for name in names:
            node = node.get(name) if isinstance(node, dict) else None
        got = tuple(np.shape(node)) if node is not None else "missing"
        if got != tuple(spec.shape):
            raise checkpoint.CheckpointError(
                f"{where} does not hold the {family} params of its config: {'/'.join(names)} is "
                f"{got}, expected {tuple(spec.shape)}")
        out.append(np.array(node))  # a writable copy (msgpack's arrays view the file's bytes)
    return jax.tree_util.tree_unflatten(treedef, out)


def _load_policy(policy_file: Path, leaves, treedef, family: str, f_obs: int, n: int):
    """(params in the config's structure, normaliser, iteration) of a run's policy file."""
    params, norm, iteration = checkpoint.load_policy(policy_file, ppo.init_normalizer(f_obs, n))
    return _policy_params(params, leaves, treedef, policy_file, family), norm, iteration


def _abstract_params(cfg: Any, n: int, f_obs: int, f_ctx: int):
    """(networks, flattened abstract params with paths, treedef) of a run's network config."""
    nets = make_networks(cfg.net, f_obs=f_obs, f_ctx=f_ctx, num_tasks=len(layout.TASKS))
    dummy = layout.Obs(
        tokens=jnp.zeros((1, n, f_obs)), context=jnp.zeros((1, n, f_ctx)),
        node_mask=jnp.ones((1, n), bool), act_mask=jnp.ones((1, n, layout.A_SLOT), bool),
        task_id=jnp.zeros((1,), jnp.int32), robot_id=jnp.zeros((1,), jnp.int32))
    abstract = jax.eval_shape(nets.init, jax.random.PRNGKey(0), dummy)
    leaves, treedef = jax.tree_util.tree_flatten_with_path(abstract)
    return nets, leaves, treedef


def _read_policy_only(cfg: Any, run_dir: Path, policy_file: Path) -> CheckpointData:
    """An MJX run copied without its checkpoints (config.json + policy file): no observation."""
    from manimorph_jax import graph

    nets, leaves, treedef = _abstract_params(cfg, layout.N_MAX, graph.F_OBS, graph.F_CTX)
    params, norm, iteration = _load_policy(policy_file, leaves, treedef, cfg.net.family,
                                           graph.F_OBS, layout.N_MAX)
    return CheckpointData(
        cfg=cfg, run_dir=run_dir, step=int(iteration), params=params,
        obs_mean=np.array(norm.mean, np.float32), obs_std=np.array(norm.std, np.float32),
        obs=None, nets=nets, source=policy_file)


def read_checkpoint(path: str | Path, step: int | None = None) -> CheckpointData:
    """Reads params, normaliser and observation of a checkpoint without its experiment's env.

    Params and normaliser come from the run's policy file (checkpoint.POLICY_FILE, written with
    every checkpoint, as evaluate.load_checkpoint reads it) when no step is asked for and the
    file belongs to the newest checkpoint; otherwise (a step asked for, an older run without the
    file, or a file left behind by a run stopped between the two writes) from the checkpoint.
    The observation (morphology and the export's self-check inputs) always comes from the
    checkpoint. Only those leaves are restored (orbax partial restore), so neither the trainer
    nor the MJX env is built. The params are matched leaf by leaf, by name and shape, against
    the parameter tree of the run's network config. An MJX run directory without checkpoints/
    but with its policy file (what a GPU job sends back) reads params and normaliser from that
    file, with `obs` None.

    Args:
      path: run directory (newest step) or <run>/checkpoints/<step>.
      step: a step to use instead of the newest (ignored if `path` names one).

    Raises:
      checkpoint.CheckpointError: missing/unreadable checkpoint or policy file, or one that does
        not match.
      config.ConfigError: the run's config.json is not a valid config.
    """
    import orbax.checkpoint as ocp

    run_dir, path_step = resolve_run(path)
    cfg = config.load_json(run_dir / "config.json")
    ckpt_dir = (run_dir / "checkpoints").absolute()
    requested = path_step if path_step is not None else step
    policy_file = run_dir / checkpoint.POLICY_FILE
    if not ckpt_dir.is_dir():
        if requested is None and policy_file.is_file() and cfg.env.kind == "mjx":
            return _read_policy_only(cfg, run_dir, policy_file)
        raise checkpoint.CheckpointError(
            f"no checkpoint directory {ckpt_dir}" + ("" if cfg.env.kind != "mjx" or requested is not None
                                                      else f" and no {checkpoint.POLICY_FILE}"))
    mngr = ocp.CheckpointManager(ckpt_dir, item_handlers=ocp.PyTreeCheckpointHandler())
    step = requested if requested is not None else mngr.latest_step()
    if step is None or step not in mngr.all_steps():
        raise checkpoint.CheckpointError(
            f"no checkpoint step {step} in {ckpt_dir}; steps: {list(mngr.all_steps()) or 'none'}")
    try:
        stored = dict(mngr.item_metadata(step))
    except Exception as e:  # noqa: BLE001  orbax raises many types; report one line.
        raise checkpoint.CheckpointError(f"cannot read {ckpt_dir}/{step}: {type(e).__name__}: "
                                         f"{(str(e).splitlines() or [''])[0][:200]}") from None

    def find(suffix: str) -> str:
        hits = [k for k in stored if re.fullmatch(r"\d{5}_" + suffix, k)]
        if len(hits) != 1:
            raise checkpoint.CheckpointError(f"checkpoint {ckpt_dir}/{step} has {len(hits)} leaves named *_{suffix}")
        return hits[0]

    obs_keys = {k: find(f"env_state_obs_{k}") for k in ("tokens", "context", "node_mask", "act_mask", "task_id")}
    b, n, f_obs = stored[obs_keys["tokens"]].shape
    f_ctx = stored[obs_keys["context"]].shape[-1]
    nets, leaves, treedef = _abstract_params(cfg, n, f_obs, f_ctx)
    policy = None
    if requested is None and policy_file.is_file():
        params, norm, iteration = _load_policy(policy_file, leaves, treedef, cfg.net.family, f_obs, n)
        if iteration == step:
            policy = (params, norm)
    if policy is None:
        param_keys = [_stored_name(i, p) for i, (p, _) in enumerate(leaves)]
        for key, (_, spec) in zip(param_keys, leaves):
            if key not in stored or tuple(stored[key].shape) != tuple(spec.shape):
                got = tuple(stored[key].shape) if key in stored else "missing"
                raise checkpoint.CheckpointError(
                    f"checkpoint {ckpt_dir}/{step} does not hold the {cfg.net.family} params of its "
                    f"config: {key} is {got}, expected {tuple(spec.shape)}")
        norm_keys = {k: find(f"normalizer_{k}") for k in ("mean", "std")}
    else:
        param_keys, norm_keys = [], {}
    want = param_keys + list(norm_keys.values()) + list(obs_keys.values())
    item = {k: np.zeros(stored[k].shape, stored[k].dtype) for k in want}
    args = ocp.args.PyTreeRestore(item=item, partial_restore=True,
                                  restore_args={k: ocp.RestoreArgs(restore_type=np.ndarray) for k in want})
    try:
        flat = mngr.restore(step, args=args)
    except Exception as e:  # noqa: BLE001
        raise checkpoint.CheckpointError(f"cannot restore {ckpt_dir}/{step}: {type(e).__name__}: "
                                         f"{(str(e).splitlines() or [''])[0][:200]}") from None
    finally:
        mngr.close()
    if policy is None:
        params = jax.tree_util.tree_unflatten(treedef, [np.asarray(flat[k]) for k in param_keys])
        obs_mean, obs_std = flat[norm_keys["mean"]], flat[norm_keys["std"]]
        source = ckpt_dir / str(step)
    else:
        params, obs_mean, obs_std, source = policy[0], policy[1].mean, policy[1].std, policy_file
    return CheckpointData(
        cfg=cfg, run_dir=run_dir, step=int(step), params=params,
        obs_mean=np.array(obs_mean, np.float32),  # copies, writable (see _policy_params)
        obs_std=np.array(obs_std, np.float32),
        obs={k: np.asarray(flat[v]) for k, v in obs_keys.items()},
        nets=nets, source=source,
    )


def parse_group(text: str | None, groups) -> int:
    """ROBOT:TASK:CONTROL (or None for the only group) -> index into cfg.env.groups."""
    names = [f"{g.robot}:{g.task}:{g.control}" for g in groups]
    if text is None:
        if len(groups) == 1:
            return 0
        raise ExportError(f"the run has {len(groups)} groups; pick one with --group, one of: {', '.join(names)}")
    lowered = [n.lower() for n in names]
    if text.lower() not in lowered:
        raise ExportError(f"unknown group {text!r}; valid choices: {', '.join(names)}")
    return lowered.index(text.lower())


def _check_context_matches(ckpt_ctx: np.ndarray, morph: Morphology) -> None:
    """The run's context must be the scene's, except the sampled object columns."""
    cols = morph.robosuite["layout"]["ctx_obj_cols"] if morph.robosuite else [0, 0]
    mask = np.ones_like(ckpt_ctx, bool)
    mask[morph.object_node, cols[0]:cols[1]] = False
    diff = np.abs(ckpt_ctx - morph.context)[mask]
    if diff.size and diff.max() > 1e-5:
        raise ExportError(
            f"the checkpoint's context differs from the scene's by {diff.max():.3g} (outside the "
            f"object's sampled columns): have the assets changed since training?")


def export_checkpoint(
    ckpt: str | Path, out: str | Path, *, group: str | None = None, step: int | None = None
) -> tuple[dict[str, Path], dict[str, Any]]:
    """`python -m manimorph_jax.export`: a run's checkpoint -> the three export files.

    The morphology of MJX runs comes from the group's scene (env.Env, nominal object
    context; checked against the checkpoint's observation), that of other env kinds (the
    reacher) from the checkpoint's first world of the group.
    """
    data = read_checkpoint(ckpt, step)
    cfg = data.cfg
    gi = parse_group(group, cfg.env.groups)
    g = cfg.env.groups[gi]
    world = gi * cfg.envs_per_group
    check = None
    if cfg.env.kind == "mjx":
        from manimorph_jax import env as env_lib

        env = env_lib.make_env(g.robot, g.task, env_lib.EnvConfig(
            control=g.control, horizon=cfg.env.episode_length))
        morph = morphology_from_env(env)
        if data.obs is None:  # policy file alone: self-check on 8 freshly reset worlds
            obs = jax.device_get(jax.jit(lambda k: env_lib.batch_reset(env, k, 8).obs)(jax.random.PRNGKey(0)))
            check = (np.asarray(obs.tokens), np.asarray(obs.context)[:, morph.object_node], "env reset")
        else:
            _check_context_matches(data.obs["context"][world].astype(np.float32), morph)
    else:
        ckpt_ctx = data.obs["context"][world].astype(np.float32)
        node_mask = data.obs["node_mask"][world].astype(bool)
        morph = Morphology(
            context=ckpt_ctx, node_mask=node_mask,
            act_mask=data.obs["act_mask"][world].astype(bool),
            task_id=int(data.obs["task_id"][world]),
            object_node=object_node_of(ckpt_ctx, node_mask),
            group={"robot": g.robot, "task": g.task, "control": g.control, "variant": None,
                   "env_kind": cfg.env.kind},
        )
    if check is None:
        sl = slice(world, world + min(cfg.envs_per_group, 8))
        check = (data.obs["tokens"][sl], data.obs["context"][sl, morph.object_node], "checkpoint")
    eval_path = data.run_dir / "eval_summary.json"
    extra = {
        "source": {"run_dir": str(data.run_dir), "step": data.step, "experiment": cfg.name,
                   "group_index": gi, "config": config.to_dict(cfg), "params": str(data.source),
                   "check_inputs": check[2]},
        "mjx_eval": json.loads(eval_path.read_text()) if eval_path.is_file() else None,
    }
    return export_policy(
        out, nets=data.nets, params=data.params, morph=morph,
        normalize=cfg.ppo.normalize_observations, obs_mean=data.obs_mean, obs_std=data.obs_std,
        obs_clip=cfg.ppo.obs_clip, check_tokens=check[0], check_object_context=check[1],
        extra_meta=extra)
