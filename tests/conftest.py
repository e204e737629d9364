"""Shared pytest setup: CPU only, x64 off, a persistent compilation cache when the Makefile sets one."""

import os

# Before jax starts its CPU backend: without the fusion flag (jaxlib 0.10), MJX steps of deep
# kinematic chains take seconds on CPU (manimorph_jax/xla_env.py).
from manimorph_jax import xla_env  # noqa: E402  (imports no jax)

xla_env.configure()

import jax  # noqa: E402

# Tests are CPU tests by contract; a GPU on the machine must not change their numbers.
jax.config.update("jax_platforms", "cpu")
if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
