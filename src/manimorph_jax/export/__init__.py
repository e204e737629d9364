"""Torch export of trained policies (docs/EXPORT.md).

    python -m manimorph_jax.export --ckpt runs/<exp>/<run> --out policy.pt [--group R:T:C]

`torch_nets` is pure torch (no jax, no other project import): it can be imported or copied
alone, and its source travels inside every exported policy file. `convert` (Flax params ->
state_dict, baking, torch.export, checkpoint reading) needs the JAX environment. This package
module imports neither, so `manimorph_jax.export.torch_nets` stays importable without jax.
"""
