"""Session 18: how much of one group's env rollout (bench_env's program) is the fresh reset that
`Env.step` computes for every world at every step (vmapped auto-reset, selected with `where`).

    .venv/bin/python benchmarks/results/cpu_s18/step_reset_share.py {fresh|noreset} osc:Sawyer_lift ...

fresh: the env as it is. noreset: the same program with `self.reset(k)` inside step returning the
step's input state (a stand-in with no reset work: not a valid env, only the size of what the
reset adds). Prints StableHLO ops, trace+lower and XLA compile time (CPU) per group.
"""
import pathlib
import sys

from manimorph_jax import xla_env

xla_env.configure()
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from group_compile import measure  # noqa: E402

from manimorph_jax import env as env_lib  # noqa: E402

variant = sys.argv[1]
if variant == "noreset":
    _step = env_lib.Env.step

    def step(self, state, action):
        object.__setattr__(self, "reset", lambda key: state)
        try:
            return _step(self, state, action)
        finally:
            object.__delattr__(self, "reset")

    env_lib.Env.step = step
elif variant != "fresh":
    sys.exit("variant: fresh or noreset")
measure(variant, sys.argv[2:])
