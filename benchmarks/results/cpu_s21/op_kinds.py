"""Session 21's CPU record: what kinds of StableHLO ops each group's physics step is made of,
to look for what makes the Door groups' programs compile about twice as long as the others on
the H100 (session 21: Door rollout programs 125-127 s, Jaco/Sawyer Lift and Wipe 62-72 s), when
their CPU compiles and op counts are alike (session 20). One vmapped mjx.step (the env's model:
caps, tolerance, contact cap) of 8 worlds per group, lowered only; and the collision stage alone
per collision-function group (mjx collision_driver's grouping of the scene's geom pairs).

    .venv/bin/python benchmarks/results/cpu_s21/op_kinds.py [GROUP ...]   (default: all 12 OSC)
"""
import collections
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import mujoco  # noqa: E402
from mujoco.mjx._src import collision_driver as cd  # noqa: E402

from manimorph_jax import controllers as ctl  # noqa: E402
from manimorph_jax import env as env_lib  # noqa: E402
from manimorph_jax import multi_env as menv  # noqa: E402

W = 8
KINDS = ("while", "dot_general", "custom_call", "gather", "scatter", "sort", "reduce", "select")


def kinds(fn, *args):
    text = jax.jit(fn).lower(*args).as_text()
    ops = re.findall(r"= \"?stablehlo\.([a-z_]+)", text)
    c = collections.Counter(ops)
    return len(ops), c


groups = sys.argv[1:] or [f"osc:{r}_{t}" for t in ("lift", "door", "wipe")
                          for r in ("Jaco", "IIWA", "Kinova3", "Sawyer")]
print(f"{W} worlds per program; {jax.devices()[0].platform}, jax {jax.__version__}")
print("| group | collision functions (pairs) | mjx.step ops | " + " | ".join(KINDS)
      + " | collision stage ops |")
print("|---|---|---|" + "---|" * len(KINDS) + "---|")
for group in groups:
    t = time.time()
    me = menv.make_multi_env(group, W, env_lib.EnvConfig(control="osc"))
    env = me.groups[0].env
    state = jax.jit(lambda k: env_lib.batch_reset(env, k, W))(jax.random.PRNGKey(0))
    m = env.model(jax.tree.map(lambda x: x[0], state.info["model"]))
    step = ctl.step_fn(env.cfg.stage_barriers, ls_loop=env.cfg.ls_loop)
    n, c = kinds(jax.vmap(lambda d: step(m, d)), state.data)
    n_col, _ = kinds(jax.vmap(lambda d: cd.collision(m, d)), state.data)
    fns = collections.Counter()
    for k, v in cd._geom_groups(env.scene.mj_model).items():
        fns["-".join(mujoco.mjtGeom(int(x)).name[7:].lower() for x in k.types)] += len(v)
    desc = ", ".join(f"{k} ({v})" for k, v in sorted(fns.items()))
    print(f"| {group} | {desc} | {n:,} | " + " | ".join(f"{c[k]:,}" for k in KINDS)
          + f" | {n_col:,} |", flush=True)
    print(f"  ({time.time() - t:.0f} s)", file=sys.stderr, flush=True)
