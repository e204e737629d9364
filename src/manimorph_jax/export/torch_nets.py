"""Pure-torch mirrors of manimorph_jax's Flax policy and value networks.

This file imports torch and the standard library only (no jax, no flax, no manimorph_jax
module), so it can be copied next to an exported policy, or read back from the policy file
itself (`load_torch_nets`), and used on a machine that has nothing but torch:

    from torch_nets import ActorCritic
    net = ActorCritic(meta["network"])          # the "network" entry of <policy>.json
    net.load_state_dict(torch.load("<policy>.state_dict.pt")["actor_critic"])
    mean, log_std, value = net(tokens, context, node_mask, task_id)

Every module mirrors one of manimorph_jax/networks (common.py, manimorph.py, metamorph.py,
modumorph.py, networks.py) operation for operation: Flax's LayerNorm (epsilon 1e-6, variance
E[x^2] - E[x]^2 clipped at 0), exact ReLU, attention logits divided by sqrt(head dim) with
masked keys at weight exactly 0, hypernetwork-generated per-node weights, the FiLM task
adapter (gamma = 1 + delta), the late-fusion object encoder, the inside padding to
`max_nodes` slots and the re-zeroing of non-graph slots. Submodule and parameter names follow
the Flax parameter tree ("policy.trunk.encoder.layer_0.attn.query.weight"), with Dense
kernels transposed into nn.Linear's [out, in] weights, LayerNorm "scale" and Embed
"embedding" stored as "weight".

Compute is float32. A network trained with `dtype="bfloat16"` runs here in float32 (its
parameters are float32 in Flax too); outputs then differ from the Flax forward by the
bfloat16 rounding Flax applied.

`ExportedPolicy` is the module that `python -m manimorph_jax.export` traces with
torch.export: the actor-critic with the observation normaliser and one robot/task's static
morphology (context, node mask, task id) stored as buffers. See docs/EXPORT.md.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

N_MAX = 12
"""Node slots per world (manimorph_jax.layout.N_MAX)."""
A_SLOT = 7
"""Action slots per node (manimorph_jax.layout.A_SLOT)."""
NODE_TYPES = ("base", "joint", "hand", "object")
OBJECT_TYPE_INDEX = 3
"""context[..., 3] == 1 marks the object node (late fusion removes it from the graph)."""
LAYER_NORM_EPS = 1e-6
"""flax.linen.LayerNorm's default epsilon."""
FAMILIES = ("manimorph", "all_nodes", "metamorph", "modumorph")
CONFIG_CLASSES = ("ManiMorphConfig", "MetaMorphConfig", "ModuMorphConfig")

_DEFAULTS: dict[str, Any] = {
    # _TrunkConfig defaults (networks/configs.py); a saved config normally has every field.
    "d_model": 128,
    "num_layers": 5,
    "num_heads": 2,
    "ff_dim": 1024,
    "decoder_hidden": (),
    "late_fusion": False,
    "object_hidden": (64,),
    "embed_scale": True,
    "max_nodes": N_MAX,
    "dtype": "float32",
    # ManiMorph
    "variant": "mean",
    "film": True,
    "context_attention": True,
    "context_dim": 128,
    "context_layers": 1,
    "task_embed_dim": 64,
    "film_hidden": None,
    # ModuMorph
    "attention_context_layers": 2,
}


