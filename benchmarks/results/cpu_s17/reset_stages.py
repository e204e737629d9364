"""Session 17: size and CPU compile time of one group's env rollout (bench_env's program) with
the reset's mjx.forward (before) against Env.observed_stages (now).

    .venv/bin/python benchmarks/results/cpu_s17/reset_stages.py {forward|stages} osc:Sawyer_lift ...
"""
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()
from mujoco import mjx  # noqa: E402

sys.path.insert(0, "benchmarks")
import bench_env  # noqa: E402

from manimorph_jax import env as env_lib  # noqa: E402

variant = sys.argv[1]
if variant == "forward":
    env_lib.Env.observed_stages = lambda self, m, d: mjx.forward(m, d)
for group in sys.argv[2:]:
    t = time.time()
    progs = bench_env.group_programs(group, 4, 1, 25, 8, 8, 0)
    fn, args = progs[("env", group)]
    low = fn.lower(*args)
    ops = len(re.findall(r"= \"?stablehlo\.", low.as_text()))
    t1 = time.time()
    low.compile()
    t2 = time.time()
    print(f"{variant:8s} {group:18s} StableHLO ops {ops:6d}  trace+lower {t1 - t:5.1f} s  compile {t2 - t1:5.1f} s",
          flush=True)
