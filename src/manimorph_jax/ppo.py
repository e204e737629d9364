"""Brax-style PPO as module-level pure functions and one factory that jits a whole iteration.

Pieces, each testable alone:
  `rollout`      lax.scan of policy sampling + env steps -> Transition [T, B]
  `compute_gae`  GAE with termination and truncation kept apart (truncation bootstraps)
  `ppo_loss`     clipped surrogate + (clipped) value loss - entropy bonus on a minibatch
  `sgd_epoch`    one shuffled pass of minibatch Adam steps
  `make_train_fns` builds `init(key) -> TrainState` and
                 `iteration(TrainState) -> (TrainState, metrics)` (rollout, normaliser update,
                 GAE, epochs x minibatches): one jitted program, or, for an env with parts
                 (groups), one rollout program per part and an update program, which
                 `TrainFns.compile` compiles at once
  `make_eval_fn` a jitted deterministic evaluation (mean actions, one episode per world).

Observation normalisation uses brax's running statistics on the node tokens, one set of
statistics per node slot computed over real nodes only; context and masks are not touched.
The batch of worlds is sharded over a 1-D device mesh with axis "batch" (NamedSharding);
the loss is a mean over the global minibatch, so XLA averages gradients across devices. On
one device this is a no-op.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np
import optax
from brax.training.acme import running_statistics
from jax.sharding import Mesh, NamedSharding, PartitionSpec as P

from manimorph_jax import layout, xla_env
from manimorph_jax.config import PPOConfig
from manimorph_jax.networks import distributions

BATCH_AXIS = "batch"


class Env(Protocol):
    """The env protocol of docs/ARCHITECTURE.md (batched, pure). An env with
    `resets_from_pool = True` also takes `step(state, action, fresh)`: the reset states that
    worlds ending in the step start from (`reset`'s result; see PPOConfig.reset_pool); with
    parts it has `reset_group(i, key)` and `from_groups(raws)`, `reset(key)` being
    `from_groups([reset_group(i, k) for i, k in enumerate(split(key, parts))])`."""

    num_envs: int

    def reset(self, key: jax.Array) -> Any: ...

    def step(self, state: Any, action: jax.Array) -> Any: ...


POOL_STREAM = 0x5EED_900D
"""fold_in data of the reset pool's key: far from the small indices that jax.random.split's
keys are counted by, so the pool's key is none of the iteration's other keys."""


def pool_key(key: jax.Array) -> jax.Array:
    """The key of an iteration's reset pool from its TrainState.key (`env.reset(pool_key(k))`
    is the pool; a group's part is `reset_group(i, split(pool_key(k), groups)[i])`)."""
    return jax.random.fold_in(key, POOL_STREAM)


def uses_pool(env: Any, cfg: PPOConfig) -> bool:
    """Whether rollouts of `env` take their resets from a pool (PPOConfig.reset_pool)."""
    return bool(cfg.reset_pool and getattr(env, "resets_from_pool", False))


class Networks(Protocol):
    """`manimorph_jax.networks.make_networks(...)`'s result (its applies also take
    `shared=True`, which PPO passes only where morphology_groups finds groups)."""

    def init(self, key: jax.Array, obs: layout.Obs) -> Any: ...

    def policy_apply(self, params: Any, obs: layout.Obs) -> tuple[jax.Array, jax.Array]: ...

    def value_apply(self, params: Any, obs: layout.Obs) -> jax.Array: ...


@flax.struct.dataclass
class Transition:
    """One rollout step per world (leading [T, B] in a rollout).

    Attributes:
      obs: layout.Obs the action was taken in (unnormalised).
      action: [N_MAX, A_SLOT] the sampled (unclipped) Gaussian action.
      log_prob: [] behaviour log-probability of `action` over active slots.
      reward: [] reward of the step.
      termination: [] 1.0 if the episode ended in a terminal state (no bootstrap).
      truncation: [] 1.0 if the episode was cut by the time limit (bootstrap from next_obs).
      next_obs: layout.Obs after the step, before any auto-reset (env info["final_obs"]).
    """

    obs: layout.Obs
    action: jax.Array
    log_prob: jax.Array
    reward: jax.Array
    termination: jax.Array
    truncation: jax.Array
    next_obs: layout.Obs


@flax.struct.dataclass
class EpisodeStats:
    """Running per-world episode accumulators (leading [B]).

    Attributes:
      ret: return of the current episode so far.
      length: steps of the current episode so far.
      success: 1.0 once the current episode has succeeded.
    """

    ret: jax.Array
    length: jax.Array
    success: jax.Array

    @classmethod
    def zeros(cls, num_envs: int) -> "EpisodeStats":
        z = jnp.zeros(num_envs, jnp.float32)
        return cls(ret=z, length=z, success=z)


@flax.struct.dataclass
class TrainState:
    """Everything a training run needs to continue bit for bit (what checkpoints store).

    Attributes:
      params: network parameters {"policy": ..., "value": ...}.
      opt_state: optax state (its step count drives the LR schedule).
      normalizer: brax RunningStatisticsState over tokens, leaves [N_MAX, F_OBS] (count [N_MAX]).
      env_state: the env's State with leading [B].
      episode: EpisodeStats [B].
      key: PRNG key (raw uint32 [2]).
      iteration: [] int32, completed iterations.
    """

    params: Any
    opt_state: Any
    normalizer: running_statistics.RunningStatisticsState
    env_state: Any
    episode: EpisodeStats
    key: jax.Array
    iteration: jax.Array


# ----------------------------------------------------------------------------- normaliser


def init_normalizer(f_obs: int, n_max: int = layout.N_MAX) -> running_statistics.RunningStatisticsState:
    """Running statistics for [n_max, f_obs] tokens: one (count, mean, std) per node slot."""
    one = running_statistics.init_state(jnp.zeros((f_obs,), jnp.float32))
    return jax.tree.map(lambda x: jnp.broadcast_to(x, (n_max,) + jnp.shape(x)), one)


def update_normalizer(
    state: running_statistics.RunningStatisticsState, tokens: jax.Array, node_mask: jax.Array
) -> running_statistics.RunningStatisticsState:
    """Adds a batch of tokens to the per-slot statistics, counting real nodes only.

    Args:
      state: per-slot statistics from `init_normalizer`.
      tokens: [..., N, F] node features.
      node_mask: [..., N] real nodes.

    Returns:
      The updated statistics; slots with no real node in the batch are unchanged.
    """
    n, f = tokens.shape[-2:]
    flat = tokens.reshape(-1, n, f)
    weights = node_mask.reshape(-1, n).astype(jnp.float32)

    def one_slot(slot_state, slot_tokens, slot_weights):
        new = running_statistics.update(slot_state, slot_tokens, weights=slot_weights)
        seen = slot_weights.sum() > 0
        return jax.tree.map(lambda a, b: jnp.where(seen, a, b), new, slot_state)

    return jax.vmap(one_slot, in_axes=(0, 1, 1))(state, flat, weights)


def normalize_obs(
    obs: layout.Obs, state: running_statistics.RunningStatisticsState, clip: float | None
) -> layout.Obs:
    """Standardises `obs.tokens` per node slot; padded slots stay exactly zero."""
    tokens = running_statistics.normalize(obs.tokens, state, max_abs_value=clip)
    tokens = jnp.where(obs.node_mask[..., None], tokens, 0.0)
    return obs.replace(tokens=tokens)


# ----------------------------------------------------------------------------- rollout


def rollout(
    env: Env,
    policy: Callable[[layout.Obs, jax.Array], tuple[jax.Array, jax.Array]],
    env_state: Any,
    episode: EpisodeStats,
    key: jax.Array,
    unroll_length: int,
    fresh: Any = None,
) -> tuple[Any, EpisodeStats, Transition, dict[str, jax.Array]]:
    """Steps the batched env `unroll_length` times with actions from `policy`.

    Args:
      env: batched env (reset/step).
      policy: (obs [B], key) -> (action [B, N_MAX, A_SLOT], log_prob [B]).
      env_state: the env State [B].
      episode: EpisodeStats [B].
      key: PRNG key.
      unroll_length: T.
      fresh: the reset pool, reset states [B] that worlds ending in the rollout start from
        (`env.step(state, action, fresh)`); None: the env resets inside its step.

    Returns:
      (env_state, episode, transitions [T, B], metrics) where metrics hold sums over the
      episodes that ended in the rollout (see `_episode_metrics`) and the means of the env's
      per-step metrics.
    """
    env_state, episode, traj, finished, env_means = _rollout_scan(
        env, policy, env_state, episode, key, unroll_length, fresh)
    return env_state, episode, traj, _rollout_metrics(traj, finished, env_means)


def _rollout_scan(env, policy, env_state, episode, key, unroll_length, fresh=None):
    """`rollout` before its metrics: also returns the per-step episode ends ("finished",
    [T, B] each) and the env metrics' per-step means over the batch ([T] each)."""

    def step(carry, step_key):
        state, ep = carry
        action, log_prob = policy(state.obs, step_key)
        nstate = env.step(state, action) if fresh is None else env.step(state, action, fresh)
        term = nstate.done.astype(jnp.float32)
        trunc = nstate.truncation.astype(jnp.float32)
        end = jnp.maximum(term, trunc)
        success = success_of(nstate.metrics, term)
        ret = ep.ret + nstate.reward
        length = ep.length + 1.0
        succ = jnp.maximum(ep.success, success)
        finished = {"ret": ret, "length": length, "success": succ, "end": end}
        keep = 1.0 - end
        ep = EpisodeStats(ret=ret * keep, length=length * keep, success=succ * keep)
        trans = Transition(
            obs=state.obs,
            action=action,
            log_prob=log_prob,
            reward=nstate.reward.astype(jnp.float32),
            termination=term,
            truncation=trunc * (1.0 - term),
            next_obs=nstate.info["final_obs"],
        )
        env_means = {k: jnp.mean(v.astype(jnp.float32)) for k, v in nstate.metrics.items()}
        return (nstate, ep), (trans, finished, env_means)

    keys = jax.random.split(key, unroll_length)
    (env_state, episode), (traj, finished, env_means) = jax.lax.scan(
        step, (env_state, episode), keys
    )
    return env_state, episode, traj, finished, env_means


def morphology_groups(env: Env, cfg: PPOConfig) -> int:
    """How many groups of one shared morphology the env's world batch splits into (contiguous,
    of equal size), for Networks.policy_apply's `shared`; 0 where none may be assumed
    (cfg.share_morphology off, an env without `groups_share_context`, unequal groups)."""
    if not cfg.share_morphology or not getattr(env, "groups_share_context", False):
        return 0
    sizes = [size for _, _, size in env.parts()] if hasattr(env, "parts") else [env.num_envs]
    return len(sizes) if len(set(sizes)) == 1 else 0


def apply_grouped(fn: Callable[..., Any], obs: layout.Obs, groups: int) -> Any:
    """fn(obs) with obs [B, ...] seen as [groups, B / groups, ...] and fn called with
    shared=True (Networks.policy_apply / value_apply); the outputs come back as [B, ...].
    groups == 0: fn(obs) as it is."""
    if not groups:
        return fn(obs)
    split = lambda x: x.reshape((groups, x.shape[0] // groups) + x.shape[1:])
    out = fn(jax.tree.map(split, obs), shared=True)
    return jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), out)


def policy_outputs(nets: "Networks", cfg: PPOConfig, params, normalizer, obs: layout.Obs,
                   groups: int = 0) -> tuple[jax.Array, jax.Array]:
    """The policy's (mean, log_std) on raw observations [B]: normalised as cfg says, the
    networks run once per morphology group where groups > 0 (apply_grouped)."""
    if cfg.normalize_observations:
        obs = normalize_obs(obs, normalizer, cfg.obs_clip)
    return apply_grouped(functools.partial(nets.policy_apply, params), obs, groups)


def _policy(nets: "Networks", cfg: PPOConfig, params, normalizer,
            rows: tuple[int, int] | None = None, groups: int = 0):
    """(obs, key) -> (action, log_prob) of the current policy (see distributions.sample on
    `rows`: this batch's rows of noise drawn for a larger one; groups: apply_grouped)."""

    def act(obs, key):
        mean, log_std = policy_outputs(nets, cfg, params, normalizer, obs, groups)
        action = distributions.sample(key, mean, log_std, rows=rows)
        return action, distributions.log_prob(mean, log_std, action, obs.act_mask)

    return act


def _part_rollout(sub: Env, nets: "Networks", cfg: PPOConfig, offset: int, size: int,
                  params, normalizer, key, episode: EpisodeStats, state, fresh=None):
    """One part's rollout (worlds offset .. offset + size of the whole batch) from the whole
    batch's episode stats and the part's env state (and its part of the reset pool); the action
    noise is drawn for all cfg.num_envs worlds and sliced, so the samples equal a whole-batch
    rollout's."""
    _, k_roll, _ = jax.random.split(key, 3)
    episode = jax.tree.map(lambda x: x[offset:offset + size], episode)
    policy = _policy(nets, cfg, params, normalizer, rows=(offset, cfg.num_envs),
                     groups=morphology_groups(sub, cfg))
    return _rollout_scan(sub, policy, state, episode, k_roll, cfg.unroll_length, fresh)


def abstract_params(nets: "Networks", obs: layout.Obs) -> tuple[Any, Any]:
    """(network params, observation normaliser) as jax.ShapeDtypeStruct trees, for an
    observation batch `obs` (abstract or not): the shapes a worker traces programs for."""
    key = jax.ShapeDtypeStruct((2,), jnp.uint32)
    return (jax.eval_shape(nets.init, key, obs),
            jax.eval_shape(lambda: init_normalizer(obs.tokens.shape[-1], obs.tokens.shape[-2])))


def part_programs(sub: Env, nets: "Networks", cfg: PPOConfig, index: int, offset: int
                  ) -> dict[tuple, tuple[Callable, tuple]]:
    """Part `index`'s reset and rollout programs, for tracing in a worker process
    (compile_procs; `TrainFns.compile(remote=...)`): {("reset", index): (jitted, args),
    ("rollout", index): (jitted, args)} with abstract args.

    sub: the part alone (e.g. a multi-env of one group with the whole env's metric names)
      with `reset_group(0, key) -> raw state` and `part_from_raw(raw) -> state`.
    reset(key_i) -> raw part state, key_i being the part's key of
      jax.random.split(init's env key, number of parts).
    rollout(params, normalizer, key, episode, raw[, fresh]) -> what a part rollout returns,
      where key is the TrainState's key, episode the whole batch's EpisodeStats and fresh
      (where `uses_pool`) the part's raw reset pool, `reset(split(pool_key(key), parts)[index])`.
    """
    reset = jax.jit(lambda k: sub.reset_group(0, k))
    key = jax.ShapeDtypeStruct((2,), jnp.uint32)
    raw = jax.eval_shape(reset, key)
    obs = jax.eval_shape(lambda r: jax.tree.map(lambda x: x[:1], sub.part_from_raw(r).obs), raw)
    params, normalizer = abstract_params(nets, obs)
    episode = jax.eval_shape(lambda: EpisodeStats.zeros(cfg.num_envs))

    def run(params, normalizer, key, episode, raw, fresh=None):
        return _part_rollout(sub, nets, cfg, offset, sub.num_envs, params, normalizer, key,
                             episode, sub.part_from_raw(raw),
                             None if fresh is None else sub.part_from_raw(fresh))

    args = (params, normalizer, key, episode, raw) + ((raw,) if uses_pool(sub, cfg) else ())
    return {("reset", index): (reset, (key,)), ("rollout", index): (jax.jit(run), args)}


def _rollout_metrics(traj: Transition, finished, env_means) -> dict[str, jax.Array]:
    metrics = _episode_metrics(finished, traj.obs.task_id, traj.obs.robot_id)
    metrics.update({_metric_name(k): jnp.mean(v) for k, v in env_means.items()})
    return metrics


def success_of(metrics: dict[str, jax.Array], like: jax.Array) -> jax.Array:
    """The env's per-step success flag as float32 (metrics "env/success"; zeros if absent)."""
    for name in ("env/success", "success"):
        if name in metrics:
            return metrics[name].astype(jnp.float32)
    return jnp.zeros_like(like, jnp.float32)


def _metric_name(key: str) -> str:
    return key if "/" in key else f"env/{key}"


def _episode_metrics(finished: dict[str, jax.Array], task_id: jax.Array,
                     robot_id: jax.Array) -> dict[str, jax.Array]:
    """Sums and counts over episodes that ended ([T, B] inputs): divided on the host.

    Per task ("episodes/<task>") and per robot x task ("episodes/<Robot>_<task>").
    """
    end = finished["end"]
    out = {
        "episodes": end.sum(),
        "return_sum": (finished["ret"] * end).sum(),
        "length_sum": (finished["length"] * end).sum(),
        "success_sum": (finished["success"] * end).sum(),
    }
    for i, task in enumerate(layout.TASKS):
        mask = end * (task_id == i)
        out[f"episodes/{task}"] = mask.sum()
        out[f"success_sum/{task}"] = (finished["success"] * mask).sum()
        for j, robot in enumerate(layout.ROBOTS):
            m = mask * (robot_id == j)
            out[f"episodes/{robot}_{task}"] = m.sum()
            out[f"success_sum/{robot}_{task}"] = (finished["success"] * m).sum()
            out[f"return_sum/{robot}_{task}"] = (finished["ret"] * m).sum()
    return out


# ----------------------------------------------------------------------------- GAE and loss


def compute_gae(
    rewards: jax.Array,
    values: jax.Array,
    next_values: jax.Array,
    termination: jax.Array,
    truncation: jax.Array,
    gamma: float,
    gae_lambda: float,
) -> tuple[jax.Array, jax.Array]:
    """Generalised advantage estimation over a [T, B] rollout.

    The TD error of step t bootstraps from the value of the state the step reached
    (`next_values[t]`, the pre-reset observation) unless the step terminated; the
    advantage recursion stops at every episode end, terminated or truncated, because step
    t + 1 then belongs to a new episode.

    Args:
      rewards: [T, B].
      values: [T, B] V(s_t).
      next_values: [T, B] V(s_{t+1}) of the same episode (V(final obs) where it ended).
      termination: [T, B] 1.0 at terminal steps.
      truncation: [T, B] 1.0 at time-limit steps.
      gamma: discount.
      gae_lambda: GAE lambda.

    Returns:
      (advantages [T, B], returns [T, B] = advantages + values).
    """
    termination = termination.astype(values.dtype)
    end = jnp.maximum(termination, truncation.astype(values.dtype))
    deltas = rewards + gamma * (1.0 - termination) * next_values - values

    def backward(acc, xs):
        delta, end_t = xs
        acc = delta + gamma * gae_lambda * (1.0 - end_t) * acc
        return acc, acc

    _, advantages = jax.lax.scan(
        backward, jnp.zeros_like(values[0]), (deltas, end), reverse=True
    )
    return advantages, advantages + values


@flax.struct.dataclass
class Batch:
    """Flattened training data (leading [M] samples).

    Attributes:
      obs: layout.Obs (unnormalised).
      action: [M, N_MAX, A_SLOT].
      log_prob: [M] behaviour log-probabilities.
      advantage: [M].
      target: [M] value targets (GAE returns).
      value: [M] values at collection time (for value clipping).
    """

    obs: layout.Obs
    action: jax.Array
    log_prob: jax.Array
    advantage: jax.Array
    target: jax.Array
    value: jax.Array


def ppo_loss(
    params: Any,
    nets: Networks,
    normalizer: running_statistics.RunningStatisticsState,
    batch: Batch,
    cfg: PPOConfig,
    shared: bool = False,
) -> tuple[jax.Array, dict[str, jax.Array]]:
    """PPO's clipped surrogate + value loss - entropy bonus on one minibatch.

    shared: the minibatch is [G, m] (groups x samples), each group one shared morphology
    (Networks.policy_apply); the loss is the same mean over all G * m samples.

    loss = -mean(min(r A, clip(r, 1 - eps, 1 + eps) A))
           + value_coef * 0.5 * mean(max((v - R)^2, (v_old + clip(v - v_old, +-eps_v) - R)^2))
           - entropy_coef * mean(entropy)
    with r = exp(log_prob - log_prob_old) and A standardised over the minibatch when
    `cfg.normalize_advantages`; without `value_clip_eps` the value term is 0.5 mean((v - R)^2).

    Returns:
      (loss [], metrics) with the loss terms, approx_kl and clip_fraction.
    """
    obs = batch.obs
    if cfg.normalize_observations:
        obs = normalize_obs(obs, normalizer, cfg.obs_clip)
    kw = {"shared": True} if shared else {}  # networks without the keyword stay usable
    mean, log_std = nets.policy_apply(params, obs, **kw)
    log_prob = distributions.log_prob(mean, log_std, batch.action, batch.obs.act_mask)
    log_ratio = log_prob - batch.log_prob
    ratio = jnp.exp(log_ratio)
    adv = batch.advantage
    if cfg.normalize_advantages:
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    surrogate = jnp.minimum(ratio * adv, jnp.clip(ratio, 1.0 - cfg.clip_eps, 1.0 + cfg.clip_eps) * adv)
    policy_loss = -surrogate.mean()

    value = nets.value_apply(params, obs, **kw)
    value_err = jnp.square(value - batch.target)
    if cfg.value_clip_eps is not None:
        clipped = batch.value + jnp.clip(value - batch.value, -cfg.value_clip_eps, cfg.value_clip_eps)
        value_err = jnp.maximum(value_err, jnp.square(clipped - batch.target))
    value_loss = 0.5 * value_err.mean()
    entropy = distributions.entropy(log_std, batch.obs.act_mask).mean()
    loss = policy_loss + cfg.value_coef * value_loss - cfg.entropy_coef * entropy
    metrics = {
        "loss/total": loss,
        "loss/policy": policy_loss,
        "loss/value": value_loss,
        "loss/entropy": entropy,
        "loss/approx_kl": ((ratio - 1.0) - log_ratio).mean(),
        "loss/clip_fraction": (jnp.abs(ratio - 1.0) > cfg.clip_eps).astype(jnp.float32).mean(),
    }
    return loss, metrics


def make_optimizer(cfg: PPOConfig) -> tuple[optax.GradientTransformation, optax.Schedule]:
    """Adam with global-norm gradient clipping and the configured LR schedule."""
    if cfg.lr_schedule == "constant":
        schedule = optax.constant_schedule(cfg.learning_rate)
    elif cfg.lr_schedule == "linear":
        schedule = optax.linear_schedule(cfg.learning_rate, 0.0, cfg.num_updates)
    else:
        schedule = optax.cosine_decay_schedule(cfg.learning_rate, cfg.num_updates)
    tx = optax.chain(optax.clip_by_global_norm(cfg.max_grad_norm), optax.adam(schedule, eps=1e-5))
    return tx, schedule


def minibatches(data: Any, key: jax.Array, num_minibatches: int, groups: int = 0) -> Any:
    """One epoch's shuffled minibatches of `data` (leaves [M, ...]).

    groups == 0: a permutation of all M samples, as [num_minibatches, M / num_minibatches, ...].
    groups == G: data is G contiguous groups of M / G samples; each group is permuted on its
    own and every minibatch holds M / (G * num_minibatches) samples of each group:
    [num_minibatches, G, M / (G * num_minibatches), ...]. G == 1 gives the samples of
    groups == 0 (the same permutation).
    """
    m = jax.tree.leaves(data)[0].shape[0]
    if not groups:
        perm = jax.random.permutation(key, m)
        return jax.tree.map(lambda x: x[perm].reshape((num_minibatches, -1) + x.shape[1:]), data)
    per = m // groups
    if groups == 1:
        idx = jax.random.permutation(key, m)[None]
    else:
        idx = jax.vmap(lambda k: jax.random.permutation(k, per))(jax.random.split(key, groups))
        idx = idx + per * jnp.arange(groups)[:, None]
    # [G, per] -> [G, nmb, per / nmb] -> [nmb, G, per / nmb]
    pick = lambda x: jnp.swapaxes(x[idx].reshape((groups, num_minibatches, -1) + x.shape[1:]), 0, 1)
    return jax.tree.map(pick, data)


def microbatch_count(samples: int, groups: int, cap: int, multiple: int = 1) -> int:
    """Microbatches a minibatch is split into: the fewest k with k | samples, at most `cap`
    samples per microbatch in all groups together ((groups or 1) * samples / k) and
    samples / k a multiple of `multiple` (the devices); cap 0 (or a minibatch within it): 1.

    samples: the minibatch's samples per group ([G, m] minibatches: m; [M]: groups=0, M).
    """
    per = max(groups, 1)
    if cap <= 0 or per * samples <= cap:
        return 1
    for k in range(2, samples + 1):
        if samples % k == 0 and per * samples // k <= cap and (samples // k) % multiple == 0:
            return k
    raise ValueError(
        f"a minibatch of {per} x {samples} samples does not split into equal microbatches of at "
        f"most ppo.max_microbatch={cap} samples over {multiple} device(s); raise ppo.max_microbatch"
    )


def microbatch_grads(
    params: Any,
    nets: Networks,
    normalizer: running_statistics.RunningStatisticsState,
    minibatch: Batch,
    cfg: PPOConfig,
    groups: int,
    microbatches: int,
    constrain: Callable[[Any], Any] = lambda x: x,
) -> tuple[Any, dict[str, jax.Array]]:
    """ppo_loss's gradient and metrics on a minibatch, computed over `microbatches` equal
    strided slices of its samples axis one after another and averaged.

    Every term of the loss is a mean over the minibatch's samples, so the mean of the slices'
    gradients is the minibatch's gradient; the advantages are standardised over the whole
    minibatch first. Slice j holds samples j, j + k, j + 2k, ... (already shuffled), so a
    samples axis sharded over devices stays evenly sharded.
    """
    k = microbatches
    axis = 1 if groups else 0
    if cfg.normalize_advantages:
        adv = minibatch.advantage
        minibatch = minibatch.replace(advantage=(adv - adv.mean()) / (adv.std() + 1e-8))
    slice_cfg = dataclasses.replace(cfg, normalize_advantages=False)

    def strided(x):
        n = x.shape[axis]
        x = x.reshape(x.shape[:axis] + (n // k, k) + x.shape[axis + 1:])
        return jnp.moveaxis(x, axis + 1, 0)

    def one(acc, micro):
        (_, metrics), grads = jax.value_and_grad(ppo_loss, has_aux=True)(
            params, nets, normalizer, constrain(micro), slice_cfg, bool(groups)
        )
        return jax.tree.map(jnp.add, acc, grads), metrics

    grads, metrics = jax.lax.scan(
        one, jax.tree.map(jnp.zeros_like, params), jax.tree.map(strided, minibatch)
    )
    return jax.tree.map(lambda g: g / k, grads), jax.tree.map(jnp.mean, metrics)


def sgd_epoch(
    carry: tuple[Any, Any],
    key: jax.Array,
    data: Batch,
    *,
    nets: Networks,
    normalizer: running_statistics.RunningStatisticsState,
    optimizer: optax.GradientTransformation,
    cfg: PPOConfig,
    constrain: Callable[[Any], Any] = lambda x: x,
    groups: int = 0,
    microbatches: int = 1,
) -> tuple[tuple[Any, Any], dict[str, jax.Array]]:
    """One epoch: shuffle `data` [M] and take `cfg.num_minibatches` Adam steps.

    Args:
      carry: (params, opt_state).
      key: shuffling key.
      data: Batch [M].
      nets, normalizer, optimizer, cfg: fixed for the epoch.
      constrain: sharding constraint applied to each minibatch (identity on one device).
      groups: 0, or G groups of one shared morphology each (morphology_groups): the
        minibatches are then [G, m] (`minibatches`) and the networks run with shared=True.
      microbatches: k > 1 computes each minibatch's gradient as the mean of k equal
        microbatches' (`microbatch_grads`), one after another: the same step, 1/k the memory.

    Returns:
      ((params, opt_state), metrics averaged over the minibatches).
    """
    shuffled = minibatches(data, key, cfg.num_minibatches, groups)

    def sgd_step(carry, minibatch):
        params, opt_state = carry
        minibatch = constrain(minibatch)
        if microbatches == 1:
            (_, metrics), grads = jax.value_and_grad(ppo_loss, has_aux=True)(
                params, nets, normalizer, minibatch, cfg, bool(groups)
            )
        else:
            grads, metrics = microbatch_grads(
                params, nets, normalizer, minibatch, cfg, groups, microbatches, constrain
            )
        metrics["loss/grad_norm"] = jnp.sqrt(sum(jnp.sum(jnp.square(g)) for g in jax.tree.leaves(grads)))
        updates, opt_state = optimizer.update(grads, opt_state, params)
        return (optax.apply_updates(params, updates), opt_state), metrics

    carry, metrics = jax.lax.scan(sgd_step, carry, shuffled)
    return carry, jax.tree.map(jnp.mean, metrics)


# ----------------------------------------------------------------------------- factory


class RemoteBuild(NamedTuple):
    """How worker processes rebuild the parts' programs (`TrainFns.compile(remote=...)`):
    compile_procs builder "module:function" returning `part_programs(...)` for one part,
    one job (keyword arguments, JSON values) per part in order, and processes at once
    (None: all)."""

    builder: str
    jobs: list[dict[str, Any]]
    workers: int | None = None


class TrainFns(NamedTuple):
    """What `make_train_fns` builds.

    Attributes:
      init: key -> TrainState (env reset, network init, placed on the mesh).
      iteration: TrainState -> (TrainState, metrics); one rollout + update (jitted programs).
      trace_count: () -> the most times any of the iteration's programs was traced (recompile
        guard: 1 after the first iteration, and it stays 1).
      mesh: the device mesh.
      abstract_state: () -> TrainState of jax.ShapeDtypeStruct with shardings (for restoring).
      compile: (threads=None, log=None, remote=None) -> seconds; compiles the iteration's
        programs ahead of time, at once (optional: without it each compiles at its first call);
        with remote (RemoteBuild) the parts are traced in worker processes.
      timed_iteration: TrainState -> (TrainState, metrics, seconds); `iteration` waiting for
        each phase to finish: seconds holds "rollout_s" (all parts' rollouts) and "update_s"
        (join, GAE, epochs) where the programs are split, else "iteration_s" (benchmarks).
      microbatches: microbatches per minibatch gradient (`microbatch_count`; 1: one pass).
      reset_pool: whether the rollouts take their resets from a pool (PPOConfig.reset_pool).
    """

    init: Callable[[jax.Array], TrainState]
    iteration: Callable[[TrainState], tuple[TrainState, dict[str, jax.Array]]]
    trace_count: Callable[[], int]
    mesh: Mesh
    abstract_state: Callable[[], TrainState]
    compile: Callable[..., float]
    timed_iteration: Callable[[TrainState], tuple[TrainState, dict[str, jax.Array], dict[str, float]]]
    microbatches: int = 1
    reset_pool: bool = False


def make_mesh(num_devices: int = 0) -> Mesh:
    """A 1-D mesh over the first `num_devices` devices (0: all) with axis "batch"."""
    devices = jax.devices()
    if num_devices > len(devices):
        raise ValueError(f"run.num_devices={num_devices} but only {len(devices)} devices are visible")
    return Mesh(np.asarray(devices[: num_devices or len(devices)]), (BATCH_AXIS,))


def _batch_shardings(tree: Any, mesh: Mesh) -> Any:
    """Shards every non-scalar leaf over its leading (world) axis; scalars are replicated."""
    batch, rep = NamedSharding(mesh, P(BATCH_AXIS)), NamedSharding(mesh, P())
    return jax.tree.map(lambda x: batch if jnp.ndim(x) >= 1 else rep, tree)


def make_train_fns(
    env: Env,
    nets: Networks,
    cfg: PPOConfig,
    *,
    mesh: Mesh | None = None,
    donate: bool = False,
    split: bool = True,
) -> TrainFns:
    """Builds init and the jitted training iteration.

    Args:
      env: batched env with `num_envs` worlds (every non-scalar leaf of its State has a
        leading world axis; each env group's size must divide by the mesh size).
      nets: networks (init, policy_apply, value_apply).
      cfg: PPOConfig; `cfg.num_envs` must equal `env.num_envs`.
      mesh: 1-D device mesh with axis "batch" (default: all devices).
      donate: donate the TrainState buffers to `iteration` (the input is invalid afterwards).
      split: where the env has parts (`env.parts()`, e.g. the multi-env's groups), run each
        part's rollout as its own program and the update as another, so that `compile` builds
        them at once; with split=False (or an env without parts) one program does it all. The
        results are the same either way (the action noise is drawn for the whole batch).

    Returns:
      TrainFns.
    """
    if env.num_envs != cfg.num_envs:
        raise ValueError(f"env has {env.num_envs} worlds but ppo.num_envs={cfg.num_envs}")
    mesh = mesh if mesh is not None else make_mesh()
    n_dev = mesh.devices.size
    if cfg.num_envs % n_dev:
        raise ValueError(f"ppo.num_envs={cfg.num_envs} is not divisible by {n_dev} devices")
    optimizer, schedule = make_optimizer(cfg)
    replicated = NamedSharding(mesh, P())
    batch_sharding = NamedSharding(mesh, P(BATCH_AXIS))
    traces: dict[str, int] = {}
    parts = tuple(env.parts()) if split and hasattr(env, "parts") else ()
    groups = morphology_groups(env, cfg)
    # The pool is sharded like the worlds over a mesh of several devices (tests/test_ppo.py:
    # the same training as on one); several processes (jax.distributed) keep the in-step
    # reset, as the pool is not tested there.
    pooled = uses_pool(env, cfg) and jax.process_count() == 1
    # The update's minibatches are [G, m] with shared morphologies where the groups' samples
    # split evenly into minibatches (and over the devices); else [G * m] drawn from all.
    per_group = cfg.steps_per_iteration // max(groups, 1)
    even = per_group % cfg.num_minibatches == 0 and (per_group // cfg.num_minibatches) % n_dev == 0
    update_groups = groups if even else 0
    mb_samples = cfg.steps_per_iteration // cfg.num_minibatches
    microbatches = microbatch_count(
        mb_samples // max(update_groups, 1), update_groups, cfg.max_microbatch, n_dev
    )

    def constrain_batch(tree):
        if n_dev == 1:
            return tree
        if update_groups:  # [G, m] minibatches: the samples axis over the devices
            spec = lambda x: NamedSharding(mesh, P(None, BATCH_AXIS) if jnp.ndim(x) >= 2 else P())
            return jax.lax.with_sharding_constraint(tree, jax.tree.map(spec, tree))
        return jax.lax.with_sharding_constraint(tree, _batch_shardings(tree, mesh))

    def policy_fn(params, normalizer, rows: tuple[int, int] | None = None):
        return _policy(nets, cfg, params, normalizer, rows, groups)

    def values_of(params, normalizer, obs):
        """V over [T, B] observations, one time step at a time to bound memory."""

        def one(o):
            o = normalize_obs(o, normalizer, cfg.obs_clip) if cfg.normalize_observations else o
            return apply_grouped(functools.partial(nets.value_apply, params), o, groups)

        return jax.lax.map(one, obs)

    def learn(ts: TrainState, env_state, episode, traj: Transition, roll_metrics):
        """Everything of an iteration after its rollout: normaliser, GAE, epochs x minibatches."""
        key, _, k_sgd = jax.random.split(ts.key, 3)
        normalizer = ts.normalizer
        if cfg.normalize_observations:
            normalizer = update_normalizer(normalizer, traj.obs.tokens, traj.obs.node_mask)
        values = values_of(ts.params, normalizer, traj.obs)
        next_values = values_of(ts.params, normalizer, traj.next_obs)
        advantages, targets = compute_gae(
            traj.reward * cfg.reward_scaling, values, next_values, traj.termination,
            traj.truncation, cfg.gamma, cfg.gae_lambda,
        )
        # [T, B] -> [B * T]: world-major so that each device's slice stays contiguous.
        flat = lambda x: jnp.swapaxes(x, 0, 1).reshape((-1,) + x.shape[2:])
        data = Batch(
            obs=jax.tree.map(flat, traj.obs),
            action=flat(traj.action),
            log_prob=flat(traj.log_prob),
            advantage=flat(advantages),
            target=flat(targets),
            value=flat(values),
        )
        epoch = lambda carry, k: sgd_epoch(
            carry, k, data, nets=nets, normalizer=normalizer, optimizer=optimizer, cfg=cfg,
            constrain=constrain_batch, groups=update_groups, microbatches=microbatches,
        )
        (params, opt_state), sgd_metrics = jax.lax.scan(
            epoch, (ts.params, ts.opt_state), jax.random.split(k_sgd, cfg.num_epochs)
        )
        metrics = {**roll_metrics, **jax.tree.map(jnp.mean, sgd_metrics)}
        metrics["train/learning_rate"] = schedule(
            ts.iteration * cfg.num_epochs * cfg.num_minibatches
        )
        metrics["train/advantage_std"] = advantages.std()
        metrics["train/value_mean"] = values.mean()
        new = TrainState(
            params=params,
            opt_state=opt_state,
            normalizer=normalizer,
            env_state=env_state,
            episode=episode,
            key=key,
            iteration=ts.iteration + 1,
        )
        return new, metrics

    def iteration(ts: TrainState):
        traces["iteration"] = traces.get("iteration", 0) + 1  # trace time only: compilations
        _, k_roll, _ = jax.random.split(ts.key, 3)
        fresh = env.reset(pool_key(ts.key)) if pooled else None
        env_state, episode, traj, roll_metrics = rollout(
            env, policy_fn(ts.params, ts.normalizer), ts.env_state, ts.episode, k_roll,
            cfg.unroll_length, fresh,
        )
        return learn(ts, env_state, episode, traj, roll_metrics)

    def part_rollout(i: int, sub: Env, offset: int, size: int):
        """Part i's rollout alone: its worlds' rows of what `iteration`'s rollout computes (the
        action noise is drawn for all B worlds and sliced, so the samples are the same; with
        the reset pool, `fresh` is the part's raw pool, `part_resets[i]` of its pool key)."""

        def run(ts: TrainState, fresh=None):
            traces[f"rollout{i}"] = traces.get(f"rollout{i}", 0) + 1
            outs = _part_rollout(sub, nets, cfg, offset, size, ts.params, ts.normalizer, ts.key,
                                 ts.episode, env.part_state(ts.env_state, i),
                                 None if fresh is None else sub.part_from_raw(fresh))
            if n_dev == 1:
                return outs
            return jax.lax.with_sharding_constraint(outs, part_out_shardings(outs))

        return run

    def part_out_shardings(outs):
        """Placement of a part rollout's outputs (state, episode, traj, finished, means): the
        world axis sharded (leading for state/episode, second for [T, b] arrays); the update
        program is compiled for exactly these."""
        state, episode, traj, finished, means = outs
        time_major = lambda tree: jax.tree.map(
            lambda x: NamedSharding(mesh, P(None, BATCH_AXIS)) if jnp.ndim(x) >= 2 else replicated, tree)
        return (_batch_shardings(state, mesh), _batch_shardings(episode, mesh), time_major(traj),
                time_major(finished), jax.tree.map(lambda _: replicated, means))

    def update(ts: TrainState, outs: tuple):
        """Joins the parts' rollouts into [T, B] (world order as in `iteration`) and learns."""
        traces["update"] = traces.get("update", 0) + 1
        states, episodes, trajs, finished, means = zip(*outs)
        cat = lambda axis: (lambda *xs: jnp.concatenate(xs, axis=axis))
        traj = jax.tree.map(cat(1), *trajs)
        env_means = {k: sum(m[k] * (size / cfg.num_envs) for m, (_, _, size) in zip(means, parts))
                     for k in means[0]}
        roll_metrics = _rollout_metrics(traj, jax.tree.map(cat(1), *finished), env_means)
        return learn(ts, env.join(states), jax.tree.map(cat(0), *episodes), traj, roll_metrics)

    remote_resets: list = []  # per-part reset programs from compile(remote=...)
    jit_reset = jax.jit(env.reset)  # made once: every init of these fns reuses its compile

    def reset_env(k_env):
        # The parts' compiled reset programs where there are (the workers', or the reset pool's
        # here): `env.reset` of the same key, without compiling it once more.
        resets = remote_resets or compiled.get("resets")
        if not resets:
            return jit_reset(k_env)
        keys = jax.random.split(k_env, len(resets))
        return env.from_groups([r(k) for r, k in zip(resets, keys)])

    def assemble(env_state, k_net: jax.Array, k_train: jax.Array) -> TrainState:
        """The TrainState around a reset env state: network init, optimiser, normaliser and
        counters. One program (jitted("assemble"): compiled beside the workers' programs, or at
        the first init) rather than a compile per eager op and leaf shape at every init."""
        sample_obs = jax.tree.map(lambda x: x[:1], env_state.obs)
        params = nets.init(k_net, sample_obs)
        normalizer = init_normalizer(env_state.obs.tokens.shape[-1], env_state.obs.tokens.shape[-2])
        ts = TrainState(
            params=params,
            opt_state=optimizer.init(params),
            normalizer=normalizer,
            env_state=env_state,
            episode=EpisodeStats.zeros(cfg.num_envs),
            key=k_train,
            iteration=jnp.zeros((), jnp.int32),
        )
        # Fresh, strongly typed buffers for every leaf: the env may return one array in two
        # places (obs and info["final_obs"] after reset), which a donating call rejects, and a
        # weakly typed leaf (e.g. from jnp.full) would come back strong and force a retrace.
        return jax.tree.map(lambda x: jnp.array(x, dtype=x.dtype, copy=True), ts)

    def init(key: jax.Array) -> TrainState:
        k_env, k_net, k_train = jax.random.split(key, 3)
        env_state = reset_env(k_env)
        return (compiled.get("assemble") or jitted("assemble"))(env_state, k_net, k_train)

    def abstract_init(key: jax.Array, pools=None) -> TrainState:
        """init's result for shapes only (eval_shape), without its jitted programs; its env
        state from the parts' raw reset states `pools` where given (abstract_pools)."""
        k_env, k_net, k_train = jax.random.split(key, 3)
        env_state = reset_env(k_env) if pools is None else env.from_groups(pools)
        return assemble(env_state, k_net, k_train)

    def state_shardings(ts: TrainState):
        shard = lambda tree: jax.tree.map(lambda _: replicated, tree)
        return TrainState(
            params=shard(ts.params),
            opt_state=shard(ts.opt_state),
            normalizer=shard(ts.normalizer),
            env_state=_batch_shardings(ts.env_state, mesh),
            episode=jax.tree.map(lambda _: batch_sharding, ts.episode),
            key=replicated,
            iteration=replicated,
        )

    # Shardings depend only on the TrainState's structure (a shape-only trace of init, made
    # when first needed: compile(remote=...) makes it from the workers' resets); the programs
    # pin the state's outputs to its inputs' placement so that they never recompile.
    lazy: dict[str, Any] = {}

    def abstract_and_shardings():
        if "abstract" not in lazy:
            pools = abstract_pools()[1] if parts and pooled and not remote_resets else None
            lazy["abstract"] = jax.eval_shape(abstract_init, jax.random.PRNGKey(0), pools)
            lazy["shardings"] = state_shardings(lazy["abstract"])
        return lazy["abstract"], lazy["shardings"]

    donated = (0,) if donate else ()

    def abstract_state():
        abstract, shardings = abstract_and_shardings()
        return jax.tree.map(lambda x, s: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=s),
                            abstract, shardings)

    # One function object per part: jax caches a jitted function's trace by the function and
    # its inputs' types and placements, so the shape-only traces (abstract_pools', from which
    # the TrainState's shapes come too) and the reset programs' lowering trace each group's
    # reset once between them, not three times (12 groups' resets: about 1 s each on the
    # 2-core CPU).
    # part_resets[i]: part i's raw reset state from its key, its share of `env.reset`.
    part_resets = [lambda k, i=i: env.reset_group(i, k) for i in range(len(parts))]

    def abstract_pools():
        """Each part's raw reset pool, abstract, placed as the env state's worlds are (shape-only
        traces of the parts' resets, made once)."""
        if "pools" not in lazy:
            raw = jax.eval_shape(jax.random.PRNGKey, 0)  # TrainState.key, as placed there
            key = jax.ShapeDtypeStruct(raw.shape, raw.dtype, sharding=replicated)
            out = []
            for i in range(len(parts)):
                shape = jax.eval_shape(jax.jit(part_resets[i]), key)
                out.append(jax.tree.map(
                    lambda x, s: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=s),
                    shape, _batch_shardings(shape, mesh)))
            lazy["pools"] = (key, out)
        return lazy["pools"]

    def jitted(name: str):
        """The in-process jitted programs, made on first use (they need the shardings)."""
        if name not in lazy:
            shardings = abstract_and_shardings()[1]
            if name == "rollouts" and pooled:
                pools = abstract_pools()[1]
                lazy[name] = [jax.jit(part_rollout(i, *p), in_shardings=(
                    shardings, jax.tree.map(lambda x: x.sharding, pools[i])))
                              for i, p in enumerate(parts)]
            elif name == "rollouts":
                lazy[name] = [jax.jit(part_rollout(i, *p), in_shardings=(shardings,))
                              for i, p in enumerate(parts)]
            elif name == "resets":
                pools = abstract_pools()[1]
                lazy[name] = [jax.jit(part_resets[i], out_shardings=jax.tree.map(
                    lambda x: x.sharding, pools[i])) for i in range(len(parts))]
            elif name == "update":  # no physics in it (xla_env.network_compiler_options)
                lazy[name] = jax.jit(update, out_shardings=(shardings, replicated),
                                     donate_argnums=donated,
                                     compiler_options=xla_env.network_compiler_options() or None)
            elif name == "assemble":
                lazy[name] = jax.jit(assemble, out_shardings=shardings)
            else:
                lazy[name] = jax.jit(iteration, in_shardings=(shardings,),
                                     out_shardings=(shardings, replicated), donate_argnums=donated)
        return lazy[name]

    compiled: dict[str, Any] = {}
    if parts:
        def run_rollouts(ts):
            rollouts = compiled.get("rollouts") or jitted("rollouts")
            if not pooled:
                return tuple(r(ts) for r in rollouts)
            resets = compiled.get("resets") or jitted("resets")
            keys = jax.random.split(pool_key(ts.key), len(parts))
            return tuple(r(ts, reset(k)) for r, reset, k in zip(rollouts, resets, keys))

        def run_update(ts, outs):
            return (compiled.get("update") or jitted("update"))(ts, outs)

        def run_iteration(ts):
            return run_update(ts, run_rollouts(ts))

        def timed_iteration(ts):
            t0 = time.perf_counter()
            outs = jax.block_until_ready(run_rollouts(ts))
            t1 = time.perf_counter()
            new, metrics = jax.block_until_ready(run_update(ts, outs))
            return new, metrics, {"rollout_s": t1 - t0, "update_s": time.perf_counter() - t1}

        def lower_update(ts, outs_shapes):
            outs = tuple(jax.tree.map(lambda x, sh: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=sh),
                                      o, part_out_shardings(o)) for o in outs_shapes)
            return jitted("update").lower(ts, outs)

        def lower_all():
            """(name, Lowered) one by one, each compiling while the next is lowered
            (xla_env.compile_all): the rollouts, the update (it needs their outputs' shapes),
            then the resets."""
            ts = abstract_state()
            key, pools = abstract_pools() if pooled else (None, None)
            outs = []
            for i, r in enumerate(jitted("rollouts")):
                low = r.lower(ts, pools[i]) if pooled else r.lower(ts)
                outs.append(low.out_info)
                yield f"rollout{i}", low
            yield "update", lower_update(ts, outs)
            if pooled:
                for i, r in enumerate(jitted("resets")):
                    yield f"reset{i}", r.lower(key)

        def keep(done):
            compiled["rollouts"] = [done[f"rollout{i}"] for i in range(len(parts))]
            if pooled:
                compiled["resets"] = [done[f"reset{i}"] for i in range(len(parts))]
            compiled["update"] = done["update"]
    else:
        def run_iteration(ts):
            return (compiled.get("iteration") or jitted("iteration"))(ts)

        def timed_iteration(ts):
            t0 = time.perf_counter()
            new, metrics = jax.block_until_ready(run_iteration(ts))
            return new, metrics, {"iteration_s": time.perf_counter() - t0}

        lower_all = lambda: iter([("iteration", jitted("iteration").lower(abstract_state()))])
        keep = compiled.update

    def compile_remote(remote: "RemoteBuild", threads, log) -> None:
        """The parts' reset and rollout programs traced in worker processes, the update here."""
        from manimorph_jax import compile_procs

        def after_traces(programs):
            remote_resets[:] = [programs["reset", i] for i in range(len(parts))]
            lazy.pop("abstract", None)  # now made from the workers' resets
            lazy.pop("pools", None)
            ts = abstract_state()
            # init's assemble program compiles beside the workers' (the GPU machine's path; in
            # process, init jits it on first use, so fns never initialised compile nothing).
            key = jax.ShapeDtypeStruct((2,), jnp.uint32)
            return {"update": lower_update(ts, [
                programs["rollout", i].out_shapes for i in range(len(parts))]),
                "assemble": jitted("assemble").lower(ts.env_state, key, key)}

        done, _ = compile_procs.compile_in_processes(
            remote.builder, remote.jobs, remote.workers, threads, log=log,
            after_traces=after_traces)

        def rollout_of(i):
            prog = done["rollout", i]
            return lambda ts, *fresh: prog(ts.params, ts.normalizer, ts.key, ts.episode,
                                           env.part_raw(ts.env_state, i), *fresh)

        compiled["rollouts"] = [rollout_of(i) for i in range(len(parts))]
        if pooled:  # the workers' reset programs (also init's) draw the pools
            compiled["resets"] = list(remote_resets)
        compiled["update"] = done["update"]
        compiled["assemble"] = done["assemble"]

    def compile_programs(threads: int | None = None, log: Callable[[str], None] | None = None,
                         remote: "RemoteBuild | None" = None) -> float:
        """Traces and compiles the iteration's programs ahead of time, compiling them at once
        in threads (xla_env.compile_all); later iterations use them. Returns wall seconds.

        remote: trace each part's reset and rollout in its own worker process instead
          (RemoteBuild; one device, one process, an env with parts and `part_raw`,
          `from_groups`); then `init` resets through the workers' programs too. Call it
          before `init` and `abstract_state`.
        """
        if compiled:
            return 0.0
        t = time.perf_counter()
        if remote is not None:
            if not parts or n_dev != 1 or jax.process_count() != 1:
                raise ValueError("compile(remote=...) needs an env with parts, one device and "
                                 "one process")
            compile_remote(remote, threads, log)
            if log:
                log(f"compiled {2 * len(parts) + 2} training program(s) in "
                    f"{time.perf_counter() - t:.1f} s ({len(parts)} parts traced in "
                    f"{remote.workers or len(parts)} worker processes)")
            return time.perf_counter() - t
        done, each, _, t_low = xla_env.compile_as_lowered(lower_all(), threads)
        keep(done)
        if log:
            slow = sorted(each, key=each.get, reverse=True)[:3]
            log(f"compiled {len(done)} training program(s) in {time.perf_counter() - t:.1f} s "
                f"(tracing {t_low:.1f} s, the compiles beside it; slowest compiles: "
                + ", ".join(f"{k} {each[k]:.1f} s" for k in slow) + ")")
        return time.perf_counter() - t

    return TrainFns(
        init=init,
        iteration=run_iteration,
        trace_count=lambda: max(traces.values(), default=0),
        mesh=mesh,
        abstract_state=abstract_state,
        compile=compile_programs,
        timed_iteration=timed_iteration,
        microbatches=microbatches,
        reset_pool=pooled,
    )


def eval_episodes(env: Env, nets: Networks, cfg: PPOConfig, episode_length: int, params,
                  normalizer, state) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """One deterministic episode per world of `env` from `state` (a fresh reset): the mean
    action for `episode_length` steps. Returns per-world (return, success, length, task id):
    reward counts until the first termination or truncation, and success means the env's
    "success" metric was set at some step of the episode. An env with `resets_from_pool`
    restarts an ended world from `state` (ignored: the episode is over), so the program holds
    no reset."""
    groups = morphology_groups(env, cfg)
    fresh = (state,) if getattr(env, "resets_from_pool", False) else ()
    act = lambda obs: distributions.mode(
        *policy_outputs(nets, cfg, params, normalizer, obs, groups))

    def step(carry, _):
        state, alive, ret, success, length = carry
        state = env.step(state, act(state.obs), *fresh)
        ret = ret + alive * state.reward
        length = length + alive
        s = success_of(state.metrics, ret)
        success = jnp.maximum(success, alive * s)
        end = jnp.maximum(state.done.astype(jnp.float32), state.truncation.astype(jnp.float32))
        return (state, alive * (1.0 - end), ret, success, length), None

    z = jnp.zeros(env.num_envs, jnp.float32)
    (_, _, ret, success, length), _ = jax.lax.scan(
        step, (state, z + 1.0, z, z, z), None, length=episode_length
    )
    return ret, success, length, state.obs.task_id


def eval_summary(ret: jax.Array, success: jax.Array, length: jax.Array,
                 task: jax.Array) -> dict[str, jax.Array]:
    """The eval/* metrics of per-world episode results (eval_episodes): means over all worlds
    and per task."""
    out = {
        "eval/return": ret.mean(),
        "eval/success": success.mean(),
        "eval/episode_length": length.mean(),
        "eval/episodes": jnp.asarray(ret.shape[0], jnp.float32),
    }
    for i, name in enumerate(layout.TASKS):
        m = (task == i).astype(jnp.float32)
        out[f"eval/episodes/{name}"] = m.sum()
        out[f"eval/success/{name}"] = (success * m).sum() / jnp.maximum(m.sum(), 1.0)
        out[f"eval/return/{name}"] = (ret * m).sum() / jnp.maximum(m.sum(), 1.0)
    return out


def make_eval_fn(
    env: Env, nets: Networks, cfg: PPOConfig, *, episode_length: int
) -> Callable[[Any, Any, jax.Array], dict[str, jax.Array]]:
    """Jitted (params, normalizer, key) -> eval metrics (eval_summary) of one deterministic
    episode per world of `env`, every world from a fresh reset (eval_episodes)."""

    def evaluate(params, normalizer, key):
        return eval_summary(*eval_episodes(env, nets, cfg, episode_length, params, normalizer,
                                           env.reset(key)))

    return jax.jit(evaluate)


def part_eval_programs(sub: Env, nets: Networks, cfg: PPOConfig, index: int, n_parts: int,
                       episode_length: int) -> dict[tuple, tuple[Callable, tuple]]:
    """Part `index`'s evaluation, for tracing in a worker process: {("eval", index): (jitted,
    abstract (params, normalizer, key))}, the jitted function returning eval_episodes' per-world
    results of the part. Its reset key is the part's key of jax.random.split(key, n_parts), as
    the whole env's reset splits it, so the parts' results concatenated (in part order) are
    make_eval_fn's episodes. `sub` as for part_programs."""
    key = jax.ShapeDtypeStruct((2,), jnp.uint32)
    raw = jax.eval_shape(lambda k: sub.reset_group(0, k), key)
    obs = jax.eval_shape(lambda r: jax.tree.map(lambda x: x[:1], sub.part_from_raw(r).obs), raw)
    params, normalizer = abstract_params(nets, obs)

    def run(params, normalizer, key):
        state = sub.part_from_raw(sub.reset_group(0, jax.random.split(key, n_parts)[index]))
        return eval_episodes(sub, nets, cfg, episode_length, params, normalizer, state)

    return {("eval", index): (jax.jit(run), (params, normalizer, key))}


__all__ = [
    "Batch",
    "EpisodeStats",
    "TrainFns",
    "TrainState",
    "Transition",
    "apply_grouped",
    "compute_gae",
    "init_normalizer",
    "eval_episodes",
    "eval_summary",
    "make_eval_fn",
    "make_mesh",
    "make_optimizer",
    "make_train_fns",
    "microbatch_count",
    "microbatch_grads",
    "minibatches",
    "morphology_groups",
    "normalize_obs",
    "part_eval_programs",
    "policy_outputs",
    "pool_key",
    "ppo_loss",
    "rollout",
    "sgd_epoch",
    "update_normalizer",
    "uses_pool",
]

