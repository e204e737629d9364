from manimorph_jax import xla_env
xla_env.configure()
import jax, jax.numpy as jnp, numpy as np
from mujoco import mjx
from manimorph_jax import env as env_lib
from manimorph_jax.layout import A_SLOT, N_MAX
e = env_lib.make_env("Jaco", "wipe", env_lib.EnvConfig(horizon=3))
keys = jax.random.split(jax.random.PRNGKey(0), 4)
stages = env_lib.Env.observed_stages
sa = jax.jit(jax.vmap(e.reset))(keys)
env_lib.Env.observed_stages = lambda self, m, d: mjx.forward(m, d)
sb = jax.jit(jax.vmap(e.reset))(keys)
env_lib.Env.observed_stages = stages
a = jax.random.uniform(jax.random.PRNGKey(5), (4, N_MAX, A_SLOT), minval=-1, maxval=1)
step = jax.jit(jax.vmap(e.step))
ra, rb = step(sa, a), step(sb, a)
print("same program: qpos", float(jnp.max(jnp.abs(ra.data.qpos - rb.data.qpos))), "qvel", float(jnp.max(jnp.abs(ra.data.qvel - rb.data.qvel))))
print("reset qacc_warmstart differs:", float(jnp.max(jnp.abs(sa.data.qacc_warmstart - sb.data.qacc_warmstart))))
