"""manimorph_jax: ManiMorph (object-as-node morphology Transformer with FiLM) trained in JAX/MJX."""

__version__ = "0.1.0"
