"""python tol_speed.py SCENE BATCH REPEATS TOL:KIND,... (run 1: defaults; run 2: Sawyer_Lift 256 6 1e-8:scan,1e-6:scan,1e-6:while)

CPU timing of the batched env step under solver tolerances and line-search loop kinds.
One process, every variant compiled, then timed in turn (repeats interleaved)."""
import sys, time, contextlib
from manimorph_jax import xla_env
xla_env.configure()
import jax, jax.numpy as jnp, numpy as np
from mujoco.mjx._src import solver as S
from manimorph_jax import env as env_lib
from manimorph_jax.layout import N_MAX, A_SLOT
scene = sys.argv[1] if len(sys.argv) > 1 else "Sawyer_Lift"
B = int(sys.argv[2]) if len(sys.argv) > 2 else 256
K = 4
REP = int(sys.argv[3]) if len(sys.argv) > 3 else 3
VARIANTS = sys.argv[4] if len(sys.argv) > 4 else "1e-8:scan,1e-6:scan,1e-5:scan,1e-8:while,1e-6:while"
robot, task = scene.split("_")
_scan = S._while_loop_scan
def _while(cond_fun, body_fun, init_val, max_iter):
    def c(t):
        i, v = t
        return (i < max_iter) & cond_fun(v)
    return jax.lax.while_loop(c, lambda t: (t[0] + 1, body_fun(t[1])), (0, init_val))[1]
@contextlib.contextmanager
def ls(kind):
    S._while_loop_scan = _while if kind == "while" else _scan
    try:
        yield
    finally:
        S._while_loop_scan = _scan
variants = [(float(t), k) for t, k in (v.split(":") for v in VARIANTS.split(","))]
env = env_lib.make_env(robot, task.lower(), env_lib.EnvConfig(control="osc"))
m0 = env.mjx_model
key = jax.random.PRNGKey(0)
acts = jax.random.uniform(jax.random.PRNGKey(1), (20 + K, B, N_MAX, A_SLOT), minval=-1, maxval=1) * env.act_mask
def settle(s):
    return jax.lax.scan(lambda s, a: (env_lib.batch_step(env, s, a), None), s, acts[:20])[0]
s0 = jax.jit(lambda k: settle(env_lib.batch_reset(env, k, B)))(key)
jax.block_until_ready(s0)
progs = {}
for tol, kind in variants:
    env.mjx_model = m0.replace(opt=m0.opt.replace(tolerance=tol))
    def run(s, env=env):
        return jax.lax.scan(lambda s, a: (env_lib.batch_step(env, s, a), None), s, acts[20:])[0]
    t = time.perf_counter()
    with ls(kind):
        progs[(tol, kind)] = jax.jit(run).lower(s0).compile()
    print(f"{scene} B={B} tol {tol:g} {kind}: compiled in {time.perf_counter() - t:.0f} s", flush=True)
times = {v: [] for v in variants}
outs = {}
for r in range(REP + 1):
    for v in variants:
        t = time.perf_counter()
        outs[v] = jax.block_until_ready(progs[v](s0))
        if r:
            times[v].append(time.perf_counter() - t)
ref = outs[variants[0]].data
for v in variants:
    med = float(np.median(times[v]))
    d = float(jnp.max(jnp.abs(outs[v].data.qpos - ref.qpos)))
    print(f"{scene} B={B} tol {v[0]:g} line search {v[1]}: {med * 1e3 / K:.1f} ms per env step "
          f"({B * K / med:.0f} env steps/s, {B * K * 25 / med:.0f} physics steps/s), "
          f"runs {[round(x, 2) for x in times[v]]} s; max qpos diff to the first after {K} steps {d:.1e}", flush=True)
