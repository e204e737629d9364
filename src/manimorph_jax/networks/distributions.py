"""Masked diagonal Gaussian over the padded action layout [..., N_MAX, A_SLOT].

The one place where sampling, log-probabilities and entropies are computed. Masked action
slots (act_mask False) contribute exactly 0 to log_prob, entropy and kl, whatever the
values in them (NaN and inf included; they are replaced before any arithmetic, so
gradients stay finite too). No tanh squashing: the env clips actions to [-1, 1].
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)


def _masked_total(x: jax.Array, act_mask: jax.Array) -> jax.Array:
    """Sums [..., N, A] over the last two axes where act_mask is True -> [...]."""
    return jnp.sum(jnp.where(act_mask, x, 0.0), axis=(-2, -1))


def log_prob(
    mean: jax.Array, log_std: jax.Array, action: jax.Array, act_mask: jax.Array
) -> jax.Array:
    """Log-density of `action` under N(mean, exp(log_std)^2), summed over active slots.

    Args:
      mean: [..., N, A] action means.
      log_std: log standard deviations, broadcastable to mean ([..., N, A] or [A]).
      action: [..., N, A] actions (unclipped samples).
      act_mask: [..., N, A] bool, active slots.

    Returns:
      [...] log-probabilities.
    """
    log_std = jnp.broadcast_to(log_std, mean.shape)
    safe_action = jnp.where(act_mask, action, 0.0)
    safe_mean = jnp.where(act_mask, mean, 0.0)
    safe_log_std = jnp.where(act_mask, log_std, 0.0)
    z = (safe_action - safe_mean) * jnp.exp(-safe_log_std)
    per_slot = -0.5 * jnp.square(z) - safe_log_std - _LOG_SQRT_2PI
    return _masked_total(per_slot, act_mask)


def entropy(log_std: jax.Array, act_mask: jax.Array) -> jax.Array:
    """Differential entropy summed over active slots.

    Args:
      log_std: log standard deviations, broadcastable to act_mask.
      act_mask: [..., N, A] bool.

    Returns:
      [...] entropies.
    """
    log_std = jnp.where(act_mask, jnp.broadcast_to(log_std, act_mask.shape), 0.0)
    return _masked_total(0.5 + _LOG_SQRT_2PI + log_std, act_mask)


def kl(
    mean_p: jax.Array,
    log_std_p: jax.Array,
    mean_q: jax.Array,
    log_std_q: jax.Array,
    act_mask: jax.Array,
) -> jax.Array:
    """KL(p || q) of two diagonal Gaussians summed over active slots -> [...]."""
    shape = act_mask.shape
    lp = jnp.where(act_mask, jnp.broadcast_to(log_std_p, shape), 0.0)
    lq = jnp.where(act_mask, jnp.broadcast_to(log_std_q, shape), 0.0)
    d = jnp.where(act_mask, mean_p, 0.0) - jnp.where(act_mask, mean_q, 0.0)
    per_slot = lq - lp + 0.5 * (jnp.exp(2.0 * (lp - lq)) + jnp.square(d) * jnp.exp(-2.0 * lq)) - 0.5
    return _masked_total(per_slot, act_mask)


def sample(key: jax.Array, mean: jax.Array, log_std: jax.Array,
           rows: tuple[int, int] | None = None) -> jax.Array:
    """Draws mean + exp(log_std) * eps, eps ~ N(0, 1), shaped like mean (float32).

    rows=(offset, total): `mean` holds rows offset.. of a batch of `total`; eps is drawn for
    the whole batch and sliced, so a part of the batch gets the samples the whole would.
    """
    if rows is None:
        eps = jax.random.normal(key, mean.shape, jnp.float32)
    else:
        offset, total = rows
        eps = jax.random.normal(key, (total,) + mean.shape[1:], jnp.float32)
        eps = eps[offset:offset + mean.shape[0]]
    return mean + jnp.exp(jnp.broadcast_to(log_std, mean.shape)) * eps


def mode(mean: jax.Array, log_std: jax.Array | None = None) -> jax.Array:
    """The deterministic action: the mean (log_std accepted for symmetry, unused)."""
    del log_std
    return mean
