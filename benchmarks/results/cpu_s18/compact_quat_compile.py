"""Session 18: one group's env rollout (bench_env's program, 4 worlds, one env step) with MJX's
own quat_mul / quat_to_mat against session 17's compact forms (cpu_s17/compact_quat.py, which
round differently by 1 ulp): StableHLO ops, trace+lower and XLA compile time on the CPU.

    .venv/bin/python benchmarks/results/cpu_s18/compact_quat_compile.py {stock|compact} osc:Sawyer_lift ...
"""
import pathlib
import re
import sys
import time

from manimorph_jax import xla_env

xla_env.configure()
sys.path.insert(0, "benchmarks")
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "cpu_s17"))
import bench_env  # noqa: E402
from mujoco.mjx._src import math as mjx_math  # noqa: E402

variant = sys.argv[1]
if variant == "compact":
    import compact_quat  # noqa: E402

    mjx_math.quat_mul, mjx_math.quat_to_mat = compact_quat.quat_mul, compact_quat.quat_to_mat
elif variant != "stock":
    sys.exit("variant: stock or compact")
for group in sys.argv[2:]:
    t = time.time()
    fn, args = bench_env.group_programs(group, 4, 1, 25, 8, 8, 0)[("env", group)]
    low = fn.lower(*args)
    ops = len(re.findall(r"= \"?stablehlo\.", low.as_text()))
    t1 = time.time()
    low.compile()
    t2 = time.time()
    print(f"{variant:8s} {group:18s} StableHLO ops {ops:6d}  trace+lower {t1 - t:5.1f} s  compile {t2 - t1:5.1f} s",
          flush=True)
