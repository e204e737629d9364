"""make_networks: the policy and value networks of one family behind one small interface."""

from __future__ import annotations

import dataclasses
from typing import Any, Union

import flax.linen as nn
import jax
import jax.numpy as jnp

from manimorph_jax.layout import A_SLOT, NODE_TYPES, Obs
from manimorph_jax.networks import common
from manimorph_jax.networks.configs import (
    CONFIG_CLASSES,
    ManiMorphConfig,
    MetaMorphConfig,
    ModuMorphConfig,
)
from manimorph_jax.networks.manimorph import ManiMorphTrunk
from manimorph_jax.networks.metamorph import MetaMorphTrunk
from manimorph_jax.networks.modumorph import ModuMorphTrunk

NetworkConfig = Union[ManiMorphConfig, MetaMorphConfig, ModuMorphConfig]
Params = dict[str, Any]
Cache = dict[str, Any]
"""Context-only tensors of a batch of worlds (generated weights, FiLM gamma/beta, ...)."""

_TRUNKS = {
    ManiMorphConfig: ManiMorphTrunk,
    MetaMorphConfig: MetaMorphTrunk,
    ModuMorphConfig: ModuMorphTrunk,
}


class PolicyNetwork(nn.Module):
    """Per-node action means and a state-independent learnable log-std.

    Attributes:
      cfg: a family config.
      f_obs: token features F.
      f_ctx: context features C.
      num_tasks: number of task ids.
    """

    cfg: NetworkConfig
    f_obs: int
    f_ctx: int
    num_tasks: int

    @nn.compact
    def __call__(self, obs: Obs, cache: Cache | None = None, return_cache: bool = False,
                 shared: bool = False) -> Any:
        """Obs ([..., N, ...]) -> mean, log_std: [..., N, A_SLOT] each (log_std broadcast).

        With return_cache=True returns the morphology cache instead (see Networks.policy_cache);
        shared: see Networks.policy_apply.
        """
        common.check_obs(obs, self.f_obs, self.f_ctx, self.cfg.max_nodes)
        trunk = _TRUNKS[type(self.cfg)](
            self.cfg, self.f_obs, self.f_ctx, self.num_tasks, A_SLOT, name="trunk"
        )
        log_std = self.param(
            "log_std", nn.initializers.constant(self.cfg.init_log_std), (A_SLOT,), jnp.float32
        )
        if return_cache:
            return trunk(obs, return_cache=True)
        mean, _ = trunk(obs, cache, shared=shared)
        mean = mean[..., : obs.node_mask.shape[-1], :]
        return mean, jnp.broadcast_to(log_std, mean.shape)


class ValueNetwork(nn.Module):
    """Value = masked mean of per-node values over the graph nodes (MetaMorph's critic)."""

    cfg: NetworkConfig
    f_obs: int
    f_ctx: int
    num_tasks: int

    @nn.compact
    def __call__(self, obs: Obs, cache: Cache | None = None, return_cache: bool = False,
                 shared: bool = False) -> Any:
        """Obs ([..., N, ...]) -> value [...] (or the morphology cache with return_cache)."""
        common.check_obs(obs, self.f_obs, self.f_ctx, self.cfg.max_nodes)
        trunk = _TRUNKS[type(self.cfg)](
            self.cfg, self.f_obs, self.f_ctx, self.num_tasks, 1, name="trunk"
        )
        if return_cache:
            return trunk(obs, return_cache=True)
        per_node, mask = trunk(obs, cache, shared=shared)
        return common.masked_mean(per_node, mask)[..., 0]


def _count(tree: Any) -> int:
    return int(sum(x.size for x in jax.tree_util.tree_leaves(tree)))


