"""The scripted Sawyer Lift grasp (16 worlds x 60 control steps, the same reset keys) under
solver tolerances: does stopping the Newton loop at a float32-sized gradient change the grasp?
Variant "stock 1e-8" is the same physics under MJX's own Hessian (another float rounding)."""
import sys, time
from manimorph_jax import xla_env
xla_env.configure()
import jax, numpy as np
from manimorph_jax import env as env_lib, scripted, mjx_solver
W, T = 16, 60
params = scripted.LiftParams()
out = {}
variants = [("1e-8", 1e-8, False), ("1e-6", 1e-6, False), ("1e-5", 1e-5, False), ("stock 1e-8", 1e-8, True)]
for name, tol, stock in variants:
    env = env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(control="osc"))
    env.mjx_model = env.mjx_model.replace(opt=env.mjx_model.opt.replace(tolerance=tol))
    def run(key, env=env):
        s0 = env_lib.batch_reset(env, key, W)
        def body(s, _):
            s = env_lib.batch_step(env, s, scripted.lift_policy(params, s.obs))
            return s, (s.reward, s.metrics["env/success"], s.data.qpos)
        return jax.lax.scan(body, s0, None, length=T)[1]
    t = time.perf_counter()
    if stock:
        with mjx_solver.stock_solver():
            r, succ, qpos = [np.asarray(x) for x in jax.jit(run)(jax.random.PRNGKey(0))]
    else:
        r, succ, qpos = [np.asarray(x) for x in jax.jit(run)(jax.random.PRNGKey(0))]
    ok = succ > 0
    first = [int(np.argmax(ok[:, w])) if ok[:, w].any() else None for w in range(W)]
    out[name] = dict(success_worlds=int(ok.any(0).sum()), qpos=qpos)
    print(name, f"{time.perf_counter() - t:.0f}s", "worlds lifted", int(ok.any(0).sum()), "/", W, "first", first,
          "mean return %.2f" % r.sum(0).mean(), flush=True)
ref = out["1e-8"]["qpos"]
for k, v in out.items():
    d = np.abs(v["qpos"] - ref).max(axis=(1, 2))
    print(k, "max qpos diff vs 1e-8 at steps 5,15,30,60:", [f"{d[i]:.1e}" for i in (4, 14, 29, 59)])
