"""Does JAX's persistent compilation cache serve programs holding MJX's Warp FFI calls, and
give the same states? Run twice with the same JAX_COMPILATION_CACHE_DIR (an empty one first):

    for i in 1 2; do JAX_COMPILATION_CACHE_DIR=/tmp/xc .venv/bin/python \
        benchmarks/results/cpu_s28/warp_xla_cache.py; done

Each run prints its compile time and a checksum of the state after a few env steps of two
groups (Sawyer Lift, IIWA Door; warp impl, 4 worlds); the second run's checksum must equal the
first's and its compile must be short (a cache hit).
"""
import os
import time

import jax
import jax.numpy as jnp

jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

from manimorph_jax import env as env_lib  # noqa: E402
from manimorph_jax import multi_env as menv  # noqa: E402
from manimorph_jax.layout import A_SLOT, N_MAX  # noqa: E402

cfg = env_lib.EnvConfig(control="osc", impl="warp", n_substeps=5)
me = menv.make_multi_env(menv.groups_for("osc:Sawyer_lift,IIWA_door", 4), 4, cfg)


def rollout(key):
    s = me.reset(key)

    def body(s, k):
        a = jax.random.uniform(k, (me.batch, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
        return me.step(s, a), None

    s, _ = jax.lax.scan(body, s, jax.random.split(key, 3))
    return sum(jnp.sum(jnp.abs(g.data.qpos)) + jnp.sum(jnp.abs(g.data.qvel)) for g in s.groups), s.reward


key = jax.random.PRNGKey(0)
t = time.time()
lowered = jax.jit(rollout).lower(key)
t1 = time.time()
comp = lowered.compile()
t2 = time.time()
chk, rew = comp(key)
print(f"lowered {t1 - t:.1f} s, compiled {t2 - t1:.1f} s, ran {time.time() - t2:.1f} s; "
      f"checksum {float(chk):.10e}, rewards {[round(float(r), 8) for r in rew]}")
