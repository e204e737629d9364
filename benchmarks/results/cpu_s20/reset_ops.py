"""Session 20's CPU record: what one world's reset (vmapped over 8 worlds, lowered only) is made
of, in StableHLO ops: as it is; without `Env.observed_stages` (kinematics, centre of mass and,
where the task observes contacts, collision); with kinematics and centre of mass only.

    .venv/bin/python benchmarks/results/cpu_s20/reset_ops.py osc:Sawyer_lift osc:IIWA_door osc:Jaco_wipe
"""
import re
import sys

from manimorph_jax import xla_env
xla_env.configure()
import jax, jax.numpy as jnp
from manimorph_jax import env as env_lib, multi_env as menv
from mujoco import mjx
W = 8
def ops(fn, *a):
    return len(re.findall(r"= \"?stablehlo\.", jax.jit(fn).lower(*a).as_text()))
for group in sys.argv[1:]:
    me = menv.make_multi_env(group, W, env_lib.EnvConfig(control="osc"))
    env = me.groups[0].env
    keys = jax.random.split(jax.random.PRNGKey(0), W)
    full = ops(jax.vmap(env.reset), keys)
    orig = env.observed_stages
    env.observed_stages = lambda m, d: d
    no_stages = ops(jax.vmap(env.reset), keys)
    env.observed_stages = lambda m, d: mjx.com_pos(m, mjx.kinematics(m, d))
    kin_only = ops(jax.vmap(env.reset), keys)
    env.observed_stages = orig
    print(group, "reset", full, "no observed stages", no_stages, "kinematics+com only", kin_only, "observes_contacts", getattr(env.task, "observes_contacts", True), flush=True)