class NetConfig:
    """The network config of an export (a plain-attribute view of the saved JSON).

    Args:
      spec: {"config": {"__class__": "ManiMorphConfig", <dataclass fields>}, "f_obs": F,
        "f_ctx": C, "num_tasks": T} (the "network" entry written by the exporter).
    """

    def __init__(self, spec: dict[str, Any]):
        cfg = dict(spec["config"])
        cls = cfg.pop("__class__", None)
        if cls not in CONFIG_CLASSES:
            raise ValueError(f"unknown network config class {cls!r}; valid: {', '.join(CONFIG_CLASSES)}")
        self.cls = cls
        values = {**_DEFAULTS, **cfg}
        for k, v in values.items():
            setattr(self, k, tuple(v) if isinstance(v, list) else v)
        self.f_obs = int(spec["f_obs"])
        self.f_ctx = int(spec["f_ctx"])
        self.num_tasks = int(spec["num_tasks"])
        if cls == "ManiMorphConfig":
            if self.variant not in ("mean", "all_nodes"):
                raise ValueError(f"unknown ManiMorph variant {self.variant!r}; valid: mean, all_nodes")
            self.family = "manimorph" if self.variant == "mean" else "all_nodes"
        else:
            self.family = "metamorph" if cls == "MetaMorphConfig" else "modumorph"
        if self.d_model % self.num_heads:
            raise ValueError(f"num_heads={self.num_heads} must divide d_model={self.d_model}")

    @property
    def film_widths(self) -> tuple[int, ...]:
        if self.film_hidden is not None:
            return tuple(self.film_hidden)
        return (64, 64) if self.variant == "mean" else (256, 128, 64)


# ----------------------------------------------------------------------------- helpers


def masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """[..., N, D], [..., N] bool -> [..., D] mean over masked nodes (0 where none)."""
    total = torch.where(mask[..., None], x, torch.zeros_like(x)).sum(dim=-2)
    count = mask.to(x.dtype).sum(dim=-1)[..., None]
    return total / torch.clamp(count, min=1.0)


def task_one_hot(task_id: torch.Tensor, num_tasks: int, n: int) -> torch.Tensor:
    """[...] int ids -> [..., n, num_tasks] float one-hot on every node (zeros out of range)."""
    classes = torch.arange(num_tasks, device=task_id.device)
    oh = (task_id[..., None] == classes).to(torch.float32)
    return oh[..., None, :].expand(*task_id.shape, n, num_tasks)


def _pad_nodes(x: torch.Tensor, pad: int, axis: int) -> torch.Tensor:
    if pad == 0:
        return x
    shape = list(x.shape)
    shape[axis] = pad
    return torch.cat([x, x.new_zeros(shape)], dim=axis)


