"""Session 17: the same env trajectories (through two auto-resets) with the reset's mjx.forward
(before) and with Env.observed_stages (now). 4 worlds, horizon 3, 7 env steps, random actions.

    .venv/bin/python benchmarks/results/cpu_s17/reset_parity.py Sawyer lift
"""
import sys

from manimorph_jax import xla_env

xla_env.configure()
import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from mujoco import mjx  # noqa: E402

from manimorph_jax import env as env_lib  # noqa: E402
from manimorph_jax.layout import A_SLOT, N_MAX  # noqa: E402

robot, task = sys.argv[1], sys.argv[2]
e = env_lib.make_env(robot, task, env_lib.EnvConfig(horizon=3))
stages = env_lib.Env.observed_stages


def rollout(reset_stages):
    env_lib.Env.observed_stages = reset_stages

    def run(key):
        def body(s, k):
            a = jax.random.uniform(k, (4, N_MAX, A_SLOT), minval=-1, maxval=1)
            s = jax.vmap(e.step)(s, a)
            return s, (s.data.qpos, s.data.qvel, s.obs.tokens, s.reward, s.truncation)
        s = jax.vmap(e.reset)(jax.random.split(key, 4))
        return jax.lax.scan(body, s, jax.random.split(key, 7))[1]
    out = jax.jit(run)(jax.random.PRNGKey(0))
    return [tuple(x[t] for x in out) for t in range(7)]


a = rollout(lambda self, m, d: mjx.forward(m, d))
b = rollout(stages)
for t, (x, y) in enumerate(zip(a, b)):
    diffs = [float(jnp.max(jnp.abs(u.astype(jnp.float32) - v.astype(jnp.float32)))) for u, v in zip(x, y)]
    print(f"{robot} {task} step {t + 1}: truncated {np.asarray(x[4]).tolist()}  max |diff| qpos {diffs[0]:.1e} "
          f"qvel {diffs[1]:.1e} obs {diffs[2]:.1e} reward {diffs[3]:.1e}", flush=True)
