"""Session 17: bench_train's compile and iteration times on this CPU with the reset's
mjx.forward (before) and with Env.observed_stages (now), one process each.

    .venv/bin/python benchmarks/results/cpu_s17/train_compile.py {forward|stages} [bench_train args]
"""
import sys

from manimorph_jax import xla_env

xla_env.configure()
from mujoco import mjx  # noqa: E402

sys.path.insert(0, "benchmarks")
import bench_train  # noqa: E402

from manimorph_jax import env as env_lib  # noqa: E402

if sys.argv[1] == "forward":
    env_lib.Env.observed_stages = lambda self, m, d: mjx.forward(m, d)
sys.exit(bench_train.main(sys.argv[2:]))
