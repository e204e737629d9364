"""Session 20's CPU record: where one group's env step gets its size (the compile target of
issue 5: GPU compile time follows the program). StableHLO ops of the vmapped programs (8 worlds,
lowered only, not compiled) built up piece by piece for each group named:

  mjx.step            the physics step alone (the env's model: solver caps, tolerance, contact cap)
  substep             + the controller (arm state, goal on the first substep, torques)
  control step        the 25-substep loop (a fori_loop: its body is traced once)
  env step, no reset  + task (after_step, reward, success, termination), NaN guard, observation
  env step            + the fresh reset computed inside step (auto-reset)

    .venv/bin/python benchmarks/results/cpu_s20/op_breakdown.py osc:Sawyer_lift osc:IIWA_door osc:Jaco_wipe
"""
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from manimorph_jax import controllers as ctl  # noqa: E402
from manimorph_jax import env as env_lib  # noqa: E402
from manimorph_jax import multi_env as menv  # noqa: E402

W = 8


def ops(fn, *args):
    text = jax.jit(fn).lower(*args).as_text()
    return len(re.findall(r"= \"?stablehlo\.", text))


print(f"{W} worlds per program; {jax.devices()[0].platform}, jax {jax.__version__}")
print("| group | mjx.step | substep | control step | env step, no reset | env step | reset share |")
print("|---|---|---|---|---|---|---|")
for group in sys.argv[1:] or ["osc:Sawyer_lift"]:
    t = time.time()
    control = group.split(":")[0]
    me = menv.make_multi_env(group, W, env_lib.EnvConfig(control=control))
    env = me.groups[0].env
    state = jax.jit(lambda k: env_lib.batch_reset(env, k, W))(jax.random.PRNGKey(0))
    m = env.model(jax.tree.map(lambda x: x[0], state.info["model"]))
    step = ctl.step_fn(env.cfg.stage_barriers, ls_loop=env.cfg.ls_loop)
    action = jnp.zeros((W,) + state.obs.act_mask.shape[1:], jnp.float32)
    arm_a, grip_a = jax.vmap(env.split_action)(action)
    n_step = ops(jax.vmap(lambda d: step(m, d)), state.data)
    n_sub = ops(jax.vmap(lambda d, c, a, g: ctl.physics_substep(
        control, m, env.arm, d, c, a, g, jnp.array(True))), state.data, state.info["ctrl"], arm_a, grip_a)
    n_ctl = ops(jax.vmap(lambda d, c, a, g: ctl.control_step(
        control, m, env.arm, d, c, a, g, env.cfg.n_substeps)), state.data, state.info["ctrl"], arm_a, grip_a)
    n_env = ops(jax.vmap(env.step), state, action)
    _step = env_lib.Env.step

    def noreset(self, s, a):  # a stand-in whose reset returns the input (size only)
        object.__setattr__(self, "reset", lambda key: s)
        try:
            return _step(self, s, a)
        finally:
            object.__delattr__(self, "reset")

    n_noreset = ops(jax.vmap(lambda s, a: noreset(env, s, a)), state, action)
    print(f"| {group} | {n_step:,} | {n_sub:,} | {n_ctl:,} | {n_noreset:,} | {n_env:,} | "
          f"{1 - n_noreset / n_env:.0%} |", flush=True)
    print(f"  ({time.time() - t:.0f} s)", file=sys.stderr, flush=True)
