"""Network configs: one frozen, keyword-only dataclass per model family.

The defaults follow the ManiMorph authors' multi-robot multi-task run config (5 Transformer
layers, 2 heads, d_model 128, feed-forward 1024, context embedding 128, task embedding 64,
one hypernetwork-generated decoder layer). See docs/NETWORKS.md for every choice.
"""

from __future__ import annotations

import dataclasses

from manimorph_jax.layout import N_MAX

DTYPES = ("float32", "bfloat16")
"""Valid `dtype` values: the matmul compute dtype (parameters and normalisation stay float32)."""

MANIMORPH_VARIANTS = ("mean", "all_nodes")
"""`ManiMorphConfig.variant`: "mean" is ManiMorph, "all_nodes" is the All Nodes variant."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class _TrunkConfig:
    """Fields shared by every family (policy and value trunks use the same config).

    Attributes:
      d_model: width of the node tokens in the Transformer.
      num_layers: Transformer encoder layers (pre-LayerNorm, as MetaMorph/ModuMorph).
      num_heads: attention heads; must divide d_model.
      ff_dim: hidden width of each layer's feed-forward block.
      decoder_hidden: hidden widths of the per-node decoder (empty: one linear layer).
      late_fusion: ablation without the object node: the object node (context[..., 3] == 1)
        is removed from the graph and its tokens and context, encoded by an MLP, are
        concatenated to every node's decoder input.
      object_hidden: widths of the late-fusion object encoder MLP (ReLU after each).
      embed_init: half-width of the uniform init of the input embedding (generated) weights.
      decoder_init: half-width of the uniform init of the last decoder layer's weights.
      embed_scale: multiply the input embedding by sqrt(d_model), as MetaMorph does.
      init_log_std: initial value of the state-independent, learnable action log-std.
      max_nodes: node slots the network computes on (observations with N < max_nodes are
        padded inside and the outputs sliced back; N > max_nodes is an error). Sizes the
        position embedding and the All Nodes FiLM input.
      dtype: "float32" or "bfloat16" matmul compute dtype; params, LayerNorm, softmax,
        masked sums and the outputs stay float32.
    """

    d_model: int = 128
    num_layers: int = 5
    num_heads: int = 2
    ff_dim: int = 1024
    decoder_hidden: tuple[int, ...] = ()
    late_fusion: bool = False
    object_hidden: tuple[int, ...] = (64,)
    embed_init: float = 0.1
    decoder_init: float = 0.01
    embed_scale: bool = True
    init_log_std: float = 0.0
    max_nodes: int = N_MAX
    dtype: str = "float32"

    @property
    def family(self) -> str:
        raise NotImplementedError

    def validate(self) -> None:
        """Raises ValueError (one line) on an inconsistent config."""
        if self.dtype not in DTYPES:
            raise ValueError(f"unknown dtype {self.dtype!r}; valid choices: {', '.join(DTYPES)}")
        if self.d_model <= 0 or self.num_layers < 0 or self.num_heads <= 0 or self.ff_dim <= 0:
            raise ValueError(
                "d_model, num_heads and ff_dim must be positive and num_layers >= 0, got "
                f"d_model={self.d_model} num_heads={self.num_heads} ff_dim={self.ff_dim} "
                f"num_layers={self.num_layers}"
            )
        if self.d_model % self.num_heads:
            raise ValueError(
                f"num_heads={self.num_heads} must divide d_model={self.d_model}"
            )
        if self.max_nodes <= 0:
            raise ValueError(f"max_nodes must be positive, got {self.max_nodes}")
        if any(w <= 0 for w in self.decoder_hidden + self.object_hidden):
            raise ValueError("decoder_hidden and object_hidden widths must be positive")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ManiMorphConfig(_TrunkConfig):
    """ManiMorph (variant "mean") and All Nodes (variant "all_nodes").

    Attributes:
      variant: "mean": HN_task sees the masked mean of the node context embeddings;
        "all_nodes": it sees every node's embedding (zero-padded to max_nodes, flattened).
      film: use the global FiLM task adapter (False only for ablations/tests: the network
        then has no task input at all).
      context_attention: attention queries/keys from a context embedding (ModuMorph's fixed
        attention), as in the authors' ManiMorph run config (FIX_ATTENTION: True); False uses
        plain self-attention on the node tokens.
      context_dim: width of the hypernetwork context embedding.
      context_layers: hidden Dense+ReLU layers of the context encoder after its input layer.
      task_embed_dim: width of the learned task embedding fed to HN_task.
      film_hidden: HN_task MLP widths; None picks (64, 64) for "mean", (256, 128, 64) for
        "all_nodes" (the authors' choices).
    """

    variant: str = "mean"
    film: bool = True
    context_attention: bool = True
    context_dim: int = 128
    context_layers: int = 1
    task_embed_dim: int = 64
    film_hidden: tuple[int, ...] | None = None

    @property
    def family(self) -> str:
        return "manimorph" if self.variant == "mean" else "all_nodes"

    @property
    def film_widths(self) -> tuple[int, ...]:
        if self.film_hidden is not None:
            return self.film_hidden
        return (64, 64) if self.variant == "mean" else (256, 128, 64)

    def validate(self) -> None:
        super().validate()
        if self.variant not in MANIMORPH_VARIANTS:
            raise ValueError(
                f"unknown ManiMorph variant {self.variant!r}; valid choices: "
                f"{', '.join(MANIMORPH_VARIANTS)}"
            )
        if self.context_dim <= 0 or self.task_embed_dim <= 0 or self.context_layers < 0:
            raise ValueError("context_dim and task_embed_dim must be positive, context_layers >= 0")
        if any(w <= 0 for w in self.film_widths):
            raise ValueError(f"film_hidden widths must be positive, got {self.film_hidden}")


@dataclasses.dataclass(frozen=True, kw_only=True)
class ModuMorphConfig(_TrunkConfig):
    """ModuMorph baseline: hypernetwork embedding/decoder, context attention, task id as input.

    Attributes:
      context_dim: width of the hypernetwork context embedding.
      context_layers: hidden Dense+ReLU layers of the hypernetwork context encoder.
      attention_context_layers: hidden Dense+ReLU layers of the attention context encoder.
    """

    context_dim: int = 128
    context_layers: int = 1
    attention_context_layers: int = 2

    @property
    def family(self) -> str:
        return "modumorph"

    def validate(self) -> None:
        super().validate()
        if self.context_dim <= 0 or self.context_layers < 0 or self.attention_context_layers < 0:
            raise ValueError("context_dim must be positive, context layer counts >= 0")


@dataclasses.dataclass(frozen=True, kw_only=True)
class MetaMorphConfig(_TrunkConfig):
    """MetaMorph baseline: shared linear embedding of [tokens, context, task one-hot],
    learned position embedding, Transformer, shared decoder."""

    @property
    def family(self) -> str:
        return "metamorph"


CONFIG_CLASSES = (ManiMorphConfig, MetaMorphConfig, ModuMorphConfig)