def node_inputs(
    tokens: torch.Tensor,
    context: torch.Tensor,
    node_mask: torch.Tensor,
    late_fusion: bool,
    max_nodes: int,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """networks.common.node_inputs: pad to max_nodes, zero non-graph slots, split the object.

    Args:
      tokens: [..., N, F].  context: [..., N, C].  node_mask: [..., N] (bool or 0/1).
      late_fusion: remove the object node from the graph and return its features.
      max_nodes: internal slot count M >= N.

    Returns:
      tokens [..., M, F], context [..., M, C] (zero off the graph), graph_mask [..., M] bool,
      object features [..., F + C] (zeros unless late_fusion).
    """
    pad = max_nodes - node_mask.shape[-1]
    node_mask = _pad_nodes(node_mask.to(torch.bool), pad, -1)
    keep = node_mask[..., None]
    context = _pad_nodes(context.to(torch.float32), pad, -2)
    tokens = _pad_nodes(tokens.to(torch.float32), pad, -2)
    context = torch.where(keep, context, torch.zeros_like(context))
    tokens = torch.where(keep, tokens, torch.zeros_like(tokens))
    if not late_fusion:
        obj = tokens.new_zeros(tokens.shape[:-2] + (tokens.shape[-1] + context.shape[-1],))
        return tokens, context, node_mask, obj
    is_object = node_mask & (context[..., OBJECT_TYPE_INDEX] > 0.5)
    graph_mask = node_mask & ~is_object
    both = torch.cat([tokens, context], dim=-1)
    obj = torch.where(is_object[..., None], both, torch.zeros_like(both)).sum(dim=-2)
    keep = graph_mask[..., None]
    tokens = torch.where(keep, tokens, torch.zeros_like(tokens))
    context = torch.where(keep, context, torch.zeros_like(context))
    return tokens, context, graph_mask, obj


def apply_generated(wb: tuple[torch.Tensor, torch.Tensor], x: torch.Tensor) -> torch.Tensor:
    """Per-node generated weights: x [..., N, in], W [..., N, in, out], b [..., N, out]."""
    w, b = wb
    return torch.matmul(x.unsqueeze(-2), w).squeeze(-2) + b


# ----------------------------------------------------------------------------- layers


class LayerNorm(nn.Module):
    """flax.linen.LayerNorm over the last axis (epsilon 1e-6, fast variance clipped at 0).

    As in Flax the variance is E[x^2] - E[x]^2: a row whose mean is far larger than its spread
    loses precision in float32 in both frameworks (differently); the encoder's rows are not such.
    """

    def __init__(self, features: int, eps: float = LAYER_NORM_EPS):
        super().__init__()
        self.eps = eps
        self.weight = nn.Parameter(torch.ones(features))
        self.bias = nn.Parameter(torch.zeros(features))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mu = x.mean(dim=-1, keepdim=True)
        mu2 = (x * x).mean(dim=-1, keepdim=True)
        var = torch.clamp(mu2 - mu * mu, min=0.0)
        return (x - mu) * (torch.rsqrt(var + self.eps) * self.weight) + self.bias


class MLP(nn.Module):
    """common.MLP: Linear + ReLU stack (children "dense_0", "dense_1", ...)."""

    def __init__(self, in_features: int, features: Sequence[int], activate_final: bool = False):
        super().__init__()
        self.activate_final = activate_final
        self.n_layers = len(features)
        for i, width in enumerate(features):
            self.add_module(f"dense_{i}", nn.Linear(in_features, width))
            in_features = width
        self.out_features = in_features

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        for i in range(self.n_layers):
            x = getattr(self, f"dense_{i}")(x)
            if i < self.n_layers - 1 or self.activate_final:
                x = F.relu(x)
        return x


class ContextEncoder(nn.Module):
    """common.ContextEncoder: "embed" Linear + ReLU, then `layers` x ("dense_i" + ReLU)."""

    def __init__(self, in_features: int, features: int, layers: int):
        super().__init__()
        self.embed = nn.Linear(in_features, features)
        self.n_layers = layers
        for i in range(layers):
            self.add_module(f"dense_{i}", nn.Linear(features, features))

    def forward(self, context: torch.Tensor) -> torch.Tensor:
        x = F.relu(self.embed(context))
        for i in range(self.n_layers):
            x = F.relu(getattr(self, f"dense_{i}")(x))
        return x


class HyperLinear(nn.Module):
    """common.HyperLinear: per-node weights W = reshape(A c + a), b = B c + b from c [..., N, Dc]."""

    def __init__(self, context_dim: int, features_in: int, features_out: int):
        super().__init__()
        self.features_in = features_in
        self.features_out = features_out
        self.weight = nn.Linear(context_dim, features_in * features_out)
        self.bias = nn.Linear(context_dim, features_out)

    def forward(self, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        w = self.weight(c).reshape(*c.shape[:-1], self.features_in, self.features_out)
        return w, self.bias(c)


class MaskedAttention(nn.Module):
    """common.MaskedAttention: multi-head attention with a key-padding mask.

    Masked keys get softmax weight exactly 0 and their values are zeroed; a world without any
    real node gets zeros (the max-logit shift falls back to 0 when it is not finite).
    """

    def __init__(self, qk_features: int, v_features: int, d_model: int, num_heads: int):
        super().__init__()
        self.d_model = d_model
        self.num_heads = num_heads
        self.query = nn.Linear(qk_features, d_model)
        self.key = nn.Linear(qk_features, d_model)
        self.value = nn.Linear(v_features, d_model)
        self.out = nn.Linear(d_model, d_model)

    def forward(self, qk_in: torch.Tensor, v_in: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """[..., N, Dq] queries/keys source, [..., N, D] values source, [..., N] mask -> [..., N, D]."""
        h, dh = self.num_heads, self.d_model // self.num_heads

        def proj(layer: nn.Linear, x: torch.Tensor) -> torch.Tensor:
            y = layer(x)
            return y.reshape(*y.shape[:-1], h, dh)

        q, k, v = proj(self.query, qk_in), proj(self.key, qk_in), proj(self.value, v_in)
        logits = torch.einsum("...qhd,...khd->...hqk", q, k) / math.sqrt(dh)
        key_mask = mask[..., None, None, :]
        logits = torch.where(key_mask, logits, torch.full_like(logits, -math.inf))
        peak = logits.amax(dim=-1, keepdim=True)
        peak = torch.where(torch.isfinite(peak), peak, torch.zeros_like(peak))
        e = torch.where(key_mask, torch.exp(logits - peak), torch.zeros_like(logits))
        denom = e.sum(dim=-1, keepdim=True)
        p = e / torch.where(denom > 0, denom, torch.ones_like(denom))
        v = torch.where(mask[..., None, None], v, torch.zeros_like(v))
        out = torch.einsum("...hqk,...khd->...qhd", p, v)
        out = out.reshape(*out.shape[:-2], self.d_model)
        return self.out(out)


class EncoderLayer(nn.Module):
    """common.EncoderLayer: h += Attn(LN(h) or LN(ctx), LN(h)); h += FF(LN(h))."""

    def __init__(self, d_model: int, num_heads: int, ff_dim: int, context_features: int | None):
        super().__init__()
        self.norm_attn = LayerNorm(d_model)
        self.norm_context = LayerNorm(context_features) if context_features is not None else None
        qk = d_model if context_features is None else context_features
        self.attn = MaskedAttention(qk, d_model, d_model, num_heads)
        self.norm_ff = LayerNorm(d_model)
        self.ff_in = nn.Linear(d_model, ff_dim)
        self.ff_out = nn.Linear(ff_dim, d_model)

    def forward(
        self, h: torch.Tensor, mask: torch.Tensor, attn_context: torch.Tensor | None = None
    ) -> torch.Tensor:
        x = self.norm_attn(h)
        if attn_context is None or self.norm_context is None:
            qk = x
        else:
            qk = self.norm_context(attn_context)
        h = h + self.attn(qk, x, mask)
        x = self.norm_ff(h)
        return h + self.ff_out(F.relu(self.ff_in(x)))


class Encoder(nn.Module):
    """common.Encoder: `num_layers` EncoderLayers ("layer_i"), non-graph tokens re-zeroed after each."""

    def __init__(self, d_model: int, num_layers: int, num_heads: int, ff_dim: int,
                 context_features: int | None):
        super().__init__()
        self.n_layers = num_layers
        for i in range(num_layers):
            self.add_module(f"layer_{i}", EncoderLayer(d_model, num_heads, ff_dim, context_features))

    def forward(
        self, h: torch.Tensor, mask: torch.Tensor, attn_context: torch.Tensor | None = None
    ) -> torch.Tensor:
        keep = mask[..., None]
        for i in range(self.n_layers):
            h = getattr(self, f"layer_{i}")(h, mask, attn_context)
            h = torch.where(keep, h, torch.zeros_like(h))
        return h


class ObjectEncoder(nn.Module):
    """common.ObjectEncoder: MLP (ReLU after every layer) of the object's [tokens, context]."""

    def __init__(self, in_features: int, features: Sequence[int]):
        super().__init__()
        self.mlp = MLP(in_features, features, activate_final=True)

    def forward(self, obj: torch.Tensor, n: int) -> torch.Tensor:
        """[..., F + C] -> [..., n, features[-1]] (the same vector on every node)."""
        e = self.mlp(obj)
        return e[..., None, :].expand(*e.shape[:-1], n, e.shape[-1])


class TaskFiLM(nn.Module):
    """manimorph.TaskFiLM (HN_task): gamma, beta from the morphology embedding and the task."""

    def __init__(self, cfg: NetConfig):
        super().__init__()
        self.variant = cfg.variant
        self.max_nodes = cfg.max_nodes
        self.task_embed = nn.Embedding(cfg.num_tasks, cfg.task_embed_dim)
        morph = cfg.context_dim if cfg.variant == "mean" else cfg.context_dim * cfg.max_nodes
        self.mlp = MLP(morph + cfg.task_embed_dim, tuple(cfg.film_widths) + (2 * cfg.d_model,))

    def forward(
        self, c: torch.Tensor, mask: torch.Tensor, task_id: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """c [..., M, Dc], mask [..., M], task_id [...] -> gamma, beta [..., D]."""
        if self.variant == "mean":
            morph = masked_mean(c, mask)
        else:
            morph = torch.where(mask[..., None], c, torch.zeros_like(c)).reshape(*c.shape[:-2], -1)
        e_task = self.task_embed(task_id.to(torch.long))
        out = self.mlp(torch.cat([morph, e_task], dim=-1))
        delta_gamma, beta = out.chunk(2, dim=-1)
        return 1.0 + delta_gamma, beta


def _hyper_decoder(cfg: NetConfig, d_in: int, out_dim: int) -> dict[str, HyperLinear]:
    widths = (d_in,) + tuple(cfg.decoder_hidden) + (out_dim,)
    return {f"hn_decoder_{i}": HyperLinear(cfg.context_dim, widths[i], widths[i + 1])
            for i in range(len(widths) - 1)}


def _apply_decoder(layers: list[tuple[torch.Tensor, torch.Tensor]], x: torch.Tensor) -> torch.Tensor:
    for i, wb in enumerate(layers):
        x = apply_generated(wb, x)
        if i < len(layers) - 1:
            x = F.relu(x)
    return x


# ----------------------------------------------------------------------------- trunks


class _HyperTrunk(nn.Module):
    """The body ManiMorph and ModuMorph share: per-node weights generated from the context.

    Subclasses set context_encoder, hn_embed, hn_decoder_<i> (n_decoder), attention_context,
    film (or None), encoder and object_encoder (or None); this __init__ sets those they share.
    """

    def __init__(self, cfg: NetConfig, out_dim: int, embed_in: int):
        super().__init__()
        self.cfg = cfg
        d_dec = cfg.d_model + (cfg.object_hidden[-1] if cfg.late_fusion else 0)
        self.context_encoder = ContextEncoder(cfg.f_ctx, cfg.context_dim, cfg.context_layers)
        self.hn_embed = HyperLinear(cfg.context_dim, embed_in, cfg.d_model)
        for name, layer in _hyper_decoder(cfg, d_dec, out_dim).items():
            self.add_module(name, layer)
        self.n_decoder = len(cfg.decoder_hidden) + 1
        self.object_encoder = (
            ObjectEncoder(cfg.f_obs + cfg.f_ctx, cfg.object_hidden) if cfg.late_fusion else None
        )

    def _hyper_forward(self, x, context, mask, obj, task_id):
        """Hyper-embed x, encode, (FiLM), (late-fuse the object), hyper-decode; zero off the graph."""
        cfg = self.cfg
        keep = mask[..., None]
        c = self.context_encoder(context)
        c = torch.where(keep, c, torch.zeros_like(c))
        embed = self.hn_embed(c)
        decoder = [getattr(self, f"hn_decoder_{i}")(c) for i in range(self.n_decoder)]
        attn_context = self.attention_context(context) if self.attention_context is not None else None
        h = apply_generated(embed, x)
        if cfg.embed_scale:
            h = h * math.sqrt(cfg.d_model)
        h = torch.where(keep, h, torch.zeros_like(h))
        h = self.encoder(h, mask, attn_context)
        if self.film is not None:
            gamma, beta = self.film(c, mask, task_id)
            h = gamma[..., None, :] * h + beta[..., None, :]
        if self.object_encoder is not None:
            h = torch.cat([h, self.object_encoder(obj, x.shape[-2])], dim=-1)
        out = _apply_decoder(decoder, h)
        return torch.where(keep, out, torch.zeros_like(out)), mask


class ManiMorphTrunk(_HyperTrunk):
    """manimorph.ManiMorphTrunk (ManiMorph and All Nodes)."""

    def __init__(self, cfg: NetConfig, out_dim: int):
        super().__init__(cfg, out_dim, cfg.f_obs)
        self.attention_context = (
            ContextEncoder(cfg.f_ctx, cfg.d_model, 2) if cfg.context_attention else None
        )
        self.film = TaskFiLM(cfg) if cfg.film else None
        self.encoder = Encoder(cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim,
                               cfg.d_model if cfg.context_attention else None)

    def forward(self, tokens, context, node_mask, task_id):
        """Returns out [..., M, out_dim] (zero off the graph) and graph_mask [..., M]."""
        cfg = self.cfg
        tokens, context, mask, obj = node_inputs(tokens, context, node_mask, cfg.late_fusion,
                                                 cfg.max_nodes)
        return self._hyper_forward(tokens, context, mask, obj, task_id)


class ModuMorphTrunk(_HyperTrunk):
    """modumorph.ModuMorphTrunk."""

    def __init__(self, cfg: NetConfig, out_dim: int):
        super().__init__(cfg, out_dim, cfg.f_obs + cfg.num_tasks)
        self.attention_context = ContextEncoder(cfg.f_ctx, cfg.d_model, cfg.attention_context_layers)
        self.film = None
        self.encoder = Encoder(cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim, cfg.d_model)

    def forward(self, tokens, context, node_mask, task_id):
        cfg = self.cfg
        tokens, context, mask, obj = node_inputs(tokens, context, node_mask, cfg.late_fusion,
                                                 cfg.max_nodes)
        x = torch.cat([tokens, task_one_hot(task_id, cfg.num_tasks, tokens.shape[-2])], dim=-1)
        return self._hyper_forward(x, context, mask, obj, task_id)


class MetaMorphTrunk(nn.Module):
    """metamorph.MetaMorphTrunk."""

    def __init__(self, cfg: NetConfig, out_dim: int):
        super().__init__()
        self.cfg = cfg
        self.embed = nn.Linear(cfg.f_obs + cfg.f_ctx + cfg.num_tasks, cfg.d_model)
        self.pos_embedding = nn.Parameter(torch.zeros(cfg.max_nodes, cfg.d_model))
        self.encoder = Encoder(cfg.d_model, cfg.num_layers, cfg.num_heads, cfg.ff_dim, None)
        d_dec = cfg.d_model + (cfg.object_hidden[-1] if cfg.late_fusion else 0)
        self.object_encoder = (
            ObjectEncoder(cfg.f_obs + cfg.f_ctx, cfg.object_hidden) if cfg.late_fusion else None
        )
        self.decoder = MLP(d_dec, tuple(cfg.decoder_hidden) + (out_dim,))

    def forward(self, tokens, context, node_mask, task_id):
        cfg = self.cfg
        tokens, context, mask, obj = node_inputs(tokens, context, node_mask, cfg.late_fusion,
                                                 cfg.max_nodes)
        n = tokens.shape[-2]
        keep = mask[..., None]
        x = torch.cat([tokens, context, task_one_hot(task_id, cfg.num_tasks, n)], dim=-1)
        h = self.embed(x)
        if cfg.embed_scale:
            h = h * math.sqrt(cfg.d_model)
        h = h + self.pos_embedding
        h = torch.where(keep, h, torch.zeros_like(h))
        h = self.encoder(h, mask, None)
        if self.object_encoder is not None:
            h = torch.cat([h, self.object_encoder(obj, n)], dim=-1)
        out = self.decoder(h)
        return torch.where(keep, out, torch.zeros_like(out)), mask


_TRUNKS = {"manimorph": ManiMorphTrunk, "all_nodes": ManiMorphTrunk,
           "metamorph": MetaMorphTrunk, "modumorph": ModuMorphTrunk}


# ----------------------------------------------------------------------------- heads


def _check_inputs(cfg: NetConfig, tokens, context, node_mask, task_id) -> None:
    # Python-level shape checks: they run once at torch.export trace time, eagerly otherwise.
    if tokens.dim() < 2 or tokens.shape[-1] != cfg.f_obs:
        raise ValueError(f"tokens must be [..., N, {cfg.f_obs}] (f_obs), got {tuple(tokens.shape)}")
    lead = tuple(tokens.shape[:-1])
    if tuple(context.shape) != lead + (cfg.f_ctx,):
        raise ValueError(f"context must be {lead + (cfg.f_ctx,)}, got {tuple(context.shape)}")
    if tuple(node_mask.shape) != lead:
        raise ValueError(f"node_mask must be {lead}, got {tuple(node_mask.shape)}")
    if tuple(task_id.shape) != lead[:-1]:
        raise ValueError(f"task_id must be {lead[:-1]}, got {tuple(task_id.shape)}")
    if lead[-1] > cfg.max_nodes:
        raise ValueError(f"N={lead[-1]} node slots but the network allows max_nodes={cfg.max_nodes}")


class PolicyNetwork(nn.Module):
    """networks.PolicyNetwork: per-node means and the shared state-independent log-std."""

    def __init__(self, cfg: NetConfig):
        super().__init__()
        self.cfg = cfg
        self.trunk = _TRUNKS[cfg.family](cfg, A_SLOT)
        self.log_std = nn.Parameter(torch.zeros(A_SLOT))

    def forward(self, tokens, context, node_mask, task_id):
        """-> mean, log_std: [..., N, A_SLOT] each."""
        _check_inputs(self.cfg, tokens, context, node_mask, task_id)
        mean, _ = self.trunk(tokens, context, node_mask, task_id)
        mean = mean[..., : node_mask.shape[-1], :]
        return mean, self.log_std.expand(mean.shape)


class ValueNetwork(nn.Module):
    """networks.ValueNetwork: masked mean of per-node values over the graph nodes."""

    def __init__(self, cfg: NetConfig):
        super().__init__()
        self.cfg = cfg
        self.trunk = _TRUNKS[cfg.family](cfg, 1)

    def forward(self, tokens, context, node_mask, task_id):
        """-> value [...]."""
        _check_inputs(self.cfg, tokens, context, node_mask, task_id)
        per_node, mask = self.trunk(tokens, context, node_mask, task_id)
        return masked_mean(per_node, mask)[..., 0]


class ActorCritic(nn.Module):
    """The policy and value networks of one family ({"policy": ..., "value": ...} in Flax).

    Args:
      spec: the "network" entry of an export's JSON (see NetConfig).
    """

    def __init__(self, spec: dict[str, Any]):
        super().__init__()
        self.cfg = NetConfig(spec)
        self.policy = PolicyNetwork(self.cfg)
        self.value = ValueNetwork(self.cfg)

    def forward(self, tokens, context, node_mask, task_id):
        """Runs both networks.

        Args:
          tokens: [..., N, F] normalised node tokens (as the Flax networks receive them).
          context: [..., N, C] static node context.
          node_mask: [..., N] bool real nodes.
          task_id: [...] int task ids.

        Returns:
          mean [..., N, A_SLOT], log_std [..., N, A_SLOT], value [...].
        """
        mean, log_std = self.policy(tokens, context, node_mask, task_id)
        return mean, log_std, self.value(tokens, context, node_mask, task_id)


class ExportedPolicy(nn.Module):
    """The exported artefact: normaliser + one robot/task's morphology + ActorCritic.

    forward(tokens, object_context) -> mean, log_std, value with
      tokens: [B, N, F] raw node tokens, as the env emits them (graph.node_tokens);
      object_context: [B, C] the object node's context row (the part of the morphology that
        may change per episode, e.g. the Lift cube's sampled size and mass);
      mean, log_std: [B, N, A_SLOT] (masked slots of act_mask are to be ignored); value: [B].
    Baked buffers: obs_mean/obs_std [N, F] (per-slot running statistics, identity if the run
    did not normalise), context [N, C], node_mask [N], act_mask [N, A_SLOT], task_id [],
    object_node [] (index of the row `object_context` replaces).
    """

    def __init__(
        self,
        actor_critic: ActorCritic,
        *,
        obs_mean: torch.Tensor,
        obs_std: torch.Tensor,
        obs_clip: float | None,
        normalize: bool,
        context: torch.Tensor,
        node_mask: torch.Tensor,
        act_mask: torch.Tensor,
        task_id: int,
        object_node: int,
    ):
        super().__init__()
        self.net = actor_critic
        for p in self.net.parameters():
            p.requires_grad_(False)  # an inference artefact
        self.normalize = bool(normalize)
        self.obs_clip = None if obs_clip is None else float(obs_clip)
        self.object_node = int(object_node)
        self.register_buffer("obs_mean", obs_mean.to(torch.float32).clone())
        self.register_buffer("obs_std", obs_std.to(torch.float32).clone())
        self.register_buffer("context", context.to(torch.float32).clone())
        self.register_buffer("node_mask", node_mask.to(torch.bool).clone())
        self.register_buffer("act_mask", act_mask.to(torch.bool).clone())
        self.register_buffer("task_id", torch.tensor(int(task_id), dtype=torch.long))

    def normalize_tokens(self, tokens: torch.Tensor) -> torch.Tensor:
        """ppo.normalize_obs: (tokens - mean) / std per node slot, clipped, zero off the graph."""
        if self.normalize:
            tokens = (tokens - self.obs_mean) / self.obs_std
            if self.obs_clip is not None:
                tokens = torch.clamp(tokens, -self.obs_clip, self.obs_clip)
        return torch.where(self.node_mask[:, None], tokens, torch.zeros_like(tokens))

    def full_context(self, object_context: torch.Tensor) -> torch.Tensor:
        """[B, C] object rows -> [B, N, C]: the baked context with the object row replaced."""
        b = object_context.shape[0]
        ctx = self.context.expand(b, *self.context.shape)
        is_obj = (torch.arange(self.context.shape[0]) == self.object_node)[None, :, None]
        return torch.where(is_obj, object_context[:, None, :].to(torch.float32), ctx)

    def forward(self, tokens: torch.Tensor, object_context: torch.Tensor):
        b = tokens.shape[0]
        node_mask = self.node_mask.expand(b, self.node_mask.shape[0])
        task_id = self.task_id.expand(b)
        return self.net(self.normalize_tokens(tokens.to(torch.float32)),
                        self.full_context(object_context), node_mask, task_id)


# ----------------------------------------------------------------------------- loading


def flax_key_to_torch(path: Sequence[str]) -> str:
    """A Flax parameter path ("policy", "trunk", ..., "kernel") -> this module's state_dict key.

    Module names are the Flax ones; only the leaf changes: Dense "kernel" (transposed),
    LayerNorm "scale" and Embed "embedding" become "weight".
    """
    *mods, leaf = path
    return ".".join(list(mods) + [{"kernel": "weight", "scale": "weight", "embedding": "weight"}.get(leaf, leaf)])


def exported_policy_from_state(meta: dict[str, Any], state: dict[str, Any]) -> ExportedPolicy:
    """Rebuilds the exported module from <policy>.json and <policy>.state_dict.pt (torch only).

    Args:
      meta: the export metadata (json.load of <policy>.json).
      state: torch.load(<policy>.state_dict.pt, weights_only=True).
    """
    net = ActorCritic(meta["network"])
    net.load_state_dict(state["actor_critic"])
    b = state["buffers"]
    morph, norm = meta["morphology"], meta["normalizer"]
    return ExportedPolicy(
        net, obs_mean=b["obs_mean"], obs_std=b["obs_std"], obs_clip=norm["clip"],
        normalize=norm["enabled"], context=b["context"], node_mask=b["node_mask"],
        act_mask=b["act_mask"], task_id=int(morph["task_id"]), object_node=int(morph["object_node"]),
    ).eval()


def load_torch_nets(policy_path: str):
    """Reads this module's source back from an exported policy file (torch.export archive).

    Returns the source as a string; `exec` it into a fresh namespace to get ActorCritic etc.
    without having this file.
    """
    extra = {"torch_nets.py": ""}
    with open(policy_path, "rb") as f:  # a file object: no warning about the .pt suffix
        torch.export.load(f, extra_files=extra)
    return extra["torch_nets.py"]


def load_policy(policy_path: str) -> tuple[Any, dict[str, Any]]:
    """Loads an exported policy with torch only.

    Returns:
      (callable module: (tokens [B, N, F], object_context [B, C]) -> (mean, log_std, value),
       metadata dict: the JSON written next to it, also stored inside the file).
    """
    extra = {"config.json": ""}
    with open(policy_path, "rb") as f:
        ep = torch.export.load(f, extra_files=extra)
    return ep.module(), json.loads(extra["config.json"])
