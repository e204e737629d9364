"""Session 20's CPU record: how often the reset pool's one state per world is used twice. Under
`ppo.reset_pool` a world whose episode ends twice within one rollout (unroll 32) starts both new
episodes from its one pool state. Only Wipe ends episodes early (arm contact, all markers
wiped, a joint limit). This runs one Wipe group with the in-step reset under a fresh policy's
actions (N(0, 1), clipped by the env) for 4 rollouts' worth of steps from a reset and counts,
per 32-step window, the worlds that end once and those that end more than once.

    .venv/bin/python benchmarks/results/cpu_s20/wipe_double_ends.py [GROUP] [WORLDS] [WINDOWS]
"""
import sys

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import numpy as np  # noqa: E402

from manimorph_jax import config, train  # noqa: E402
from manimorph_jax.layout import A_SLOT, N_MAX  # noqa: E402

GROUP = sys.argv[1] if len(sys.argv) > 1 else "Jaco:wipe:osc"
WORLDS = int(sys.argv[2]) if len(sys.argv) > 2 else 64
WINDOWS = int(sys.argv[3]) if len(sys.argv) > 3 else 4
T = 32
cfg = config.apply_overrides(config.get_experiment("multi_osc"), [
    "--env.groups", GROUP, "--ppo.num-envs", str(WORLDS), "--run.eval-episodes", "0"])
env = train.make_env(cfg, WORLDS)


@jax.jit
def window(state, key):
    def body(s, k):
        s = env.step(s, jax.random.normal(k, (WORLDS, N_MAX, A_SLOT)))
        return s, s.done | (s.truncation > 0)
    return jax.lax.scan(body, state, jax.random.split(key, T))


state = jax.jit(env.reset)(jax.random.PRNGKey(0))
print(f"{GROUP}, {WORLDS} worlds, {WINDOWS} windows of {T} steps; {jax.devices()[0].platform}, "
      f"jax {jax.__version__}")
print("| window (steps) | worlds ending once | worlds ending 2+ times | episode ends |")
print("|---|---|---|---|")
for w in range(WINDOWS):
    state, ends = window(state, jax.random.PRNGKey(1 + w))
    n = np.asarray(ends).sum(0)
    print(f"| {w * T}-{(w + 1) * T - 1} | {(n == 1).sum()} | {(n >= 2).sum()} | {n.sum()} |", flush=True)
