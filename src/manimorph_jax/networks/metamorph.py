"""MetaMorph baseline (Gupta et al. 2022), with the object as a graph node.

    x_i   = Dense([tokens_i, context_i, one_hot(task)]) * sqrt(D) + P_i    shared embedding,
                                                                         learned position P
    h     = Encoder(x)                                                   self-attention
    out_i = MLP([h_i, object_features if late_fusion])                   shared decoder
"""

from __future__ import annotations

import math
from typing import Any

import flax.linen as nn
import jax.numpy as jnp

from manimorph_jax.layout import Obs
from manimorph_jax.networks import common
from manimorph_jax.networks.configs import MetaMorphConfig


class MetaMorphTrunk(nn.Module):
    """Per-node outputs of MetaMorph.

    Attributes:
      cfg: MetaMorphConfig.
      f_obs: token features F.
      f_ctx: context features C (concatenated to the tokens: MetaMorph's context input).
      num_tasks: number of task ids (one-hot appended to every token).
      out_dim: outputs per node.
    """

    cfg: MetaMorphConfig
    f_obs: int
    f_ctx: int
    num_tasks: int
    out_dim: int

    @nn.compact
    def __call__(
        self, obs: Obs, cache: dict[str, Any] | None = None, return_cache: bool = False,
        shared: bool = False,
    ) -> Any:
        """Obs ([..., N, ...]) -> out [..., M, out_dim] (zero off the graph), graph_mask [..., M].

        M = max_nodes internal slots; the first N are the observation's. MetaMorph has no
        context-only computation worth caching: its cache is empty and ignored, and `shared`
        (see ManiMorphTrunk) changes nothing.
        """
        del shared
        if return_cache:
            return {}
        cfg = self.cfg
        dtype = common.compute_dtype(cfg.dtype)
        tokens, context, mask, obj = common.node_inputs(obs, cfg.late_fusion, cfg.max_nodes)
        n = tokens.shape[-2]  # == max_nodes
        task = common.task_one_hot(obs.task_id, self.num_tasks, n)
        x = jnp.concatenate([tokens, context, task], axis=-1)
        h = common.dense(cfg.d_model, dtype, "embed", common.uniform_init(cfg.embed_init))(x)
        h = h.astype(jnp.float32)
        if cfg.embed_scale:
            h = h * math.sqrt(cfg.d_model)
        # MetaMorph initialises its learned position embedding with torch.randn (std 1).
        pos = self.param("pos_embedding", nn.initializers.normal(1.0), (cfg.max_nodes, cfg.d_model))
        h = jnp.where(mask[..., None], h + pos, 0.0)
        h = common.Encoder(
            cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim, dtype, name="encoder"
        )(h, mask)
        if cfg.late_fusion:
            obj_enc = common.ObjectEncoder(cfg.object_hidden, dtype, name="object_encoder")(obj, n)
            h = jnp.concatenate([h, obj_enc], axis=-1)
        out = common.MLP(
            tuple(cfg.decoder_hidden) + (self.out_dim,),
            dtype=dtype,
            last_kernel_init=common.uniform_init(cfg.decoder_init),
            name="decoder",
        )(h)
        return jnp.where(mask[..., None], out, 0.0), mask
