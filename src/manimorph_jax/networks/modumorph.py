"""ModuMorph baseline (Xiong et al. 2023), with the object as a graph node.

    c_i   = ContextEncoder(context_i)
    x_i   = HN_embed(c_i)([tokens_i, one_hot(task)]) * sqrt(D)     task id as a direct input
    h     = Encoder(x; queries/keys from LN(ContextEncoder_attn(context)), values from LN(h))
    out_i = HN_decoder(c_i)([h_i, object_features if late_fusion])

No position embedding: permuting the real nodes (with their context) permutes the outputs.
"""

from __future__ import annotations

import math
from typing import Any

import flax.linen as nn
import jax.numpy as jnp

from manimorph_jax.layout import Obs
from manimorph_jax.networks import common
from manimorph_jax.networks.configs import ModuMorphConfig
from manimorph_jax.networks.manimorph import apply_decoder, hyper_decoder_weights, node_context


class ModuMorphTrunk(nn.Module):
    """Per-node outputs of ModuMorph.

    Attributes:
      cfg: ModuMorphConfig.
      f_obs: token features F.
      f_ctx: context features C.
      num_tasks: number of task ids (one-hot appended to every token).
      out_dim: outputs per node.
    """

    cfg: ModuMorphConfig
    f_obs: int
    f_ctx: int
    num_tasks: int
    out_dim: int

    @nn.compact
    def __call__(
        self, obs: Obs, cache: dict[str, Any] | None = None, return_cache: bool = False,
        shared: bool = False,
    ) -> Any:
        """Runs the trunk (see ManiMorphTrunk for `cache`, `return_cache` and `shared`).

        Returns:
          out [..., M, out_dim] (zero outside the graph), graph_mask [..., M] on the
          M = max_nodes internal slots (the first N are the observation's); or the cache.
        """
        cfg = self.cfg
        dtype = common.compute_dtype(cfg.dtype)
        tokens, context, mask, obj = common.node_inputs(obs, cfg.late_fusion, cfg.max_nodes)
        n = tokens.shape[-2]  # == max_nodes
        x = jnp.concatenate([tokens, common.task_one_hot(obs.task_id, self.num_tasks, n)], -1)
        d_dec = cfg.d_model + (cfg.object_hidden[-1] if cfg.late_fusion else 0)
        is_obj = None
        if cache is None:
            _, c_gen, is_obj = node_context(cfg, context, mask, dtype, shared, return_cache)
            cache = {
                "embed": common.generate(common.HyperLinear(
                    x.shape[-1], cfg.d_model, cfg.embed_init, dtype, name="hn_embed"), c_gen),
                "decoder": hyper_decoder_weights(c_gen, d_dec, cfg, self.out_dim, dtype),
                "attn_context": common.ContextEncoder(
                    cfg.d_model,
                    cfg.attention_context_layers,
                    cfg.embed_init,
                    dtype,
                    name="attention_context",
                )(context),
            }
            if return_cache:
                return cache
        elif shared:
            raise ValueError("shared=True computes its own morphology cache; pass cache=None")
        h = common.apply_generated(cache["embed"], x, is_obj)
        if cfg.embed_scale:
            h = h * math.sqrt(cfg.d_model)
        h = jnp.where(mask[..., None], h, 0.0)
        h = common.Encoder(
            cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim, dtype, name="encoder"
        )(h, mask, cache["attn_context"])
        if cfg.late_fusion:
            obj_enc = common.ObjectEncoder(cfg.object_hidden, dtype, name="object_encoder")(obj, n)
            h = jnp.concatenate([h, obj_enc], axis=-1)
        out = apply_decoder(cache["decoder"], h, is_obj)
        return jnp.where(mask[..., None], out, 0.0), mask
