"""ManiMorph and All Nodes: hypernetwork node Transformer with a global FiLM task adapter.

    c_i     = ContextEncoder(context_i)                          per node, [Dc]
    x_i     = HN_embed(c_i)(tokens_i) * sqrt(D)                  generated per-node embedding
    h       = Encoder(x; q, k from LN(ContextEncoder_attn(context)) if context_attention)
    g, b    = HN_task(masked_mean_i c_i, e_task)                 "mean"      (ManiMorph)
            = HN_task(concat_i c_i (zero-padded), e_task)        "all_nodes" (All Nodes)
    h_i     = (1 + g) * h_i + b     (the last HN_task layer starts at zero: identity at init)
    out_i   = HN_decoder(c_i)([h_i, object_features if late_fusion])
"""

from __future__ import annotations

import math
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp

from manimorph_jax.layout import Obs
from manimorph_jax.networks import common
from manimorph_jax.networks.configs import ManiMorphConfig


def hyper_decoder_weights(c_gen: Any, d_in: int, cfg: Any, out_dim: int, dtype: jnp.dtype) -> list:
    """Generates the per-node decoder layers from the node context embeddings.

    Call it inside a compact module: its HyperLinear layers become that module's children.

    Args:
      c_gen: [..., N, Dc] context embeddings, or common.context_embeddings' (c_first, c_obj)
        pair (then each layer is a (shared, own) pair, see common.apply_generated).
      d_in: decoder input width.
      cfg: a family config (decoder_hidden, embed_init, decoder_init).
      out_dim: output width per node.
      dtype: compute dtype.

    Returns:
      One (W [..., N, in, out], b [..., N, out]) (or pair of them) per decoder layer.
    """
    widths = (d_in,) + tuple(cfg.decoder_hidden) + (out_dim,)
    layers = []
    for i in range(len(widths) - 1):
        last = i == len(widths) - 2
        init = cfg.decoder_init if last else cfg.embed_init
        layer = common.HyperLinear(widths[i], widths[i + 1], init, dtype, name=f"hn_decoder_{i}")
        layers.append(common.generate(layer, c_gen))
    return layers


def node_context(cfg: Any, context: jax.Array, mask: jax.Array, dtype: jnp.dtype, shared: bool,
                 return_cache: bool) -> tuple:
    """A hypernetwork trunk's node context embeddings (module "context_encoder"; call it inside
    a compact module): common.context_embeddings' (c, c_gen, is_obj)."""
    if shared and return_cache:
        raise ValueError("return_cache needs shared=False (the cache is per world)")
    encoder = common.ContextEncoder(cfg.context_dim, cfg.context_layers, cfg.embed_init, dtype,
                                    name="context_encoder")
    return common.context_embeddings(encoder, context, mask, shared)


def apply_decoder(layers: list, x: jax.Array, is_own: jax.Array | None = None) -> jax.Array:
    """Runs generated decoder layers (ReLU between them): [..., N, in] -> [..., N, out]
    (is_own: see common.apply_generated)."""
    for i, wb in enumerate(layers):
        x = common.apply_generated(wb, x, is_own)
        if i < len(layers) - 1:
            x = nn.relu(x)
    return x


class TaskFiLM(nn.Module):
    """HN_task: global FiLM parameters from the morphology embedding and the task.

    Attributes:
      cfg: the ManiMorph config (variant, widths, max_nodes).
      d_model: FiLM width.
      num_tasks: number of task ids.
    """

    cfg: ManiMorphConfig
    d_model: int
    num_tasks: int

    @nn.compact
    def __call__(
        self, c: jax.Array, mask: jax.Array, task_id: jax.Array
    ) -> tuple[jax.Array, jax.Array]:
        """Computes gamma, beta.

        Args:
          c: [..., N, Dc] context embeddings; N == max_nodes for "all_nodes".
          mask: [..., N] graph nodes (others get weight exactly 0).
          task_id: [...] int task ids.

        Returns:
          gamma, beta: [..., D] each; gamma == 1 and beta == 0 at init.
        """
        if self.cfg.variant == "mean":
            morph = common.masked_mean(c, mask)
        else:
            if c.shape[-2] != self.cfg.max_nodes:
                raise ValueError(
                    f"All Nodes FiLM needs max_nodes={self.cfg.max_nodes} slots, got {c.shape[-2]}"
                )
            morph = jnp.where(mask[..., None], c, 0.0).reshape(c.shape[:-2] + (-1,))
        e_task = nn.Embed(self.num_tasks, self.cfg.task_embed_dim, name="task_embed")(task_id)
        x = jnp.concatenate([morph, e_task], axis=-1)
        out = common.MLP(
            tuple(self.cfg.film_widths) + (2 * self.d_model,),
            dtype=jnp.float32,  # per world, cheap: keep the modulation in float32
            last_kernel_init=nn.initializers.zeros,
            last_bias_init=nn.initializers.zeros,
            name="mlp",
        )(x)
        delta_gamma, beta = jnp.split(out, 2, axis=-1)
        return 1.0 + delta_gamma, beta


