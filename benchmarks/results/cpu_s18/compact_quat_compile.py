"""Session 18: one group's env rollout (bench_env's program, 4 worlds, one env step) with MJX's
own quat_mul / quat_to_mat against session 17's compact forms (cpu_s17/compact_quat.py, which
round differently by 1 ulp): StableHLO ops, trace+lower and XLA compile time on the CPU.

    .venv/bin/python benchmarks/results/cpu_s18/compact_quat_compile.py {stock|compact} osc:Sawyer_lift ...
"""
import pathlib
import sys

from manimorph_jax import xla_env

xla_env.configure()
here = pathlib.Path(__file__).resolve().parent
sys.path[:0] = [str(here), str(here.parent / "cpu_s17")]
from group_compile import measure  # noqa: E402
from mujoco.mjx._src import math as mjx_math  # noqa: E402

variant = sys.argv[1]
if variant == "compact":
    import compact_quat  # noqa: E402

    mjx_math.quat_mul, mjx_math.quat_to_mat = compact_quat.quat_mul, compact_quat.quat_to_mat
elif variant != "stock":
    sys.exit("variant: stock or compact")
measure(variant, sys.argv[2:])
