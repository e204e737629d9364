"""Building blocks shared by the model families: masking, hypernetwork layers, attention.

Padding exactness: a real node's outputs are bitwise independent of the padded slots, both
of their values and of their number. Two rules make this structural:
  1. Inputs of non-graph slots are replaced by zeros with `jnp.where` (so NaN/inf there are
     harmless) before anything else; every cross-node operation (attention weights, masked
     means, the All Nodes concatenation) gives those slots weight exactly 0 with `jnp.where`.
  2. The trunks always compute on `max_nodes` slots: an observation with N < max_nodes slots
     is padded with masked slots inside the network and the outputs are sliced back to N.
     Rule 1 alone makes padded slots contribute exact zeros, but XLA:CPU picks GEMM and
     reduction kernels, and so the rounding of a real node's result, by array shape
     (measured: a [48, 16] @ [16, 32] GEMM rounds differently from the same rows inside a
     [64, 16] one). With a fixed internal shape the same kernels see the same numbers.
LayerNorm, Dense layers and generated weights act on each token alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp

from manimorph_jax.layout import NODE_TYPES, Obs

OBJECT_TYPE_INDEX = NODE_TYPES.index("object")
"""context[..., OBJECT_TYPE_INDEX] == 1 marks the object node (context[..., :4] is the
node-type one-hot base/joint/hand/object)."""

Initializer = Callable[..., jax.Array]


def compute_dtype(name: str) -> jnp.dtype:
    """Maps a config dtype name ("float32", "bfloat16") to a jnp dtype."""
    return {"float32": jnp.float32, "bfloat16": jnp.bfloat16}[name]


def uniform_init(half_width: float) -> Initializer:
    """U(-half_width, half_width) initializer (torch's `uniform_(-r, r)` as in MetaMorph)."""

    def init(key, shape, dtype=jnp.float32):
        return jax.random.uniform(key, shape, dtype, -half_width, half_width)

    return init


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean over the node axis of the nodes where `mask` is True; others weigh exactly 0.

    Args:
      x: [..., N, D] per-node values.
      mask: [..., N] bool.

    Returns:
      [..., D] mean over masked nodes; 0 where no node is masked in.
    """
    total = jnp.sum(jnp.where(mask[..., None], x, 0.0), axis=-2)
    count = jnp.sum(mask.astype(x.dtype), axis=-1)[..., None]
    return total / jnp.maximum(count, 1.0)


def check_obs(obs: Obs, f_obs: int, f_ctx: int, max_nodes: int) -> None:
    """Raises a one-line ValueError when `obs` does not match the network's sizes (trace time)."""
    if obs.tokens.ndim < 2 or obs.tokens.shape[-1] != f_obs:
        raise ValueError(f"obs.tokens must be [..., N, {f_obs}] (f_obs), got {obs.tokens.shape}")
    lead_n = obs.tokens.shape[:-1]
    if obs.context.shape != lead_n + (f_ctx,):
        raise ValueError(
            f"obs.context must be {lead_n + (f_ctx,)} (tokens' [..., N] and f_ctx), got "
            f"{obs.context.shape}"
        )
    if obs.node_mask.shape != lead_n:
        raise ValueError(f"obs.node_mask must be {lead_n}, got {obs.node_mask.shape}")
    if obs.task_id.shape != lead_n[:-1]:
        raise ValueError(f"obs.task_id must be {lead_n[:-1]}, got {obs.task_id.shape}")
    if lead_n[-1] > max_nodes:
        raise ValueError(
            f"observation has N={lead_n[-1]} node slots but the config allows max_nodes="
            f"{max_nodes}; raise max_nodes"
        )


def node_inputs(
    obs: Obs, late_fusion: bool, max_nodes: int
) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
    """Pads to max_nodes slots, zeroes non-graph slots, splits off the object for late fusion.

    Args:
      obs: observation with tokens [..., N, F], context [..., N, C], node_mask [..., N].
      late_fusion: if True the object node leaves the graph; its features are returned.
      max_nodes: internal node count (>= N); callers slice outputs back to N.

    Returns:
      tokens [..., M, F] and context [..., M, C] (zero outside the graph), graph_mask
      [..., M] (nodes the Transformer sees), object_features [..., F + C] (tokens and context
      of the object node; zeros unless late_fusion); M = max_nodes.
    """
    pad = max_nodes - obs.node_mask.shape[-1]

    def pad_nodes(x, axis):
        widths = [(0, 0)] * x.ndim
        widths[axis] = (0, pad)
        return jnp.pad(x, widths)

    node_mask = pad_nodes(obs.node_mask.astype(bool), -1)
    keep = node_mask[..., None]
    context = jnp.where(keep, pad_nodes(obs.context.astype(jnp.float32), -2), 0.0)
    tokens = jnp.where(keep, pad_nodes(obs.tokens.astype(jnp.float32), -2), 0.0)
    if not late_fusion:
        obj = jnp.zeros(tokens.shape[:-2] + (tokens.shape[-1] + context.shape[-1],), jnp.float32)
        return tokens, context, node_mask, obj
    is_object = node_mask & (context[..., OBJECT_TYPE_INDEX] > 0.5)
    graph_mask = node_mask & ~is_object
    both = jnp.concatenate([tokens, context], axis=-1)
    obj = jnp.sum(jnp.where(is_object[..., None], both, 0.0), axis=-2)
    keep = graph_mask[..., None]
    return jnp.where(keep, tokens, 0.0), jnp.where(keep, context, 0.0), graph_mask, obj


def task_one_hot(task_id: jax.Array, num_tasks: int, n: int) -> jax.Array:
    """[...] int task ids -> [..., n, num_tasks] one-hot repeated on every node."""
    oh = jax.nn.one_hot(task_id, num_tasks, dtype=jnp.float32)
    return jnp.broadcast_to(oh[..., None, :], task_id.shape + (n, num_tasks))


def dense(
    features: int,
    dtype: jnp.dtype,
    name: str,
    kernel_init: Initializer | None = None,
    bias_init: Initializer | None = None,
) -> nn.Dense:
    """nn.Dense with float32 params and `dtype` compute (inits: lecun normal / zeros)."""
    return nn.Dense(
        features,
        dtype=dtype,
        param_dtype=jnp.float32,
        kernel_init=kernel_init or nn.initializers.lecun_normal(),
        bias_init=bias_init or nn.initializers.zeros,
        name=name,
    )


class MLP(nn.Module):
    """Dense + ReLU stack over the last axis; float32 between layers.

    Attributes:
      features: layer widths.
      activate_final: add a ReLU after the last layer.
      dtype: compute dtype.
      last_kernel_init: initializer of the last layer's kernel (lecun normal if None).
      last_bias_init: initializer of the last layer's bias (zeros if None).
    """

    features: Sequence[int]
    activate_final: bool = False
    dtype: jnp.dtype = jnp.float32
    last_kernel_init: Initializer | None = None
    last_bias_init: Initializer | None = None

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        """[..., K] -> [..., features[-1]] float32."""
        n = len(self.features)
        for i, width in enumerate(self.features):
            last = i == n - 1
            layer = dense(
                width,
                self.dtype,
                f"dense_{i}",
                self.last_kernel_init if last else None,
                self.last_bias_init if last else None,
            )
            x = layer(x).astype(jnp.float32)
            if not last or self.activate_final:
                x = nn.relu(x)
        return x


class ContextEncoder(nn.Module):
    """Per-node context encoder: Dense(U(-r, r)) + ReLU, then `layers` x (Dense + ReLU).

    Attributes:
      features: embedding width.
      layers: hidden layers after the input layer.
      init_range: uniform half-width of the input layer (ModuMorph's HN_EMBED_INIT 0.1).
      dtype: compute dtype.
    """

    features: int
    layers: int = 1
    init_range: float = 0.1
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(self, context: jax.Array) -> jax.Array:
        """[..., N, C] -> [..., N, features]."""
        x = dense(self.features, self.dtype, "embed", uniform_init(self.init_range))(context)
        x = nn.relu(x.astype(jnp.float32))
        for i in range(self.layers):
            x = nn.relu(dense(self.features, self.dtype, f"dense_{i}")(x).astype(jnp.float32))
        return x


class HyperLinear(nn.Module):
    """Generates per-node linear-layer weights from the node context (a hypernetwork).

    W(c) = reshape(A c + a) and b(c) = B c + b. A and B start at zero and `a` uniform, so at
    init every node gets the same weights a (ModuMorph's init, after Chang et al. 2023); the
    layer becomes morphology-specific only as A, B learn. Calling the module generates the
    weights of every node once; `apply_generated` applies them to that node's features.

    Attributes:
      features_in: input width of the generated layer.
      features_out: output width of the generated layer.
      init_range: uniform half-width of `a`.
      dtype: compute dtype.
    """

    features_in: int
    features_out: int
    init_range: float
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(self, c: jax.Array) -> tuple[jax.Array, jax.Array]:
        """[..., N, Dc] context embeddings -> W [..., N, in, out] (dtype), b [..., N, out] (f32)."""
        w = dense(
            self.features_in * self.features_out,
            self.dtype,
            "weight",
            nn.initializers.zeros,
            uniform_init(self.init_range),
        )(c)
        b = dense(self.features_out, self.dtype, "bias", nn.initializers.zeros)(c)
        w = w.reshape(c.shape[:-1] + (self.features_in, self.features_out))
        return w, b.astype(jnp.float32)


def apply_generated(wb: Any, x: jax.Array, is_own: jax.Array | None = None) -> jax.Array:
    """Applies generated per-node weights: [..., N, in] -> [..., N, out] float32.

    Args:
      wb: (W [..., N, in, out], b [..., N, out]) from HyperLinear. W may have a world axis of
        size 1 where x has many (W [G, 1, N, in, out] for x [G, m, N, in]: one morphology per
        group, see `context_embeddings`); each (group, node) is then one [m, in] @ [in, out]
        matmul instead of m matrix-vector products. With `is_own`, wb is a pair (shared, own)
        of such (W, b): `shared` for every node of the group, `own` ([G, m, in, out]) the
        per-world weights of the node marked in is_own.
      x: [..., N, in] node features.
      is_own: optional [..., N] bool, True at the one node per world (at most) that uses
        its own weights.
    """
    if is_own is not None:
        shared, own = wb
        y = apply_generated(shared, x)
        x_own = jnp.sum(jnp.where(is_own[..., None], x, 0.0), axis=-2)
        y_own = apply_generated(own, x_own)
        return jnp.where(is_own[..., None], y_own[..., None, :], y)
    w, b = wb
    x = x.astype(w.dtype)
    if w.ndim >= 4 and w.ndim == x.ndim + 1 and w.shape[-4] == 1 and x.shape[-3] != 1:
        y = jnp.einsum("...mni,...nio->...mno", x, w[..., 0, :, :, :],
                       preferred_element_type=jnp.float32)
    else:
        y = jnp.einsum("...i,...io->...o", x, w, preferred_element_type=jnp.float32)
    return y + b


def context_embeddings(
    encoder: nn.Module, context: jax.Array, mask: jax.Array, shared: bool
) -> tuple[jax.Array, Any, jax.Array | None]:
    """The node context embeddings a trunk's hypernetworks are generated from.

    Args:
      encoder: the trunk's ContextEncoder.
      context: [..., N, C] node context (zero outside the graph).
      mask: [..., N] graph nodes.
      shared: the batch is [..., G, m] (groups, worlds) and every world of a group has the
        same context and mask except the object node's context row (e.g. Lift's sampled cube
        size): embed the group's first world for all nodes and each world's object row, so
        the hypernetworks run once per group (plus once per world for the object node).

    Returns:
      (c, c_gen, is_obj): c [..., N, Dc] each world's embeddings (zero outside the graph);
      c_gen what `generate` takes: c, or (c_first [..., G, 1, N, Dc], c_obj [..., G, m, Dc])
      when shared; is_obj [..., N] the object node when shared, else None.
    """
    if not shared:
        c = jnp.where(mask[..., None], encoder(context), 0.0)
        return c, c, None
    if context.ndim < 4:
        raise ValueError(f"shared context needs [groups, worlds, N, C] inputs, got {context.shape}")
    c_first = jnp.where(mask[..., :1, :, None], encoder(context[..., :1, :, :]), 0.0)
    is_obj = mask & (context[..., OBJECT_TYPE_INDEX] > 0.5)
    c_obj = encoder(jnp.sum(jnp.where(is_obj[..., None], context, 0.0), axis=-2))
    c = jnp.where(is_obj[..., None], c_obj[..., None, :], c_first)
    return c, (c_first, c_obj), is_obj


def generate(layer: nn.Module, c_gen: Any) -> Any:
    """Runs a HyperLinear on `context_embeddings`' c_gen: its (W, b), or the pair (shared,
    own) of them when c_gen is a (c_first, c_obj) pair (see apply_generated)."""
    if isinstance(c_gen, tuple):
        return layer(c_gen[0]), layer(c_gen[1])
    return layer(c_gen)


class MaskedAttention(nn.Module):
    """Multi-head attention over node tokens with a key-padding mask.

    Queries and keys come from `qk_in` (the tokens, or a context embedding for ModuMorph's
    fixed attention); values from `v_in`. Masked keys get softmax weight exactly 0 and their
    values are zeroed, so NaN/inf can never leak from a padded slot.

    Attributes:
      d_model: output width (and q/k/v width).
      num_heads: heads; d_model % num_heads == 0.
      dtype: compute dtype of the projections.
    """

    d_model: int
    num_heads: int
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(self, qk_in: jax.Array, v_in: jax.Array, mask: jax.Array) -> jax.Array:
        """Attends over nodes.

        Args:
          qk_in: [..., N, Dq] query/key source.
          v_in: [..., N, D] value source.
          mask: [..., N] bool, True for keys that may be attended to.

        Returns:
          [..., N, d_model] float32.
        """
        h, dh = self.num_heads, self.d_model // self.num_heads

        def proj(x, name):
            y = dense(self.d_model, self.dtype, name)(x)
            return y.reshape(y.shape[:-1] + (h, dh))

        q, k, v = proj(qk_in, "query"), proj(qk_in, "key"), proj(v_in, "value")
        logits = jnp.einsum("...qhd,...khd->...hqk", q, k, preferred_element_type=jnp.float32)
        logits = logits / math.sqrt(dh)
        key_mask = mask[..., None, None, :]
        logits = jnp.where(key_mask, logits, -jnp.inf)
        peak = jnp.max(logits, axis=-1, keepdims=True)
        peak = jnp.where(jnp.isfinite(peak), peak, 0.0)  # worlds without any real node
        e = jnp.where(key_mask, jnp.exp(logits - peak), 0.0)
        denom = jnp.sum(e, axis=-1, keepdims=True)
        p = e / jnp.where(denom > 0, denom, 1.0)
        v = jnp.where(mask[..., None, None], v, jnp.zeros((), v.dtype))
        out = jnp.einsum(
            "...hqk,...khd->...qhd", p.astype(self.dtype), v, preferred_element_type=jnp.float32
        )
        out = out.reshape(out.shape[:-2] + (self.d_model,))
        return dense(self.d_model, self.dtype, "out")(out).astype(jnp.float32)


class EncoderLayer(nn.Module):
    """Pre-LayerNorm Transformer encoder layer (MetaMorph's TransformerEncoderLayerResidual).

    h = h + Attn(LN(h) or LN(ctx), LN(h)); h = h + FF(LN(h)).
    """

    d_model: int
    num_heads: int
    ff_dim: int
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(
        self, h: jax.Array, mask: jax.Array, attn_context: jax.Array | None = None
    ) -> jax.Array:
        """[..., N, D] tokens, [..., N] mask, optional [..., N, Dc] context -> [..., N, D]."""
        x = nn.LayerNorm(name="norm_attn")(h)
        qk = x if attn_context is None else nn.LayerNorm(name="norm_context")(attn_context)
        h = h + MaskedAttention(self.d_model, self.num_heads, self.dtype, name="attn")(qk, x, mask)
        x = nn.LayerNorm(name="norm_ff")(h)
        x = nn.relu(dense(self.ff_dim, self.dtype, "ff_in")(x).astype(jnp.float32))
        return h + dense(self.d_model, self.dtype, "ff_out")(x).astype(jnp.float32)


class Encoder(nn.Module):
    """A stack of `num_layers` EncoderLayers; non-graph tokens are re-zeroed after each."""

    d_model: int
    num_layers: int
    num_heads: int
    ff_dim: int
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(
        self, h: jax.Array, mask: jax.Array, attn_context: jax.Array | None = None
    ) -> jax.Array:
        """[..., N, D] tokens, [..., N] mask, optional [..., N, Dc] context -> [..., N, D]."""
        for i in range(self.num_layers):
            h = EncoderLayer(
                self.d_model, self.num_heads, self.ff_dim, self.dtype, name=f"layer_{i}"
            )(h, mask, attn_context)
            h = jnp.where(mask[..., None], h, 0.0)
        return h


class ObjectEncoder(nn.Module):
    """Late-fusion object encoder: MLP over the object node's [tokens, context]."""

    features: Sequence[int]
    dtype: jnp.dtype = jnp.float32

    @nn.compact
    def __call__(self, obj: jax.Array, n: int) -> jax.Array:
        """[..., F + C] -> [..., n, features[-1]] (the same vector on every node)."""
        e = MLP(tuple(self.features), activate_final=True, dtype=self.dtype, name="mlp")(obj)
        return jnp.broadcast_to(e[..., None, :], e.shape[:-1] + (n, e.shape[-1]))
