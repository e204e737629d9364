"""Session 20's CPU record: the trainer's rollout program of one group with and without the
reset pool (PPOConfig.reset_pool): StableHLO ops, XLA compile time (CPU) and the rollout's run
time. One variant per process (no compile shared), multi_osc's networks and PPO settings on
one group's worlds, random-init weights; the rollout is timed from a reset state, best of 4
(the pool variant also runs its reset program first, as the trainer does each iteration).

    .venv/bin/python benchmarks/results/cpu_s20/pool_compile.py {pool|nopool} [GROUP] [WORLDS]
"""
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402

from manimorph_jax import config, ppo, train  # noqa: E402

variant = sys.argv[1]
if variant not in ("pool", "nopool"):
    sys.exit("variant: pool or nopool")
group = sys.argv[2] if len(sys.argv) > 2 else "Sawyer:lift:osc"
worlds = int(sys.argv[3]) if len(sys.argv) > 3 else 16
cfg = config.apply_overrides(config.get_experiment("multi_osc"), [
    "--env.groups", group, "--ppo.num-envs", str(worlds), "--run.eval-episodes", "0",
    "--ppo.reset-pool", "true" if variant == "pool" else "false"])
env = train.make_env(cfg, worlds)
sub = env.parts()[0][0]
nets = train.make_networks(cfg, env)
progs = ppo.part_programs(sub, nets, cfg.ppo, 0, 0)
reset, _ = progs["reset", 0]
rollout, args = progs["rollout", 0]
t = time.perf_counter()
low = rollout.lower(*args)
t_low = time.perf_counter() - t
ops = len(re.findall(r"= \"?stablehlo\.", low.as_text()))
t = time.perf_counter()
prog = low.compile()
t_comp = time.perf_counter() - t
raw = jax.block_until_ready(reset(jax.random.PRNGKey(0)))
obs1 = jax.tree.map(lambda x: x[:1], sub.part_from_raw(raw).obs)
params = nets.init(jax.random.PRNGKey(1), obs1)
normalizer = ppo.init_normalizer(obs1.tokens.shape[-1], obs1.tokens.shape[-2])
episode = ppo.EpisodeStats.zeros(cfg.ppo.num_envs)
key = jax.random.PRNGKey(2)
runs = []
for r in range(5):
    t = time.perf_counter()
    extra = (reset(jax.random.PRNGKey(10 + r)),) if variant == "pool" else ()
    jax.block_until_ready(prog(params, normalizer, key, episode, raw, *extra))
    runs.append(time.perf_counter() - t)
print(f"| {group} | {worlds} | {variant} | {ops:,} | {t_low:.1f} | {t_comp:.1f} | "
      f"{min(runs[1:]):.2f} ({cfg.ppo.unroll_length} steps) |", flush=True)
