"""Session 17: the compact-quaternion check (not used by the package)."""
import sys, re, time
sys.path.insert(0, "benchmarks/results/cpu_s17")
from manimorph_jax import xla_env
xla_env.configure()
import jax, jax.numpy as jnp, numpy as np
from mujoco.mjx._src import math as mm
import compact_quat as compact
k = jax.random.PRNGKey(0)
u = jax.random.normal(k, (100000, 4)); v = jax.random.normal(jax.random.PRNGKey(1), (100000, 4))
u = u.at[:10].set(0.0).at[10:20, 1].set(-0.0)
for name, f0, f1, args in [("quat_mul", mm.quat_mul, compact.quat_mul, (u, v)), ("quat_to_mat", mm.quat_to_mat, compact.quat_to_mat, (u,))]:
    a = jax.jit(jax.vmap(f0))(*args); b = jax.jit(jax.vmap(f1))(*args)
    same = np.array_equal(np.asarray(a).view(np.int32), np.asarray(b).view(np.int32))
    ops0 = len(re.findall(r"= \"?stablehlo\.", jax.jit(f0).lower(*[x[0] for x in args]).as_text()))
    ops1 = len(re.findall(r"= \"?stablehlo\.", jax.jit(f1).lower(*[x[0] for x in args]).as_text()))
    print(name, "bitwise equal", same, "max diff", float(jnp.max(jnp.abs(a - b))), "ops", ops0, "->", ops1)
