"""Session 27, CPU: the Warp substep's physics, "forward" (constraint-free mjx.forward for the
controller, then mjx.step) against "split" (warp_physics.split_step's step1, then step2), per
call of a jitted vmapped substep (median of 7 interleaved rounds of 3 calls), random ctrl, from the envs' resets.

    .venv/bin/python benchmarks/results/cpu_s27/split_substep.py [BATCH]
"""

import sys
import time

import jax
from mujoco import mjx

from manimorph_jax import env as env_lib, warp_physics

B = int(sys.argv[1]) if len(sys.argv) > 1 else 32
step1, step2 = warp_physics.split_step()
for robot, task in (("Sawyer", "lift"), ("IIWA", "door")):
    e = env_lib.make_env(robot, task, env_lib.EnvConfig(impl="warp"))
    eb = e.for_batch(B)
    d = jax.jit(jax.vmap(eb.reset))(jax.random.split(jax.random.PRNGKey(0), B)).data
    m, mf = e.mjx_model, e.free_model
    ctrl = jax.random.uniform(jax.random.PRNGKey(2), d.ctrl.shape, minval=-1, maxval=1)
    fns = {
        "forward+step": jax.jit(jax.vmap(lambda x, u: mjx.step(m, mjx.forward(mf, x).replace(ctrl=u)))),
        "step1+step2": jax.jit(jax.vmap(lambda x, u: step2(m, step1(m, x).replace(ctrl=u)))),
        "step alone": jax.jit(jax.vmap(lambda x, u: mjx.step(m, x.replace(ctrl=u)))),
    }
    times = {name: [] for name in fns}
    for fn in fns.values():
        jax.block_until_ready(fn(d, ctrl))
    for _ in range(7):  # rounds over the three, against the VM's drift; median per call
        for name, fn in fns.items():
            t0 = time.perf_counter()
            for _ in range(3):
                jax.block_until_ready(fn(d, ctrl))
            times[name].append((time.perf_counter() - t0) / 3 * 1e3)
    ms = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
    print(f"{robot} {task}, {B} worlds: " + ", ".join(f"{k} {v:.2f} ms" for k, v in ms.items()), flush=True)