class ManiMorphTrunk(nn.Module):
    """Per-node outputs of ManiMorph / All Nodes.

    Attributes:
      cfg: ManiMorphConfig.
      f_obs: token features F.
      f_ctx: context features C (context[..., :4] is the node-type one-hot).
      num_tasks: number of task ids.
      out_dim: outputs per node (A_SLOT for the policy, 1 for the value).
    """

    cfg: ManiMorphConfig
    f_obs: int
    f_ctx: int
    num_tasks: int
    out_dim: int

    @nn.compact
    def __call__(
        self, obs: Obs, cache: dict[str, Any] | None = None, return_cache: bool = False,
        shared: bool = False,
    ) -> Any:
        """Runs the trunk.

        Args:
          obs: Obs with tokens [..., N, F], context [..., N, C], node_mask [..., N], task_id [...].
          cache: the morphology cache of these worlds (from return_cache=True); skips the
            context-only computations.
          return_cache: return the morphology cache instead of the outputs.
          shared: obs is [..., G, m] (groups x worlds) and a group's worlds share their
            context except the object node's row (common.context_embeddings): the
            hypernetworks run once per group. The same function as shared=False, cheaper.

        Returns:
          out [..., M, out_dim] (zero outside the graph), graph_mask [..., M], on the
          M = max_nodes internal slots (the first N are the observation's); or the cache:
          every tensor that depends only on context, node_mask and task_id (generated
          embedding and decoder weights, attention context, FiLM gamma/beta).
        """
        cfg = self.cfg
        dtype = common.compute_dtype(cfg.dtype)
        tokens, context, mask, obj = common.node_inputs(obs, cfg.late_fusion, cfg.max_nodes)
        n = tokens.shape[-2]  # == max_nodes
        d_dec = cfg.d_model + (cfg.object_hidden[-1] if cfg.late_fusion else 0)
        is_obj = None
        if cache is None:
            c, c_gen, is_obj = node_context(cfg, context, mask, dtype, shared, return_cache)
            cache = {
                "embed": common.generate(common.HyperLinear(
                    self.f_obs, cfg.d_model, cfg.embed_init, dtype, name="hn_embed"), c_gen),
                "decoder": hyper_decoder_weights(c_gen, d_dec, cfg, self.out_dim, dtype),
                "attn_context": None,
                "film": None,
            }
            if cfg.context_attention:
                cache["attn_context"] = common.ContextEncoder(
                    cfg.d_model, 2, cfg.embed_init, dtype, name="attention_context"
                )(context)
            if cfg.film:
                film = TaskFiLM(cfg, cfg.d_model, self.num_tasks, name="film")
                cache["film"] = film(c, mask, obs.task_id)
            if return_cache:
                return cache
        elif shared:
            raise ValueError("shared=True computes its own morphology cache; pass cache=None")
        h = common.apply_generated(cache["embed"], tokens, is_obj)
        if cfg.embed_scale:
            h = h * math.sqrt(cfg.d_model)
        h = jnp.where(mask[..., None], h, 0.0)
        h = common.Encoder(
            cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim, dtype, name="encoder"
        )(h, mask, cache["attn_context"])
        if cache["film"] is not None:
            gamma, beta = cache["film"]
            h = gamma[..., None, :] * h + beta[..., None, :]
        if cfg.late_fusion:
            obj_enc = common.ObjectEncoder(cfg.object_hidden, dtype, name="object_encoder")(obj, n)
            h = jnp.concatenate([h, obj_enc], axis=-1)
        out = apply_decoder(cache["decoder"], h, is_obj)
        return jnp.where(mask[..., None], out, 0.0), mask
