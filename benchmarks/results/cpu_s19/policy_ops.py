"""Session 19's CPU record: the size of the rollouts' policy step (normalise, ManiMorph policy with
shared morphology, sample, log-prob) on one multi_osc group's worlds, beside one env step of the
same group: StableHLO ops, and the fusions and while loops of the CPU-compiled program. A static
count (the env step's loops run many times per step: 25 substeps x solver iterations), for the
question of how the rollout's 10.3 s beyond physics (H100, BENCHMARKS.md session 19) splits.

    .venv/bin/python benchmarks/results/cpu_s19/policy_ops.py
"""
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402

from manimorph_jax import config, ppo, train  # noqa: E402

sys.path.insert(0, "benchmarks")


def sizes(lowered, label):
    t = time.time()
    ops = len(re.findall(r"= \"?stablehlo\.", lowered.as_text()))
    hlo = lowered.compile().as_text()
    fusions = len(re.findall(r"^\s*\S+ = \S+ fusion\(", hlo, re.M))
    whiles = len(re.findall(r" while\(", hlo))
    print(f"| {label} | {ops:,} | {fusions:,} | {whiles} | {time.time() - t:.1f} |", flush=True)


cfg = config.apply_overrides(config.get_experiment("multi_osc"),
                             ["--env.groups", "Sawyer:lift:osc", "--ppo.num-envs", "8",
                              "--run.eval-episodes", "0"])
trainer = train.build(cfg)
env, nets, p = trainer.env, trainer.nets, cfg.ppo
state = jax.jit(trainer.fns.init)(jax.random.PRNGKey(0))
obs = state.env_state.obs
print(f"Sawyer Lift OSC, {p.num_envs} worlds; {jax.devices()[0].platform}, jax {jax.__version__}")
print("| program | StableHLO ops | fusions (CPU) | while loops (CPU) | lower+compile s |")
print("|---|---|---|---|---|")
act = lambda params, normalizer, o, k: ppo._policy(nets, p, params, normalizer, rows=(0, p.num_envs),
                                                   groups=1)(o, k)
sizes(jax.jit(act).lower(state.params, state.normalizer, obs, jax.random.PRNGKey(1)), "policy step")
action = jax.numpy.zeros(obs.act_mask.shape, jax.numpy.float32)
sizes(jax.jit(env.step).lower(state.env_state, action), "env step")
