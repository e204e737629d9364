"""Session 17: StableHLO ops of each MJX stage alone on three scenes (one world)."""
import re, sys
from manimorph_jax import xla_env
xla_env.configure()
import jax
from mujoco import mjx
from manimorph_jax import env as env_lib
def ops(f, *a):
    return len(re.findall(r"= \"?stablehlo\.", jax.jit(f).lower(*a).as_text()))
for robot, task in [("Sawyer","lift"), ("IIWA","door"), ("Jaco","wipe")]:
    e = env_lib.make_env(robot, task)
    m = e.mjx_model; d = mjx.make_data(m)
    k = lambda d: mjx.kinematics(m, d)
    dk = jax.jit(k)(d)
    row = {
      "kinematics": ops(k, d),
      "com_pos": ops(lambda d: mjx.com_pos(m, d), dk),
      "crb": ops(lambda d: mjx.crb(m, d), dk),
      "factor_m": ops(lambda d: mjx.factor_m(m, d), dk),
      "collision": ops(lambda d: mjx.collision(m, d), dk),
      "make_constraint": ops(lambda d: mjx.make_constraint(m, d), dk),
      "fwd_position": ops(lambda d: mjx.fwd_position(m, d), d),
      "fwd_velocity": ops(lambda d: mjx.fwd_velocity(m, d), d),
      "forward": ops(lambda d: mjx.forward(m, d), d),
      "step": ops(lambda d: mjx.step(m, d), d),
    }
    print(robot, task, m.nbody, "bodies;", " ".join(f"{a} {b}" for a, b in row.items()), flush=True)
