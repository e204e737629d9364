"""Session 20's CPU record: where a trainer rollout's time goes beyond the env's, for one
group, on states the trainer reaches. On H100 (session 19) the trainer's rollouts took 48.5 s
an iteration where bench_env's env rollout of the same groups and worlds would take 39.4 s.
Two candidate causes: the policy's own work, or the policy's actions making the physics
itself cost more than bench_env's uniform random actions (the batched solver loops run
until the slowest world converges). Four jitted programs over the same group and worlds,
each timed from the same state (reached by one trainer rollout from a reset):

  trainer : ppo._rollout_scan (policy, sampling, env step, episode bookkeeping)
  replay  : env steps alone, replaying the trainer rollout's own actions
  uniform : env steps alone, uniform actions in [-1, 1] (bench_env's env rollout)
  policy  : the policy calls alone (as bench_train's policy_only_s)

trainer - replay is the policy and bookkeeping; replay vs uniform is what the action
distribution does to the env's cost. Random-init multi_osc networks (fresh policy). A CPU
figure: the network's share differs on the GPU; the action effect acts through the loops'
iteration counts, which vmap makes batch-wide on both.

    .venv/bin/python benchmarks/results/cpu_s20/rollout_split.py [GROUP] [WORLDS] [REPEATS]
"""
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from manimorph_jax import config, ppo, train  # noqa: E402
from manimorph_jax.layout import A_SLOT, N_MAX  # noqa: E402

GROUP = sys.argv[1] if len(sys.argv) > 1 else "Sawyer:lift:osc"
WORLDS = int(sys.argv[2]) if len(sys.argv) > 2 else 64
REPEATS = int(sys.argv[3]) if len(sys.argv) > 3 else 2
cfg = config.apply_overrides(config.get_experiment("multi_osc"), [
    "--env.groups", GROUP, "--ppo.num-envs", str(WORLDS), "--run.eval-episodes", "0"])
T = cfg.ppo.unroll_length
env = train.make_env(cfg, WORLDS)
nets = train.make_networks(cfg, env)
groups = ppo.morphology_groups(env, cfg.ppo)
t0 = time.time()
state0 = jax.block_until_ready(jax.jit(env.reset)(jax.random.PRNGKey(0)))
params = nets.init(jax.random.PRNGKey(1), jax.tree.map(lambda x: x[:1], state0.obs))
normalizer = ppo.init_normalizer(state0.obs.tokens.shape[-1], state0.obs.tokens.shape[-2])
policy = ppo._policy(nets, cfg.ppo, params, normalizer, rows=(0, WORLDS), groups=groups)
episode0 = ppo.EpisodeStats.zeros(WORLDS)


@jax.jit
def trainer(state, episode, key):
    s, ep, traj, _, _ = ppo._rollout_scan(env, policy, state, episode, key, T)
    return s, ep, traj.action


@jax.jit
def replay(state, actions):
    def body(s, a):
        s = env.step(s, a)
        return s, s.reward.mean()
    return jax.lax.scan(body, state, actions)


@jax.jit
def uniform(state, key):
    def body(s, k):
        a = jax.random.uniform(k, (WORLDS, N_MAX, A_SLOT), minval=-1.0, maxval=1.0)
        s = env.step(s, a)
        return s, s.reward.mean()
    return jax.lax.scan(body, state, jax.random.split(key, T))


@jax.jit
def policy_only(obs, key):
    def body(o, k):
        a, lp = policy(o, k)
        return o.replace(tokens=o.tokens + 1e-3 * jnp.tanh(jnp.mean(a) + jnp.mean(lp))), None
    return jax.lax.scan(body, obs, jax.random.split(key, T))[0].tokens


# warm-up: one trainer rollout from the reset (compiles it) gives the timed start state
s1, ep1, _ = jax.block_until_ready(trainer(state0, episode0, jax.random.PRNGKey(2)))
t_first = time.time() - t0
_, _, acts = jax.block_until_ready(trainer(s1, ep1, jax.random.PRNGKey(3)))
t0 = time.time()
jax.block_until_ready(replay(s1, acts))
jax.block_until_ready(uniform(s1, jax.random.PRNGKey(4)))
jax.block_until_ready(policy_only(s1.obs, jax.random.PRNGKey(5)))
t_compile = time.time() - t0
times = {k: [] for k in ("trainer", "replay", "uniform", "policy")}
for r in range(REPEATS):
    for name, fn in (("trainer", lambda: trainer(s1, ep1, jax.random.PRNGKey(3))),
                     ("replay", lambda: replay(s1, acts)),
                     ("uniform", lambda: uniform(s1, jax.random.PRNGKey(4 + r))),
                     ("policy", lambda: policy_only(s1.obs, jax.random.PRNGKey(5)))):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        times[name].append(time.perf_counter() - t)
a = acts
print(f"{GROUP}, {WORLDS} worlds x {T} env steps from step {T} of a trainer rollout; "
      f"{jax.devices()[0].platform}, jax {jax.__version__}; reset + first trainer rollout "
      f"{t_first:.0f} s, other compiles {t_compile:.0f} s")
print(f"trainer actions: mean {float(a.mean()):+.3f}, std {float(a.std()):.3f}, "
      f"|a| > 1: {float((jnp.abs(a) > 1).mean()):.1%}")
print("| program | " + " | ".join(f"run {i + 1}" for i in range(REPEATS)) + " | best | per env step |")
print("|---|" + "---|" * (REPEATS + 2))
for name, ts in times.items():
    print(f"| {name} | " + " | ".join(f"{x:.2f} s" for x in ts)
          + f" | {min(ts):.2f} s | {1e3 * min(ts) / T:.1f} ms |")
