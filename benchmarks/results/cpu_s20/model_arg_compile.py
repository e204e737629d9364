"""Session 20's CPU record: does closing over the mjx.Model (its arrays baked into the program
as constants, as Env.step does today) cost compile time, against passing it as an argument
(MJX's own usage, `jax.jit(mjx.step)(m, d)`)? One scene's physics control step (a fori_loop of
25 vmapped mjx.step at the envs' solver caps, tolerance and contact cap; 8 worlds), each variant
lowered and compiled twice in alternation in one process (no persistent cache); prints the
program's constants (bytes in the StableHLO text), lower and compile seconds.

    .venv/bin/python benchmarks/results/cpu_s20/model_arg_compile.py Sawyer_Lift IIWA_Door

The second pass of each variant is served by JAX's in-process compile cache (0.0 s in the log):
the first pass is the figure.
"""
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
from mujoco import mjx  # noqa: E402

from manimorph_jax import env as env_lib  # noqa: E402
from manimorph_jax import multi_env as menv  # noqa: E402
from manimorph_jax import controllers as ctl  # noqa: E402

W, SUB = 8, 25


def constants_bytes(text: str) -> int:
    return sum(len(c) for c in re.findall(r"stablehlo\.constant dense<([^>]*)>", text))


print(f"{W} worlds, {SUB} substeps per program; {jax.devices()[0].platform}, jax {jax.__version__}")
print("| scene | model | StableHLO ops | constant text (kB) | lower s | compile s |")
print("|---|---|---|---|---|---|")
for scene in sys.argv[1:] or ["Sawyer_Lift"]:
    robot, task = scene.split("_")
    me = menv.make_multi_env(f"osc:{robot}_{task.lower()}", W, env_lib.EnvConfig())
    env = me.groups[0].env
    m = env.mjx_model
    d = jax.tree.map(lambda x: jnp.broadcast_to(x, (W,) + x.shape), mjx.make_data(m))
    step = ctl.step_fn(False)

    def rollout(m, d):
        return jax.vmap(lambda d: jax.lax.fori_loop(0, SUB, lambda i, d: step(m, d), d))(d)

    variants = {"closed over (constants)": (lambda d: rollout(m, d), (d,)),
                "argument": (rollout, (m, d))}
    for rep in range(2):
        for name, (fn, args) in variants.items():
            t = time.perf_counter()
            low = jax.jit(fn).lower(*args)
            t_low = time.perf_counter() - t
            text = low.as_text()
            t = time.perf_counter()
            low.compile()
            t_comp = time.perf_counter() - t
            ops = len(re.findall(r"= \"?stablehlo\.", text))
            print(f"| {scene} | {name} | {ops:,} | {constants_bytes(text) / 1e3:,.0f} | "
                  f"{t_low:.1f} | {t_comp:.1f} |", flush=True)