@dataclasses.dataclass(frozen=True)
class Networks:
    """Pure functions over {"policy": params, "value": params}; safe to close over in jit.

    Attributes:
      config: the family config.
      f_obs: token features F.
      f_ctx: context features C.
      num_tasks: number of task ids.
      policy: the policy Flax module.
      value: the value Flax module.
    """

    config: NetworkConfig
    f_obs: int
    f_ctx: int
    num_tasks: int
    policy: PolicyNetwork
    value: ValueNetwork

    def init(self, key: jax.Array, obs: Obs) -> Params:
        """Initialises both networks from an example `obs` (any leading batch dims)."""
        key_policy, key_value = jax.random.split(key)
        return {
            "policy": self.policy.init(key_policy, obs)["params"],
            "value": self.value.init(key_value, obs)["params"],
        }

    def policy_apply(
        self, params: Params, obs: Obs, cache: Cache | None = None, shared: bool = False
    ) -> tuple[jax.Array, jax.Array]:
        """Returns mean, log_std: [..., N, A_SLOT] each.

        Args:
          params: {"policy": ..., "value": ...}.
          obs: Obs with any leading batch dims.
          cache: optional policy_cache(params, obs') of the same worlds (same context,
            node_mask and task_id as obs); skips the hypernetwork and FiLM computations.
          shared: obs is [..., G, m] (groups x worlds) and the worlds of a group share their
            context, node_mask and task_id except the object node's context row (the envs'
            groups: one scene each). The hypernetworks then run once per group (and once per
            world for the object node): the same outputs as shared=False, less work.
        """
        return self.policy.apply({"params": params["policy"]}, obs, cache, shared=shared)

    def value_apply(self, params: Params, obs: Obs, cache: Cache | None = None,
                    shared: bool = False) -> jax.Array:
        """Returns the value [...] (cache: optional value_cache of the same worlds; shared: see
        policy_apply)."""
        return self.value.apply({"params": params["value"]}, obs, cache, shared=shared)

    def policy_cache(self, params: Params, obs: Obs) -> Cache:
        """The policy's morphology cache: everything that depends only on context, node_mask
        and task_id (hypernetwork-generated weights, attention context, FiLM gamma/beta).

        Context is static per world, so a rollout can compute this once before its lax.scan
        and pass it to every policy_apply step. It must be recomputed when a world's context,
        node_mask or task_id change (e.g. a reset that re-randomises the object) and after
        every parameter update. Leaves have the obs' leading dims.
        """
        return self.policy.apply({"params": params["policy"]}, obs, return_cache=True)

    def value_cache(self, params: Params, obs: Obs) -> Cache:
        """The value network's morphology cache (see policy_cache)."""
        return self.value.apply({"params": params["value"]}, obs, return_cache=True)

    def param_counts(self, params: Params) -> dict[str, int]:
        """Parameter counts: "policy", "value", "total", and "<net>/<submodule>" entries."""
        counts = {"policy": _count(params["policy"]), "value": _count(params["value"])}
        counts["total"] = counts["policy"] + counts["value"]
        for net in ("policy", "value"):
            for name, sub in params[net].get("trunk", {}).items():
                counts[f"{net}/{name}"] = _count(sub)
        return counts


def make_networks(cfg: NetworkConfig, *, f_obs: int, f_ctx: int, num_tasks: int) -> Networks:
    """Builds the policy and value networks of the family `cfg` belongs to.

    Args:
      cfg: ManiMorphConfig, MetaMorphConfig or ModuMorphConfig.
      f_obs: per-node token features F (Obs.tokens[..., F]).
      f_ctx: per-node context features C; context[..., :4] must be the node-type one-hot
        (base, joint, hand, object).
      num_tasks: number of task ids (Obs.task_id in [0, num_tasks)).

    Returns:
      Networks.
    """
    if type(cfg) not in _TRUNKS:
        names = ", ".join(c.__name__ for c in CONFIG_CLASSES)
        raise ValueError(f"unknown network config {type(cfg).__name__}; valid choices: {names}")
    cfg.validate()
    if f_obs <= 0:
        raise ValueError(f"f_obs must be positive, got {f_obs}")
    if f_ctx < len(NODE_TYPES):
        raise ValueError(
            f"f_ctx={f_ctx} is too small: context[..., :{len(NODE_TYPES)}] must hold the node-type "
            f"one-hot {NODE_TYPES}"
        )
    if num_tasks <= 0:
        raise ValueError(f"num_tasks must be positive, got {num_tasks}")
    args = dict(cfg=cfg, f_obs=f_obs, f_ctx=f_ctx, num_tasks=num_tasks)
    return Networks(
        config=cfg,
        f_obs=f_obs,
        f_ctx=f_ctx,
        num_tasks=num_tasks,
        policy=PolicyNetwork(**args),
        value=ValueNetwork(**args),
    )
